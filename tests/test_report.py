"""The report's numbers, recomputed from the trial arrays; report.md; the CLI's summary."""

from __future__ import annotations

import csv
import json
import shutil
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from scipy import stats
from test_evaluate_claims import study

from macob import report
from macob.cli import main
from macob.evaluate import paper
from macob.evaluate.claims import central_claim_rows, paper_claim_rows, passing_p, summarise
from macob.evaluate.competence import load_competence
from macob.evaluate.exploration import TABLE_SPACES, exploration_cells
from macob.evaluate.replay import nn_replay
from macob.evaluate.replica import replica_median
from macob.evaluate.stats import format_p
from macob.explore.store import load_trial
from macob.report.markdown import claims_lines, fidelity_lines, runtime_lines, worker_time
from macob.report.results import collect
from macob.sweep import sweep
from macob.sweep_record import read_sweep

STUDY = """
[study]
name = "report-test"
description = "A tiny study for the report tests"
env = "reference"
trials = 3
iterations = 400
checkpoint_every = 200

[evaluation]
goals = 12
models = ["NN", "LWLR"]
checkpoints = [0.0, 0.5, 1.0]

[grid]
architectures = ["RmB", "F-NN-RGB", "M-NN-RMB", "M-NN-AMB"]
noise = [0.0, 0.1]
"""


def read_csv(path: Path) -> list[dict]:
    with open(path) as handle:
        return list(csv.DictReader(handle))


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    root = tmp_path_factory.mktemp("report")
    conditions = root / "study.toml"
    conditions.write_text(STUDY)
    out = root / "out"
    sweep(conditions, out, workers=1, progress=False)
    report.write_report(out, video=False)
    return out


def test_table_i_is_recomputed_from_the_trial_arrays(swept):
    study, specs = read_sweep(swept)
    rows = {r["condition"]: r for r in read_csv(swept / "table1.csv")}
    assert list(rows) == [c.name for c in study.conditions]
    for condition in study.conditions:
        cells = []
        for spec in (s for s in specs if s.condition == condition):
            trial = load_trial(swept / spec.path)
            cells += [exploration_cells(trial.layout.project(trial.sensory, s))
                      for s in TABLE_SPACES]
        assert len(cells) == 6
        expected = [int(v) for v in np.percentile(cells, [0, 25, 50, 75, 100])]
        row = rows[condition.name]
        assert [int(row[k]) for k in ("min", "q1", "median", "q3", "max")] == expected
        published = paper.TABLE_I[(condition.arch, condition.noise > 0)]
        assert [int(row[f"paper_{k}"]) for k in ("min", "q1", "median", "q3", "max")] == list(
            published)
        assert int(row["trials"]) == 3


def test_table_ii_is_recomputed_from_the_trial_arrays(swept):
    study, specs = read_sweep(swept)
    rows = {r["condition"]: r for r in read_csv(swept / "table2.csv")}
    for condition in study.conditions:
        errors = {"NN": [], "LWLR": []}
        for spec in (s for s in specs if s.condition == condition):
            result = load_competence(swept / spec.path)
            assert list(result.iterations) == [0, 200, 400]
            recomputed = np.linalg.norm(result.reached - result.goals, axis=-1)
            for model in errors:
                errors[model].append(recomputed[-1, result.models.index(model)].ravel())
        for model, values in errors.items():
            pooled = np.concatenate(values)
            assert pooled.size == 3 * 2 * 12
            assert float(rows[condition.name][model]) == pytest.approx(np.median(pooled),
                                                                       abs=1e-6)
            assert float(rows[condition.name][f"paper_{model}"]) == paper.table_ii(
                condition.arch, condition.noise, model)


def test_mann_whitney_rows_match_scipy(swept):
    rows = read_csv(swept / "mannwhitney.csv")
    claims = {(r["claim"], r["noise"], r["model"]) for r in rows}
    assert ("M-NN-RMB < M-NN-AMB", "No", "") in claims
    assert ("every RMB condition has a larger error than every AMB condition", "No",
            "LWLR") in claims
    row = next(r for r in rows if r["claim"] == "M-NN-RMB < M-NN-AMB")
    pooled = {}
    for name in (row["lower"], row["higher"]):
        trials = [t for t in (swept / name).iterdir() if t.is_dir()]
        pooled[name] = [exploration_cells(load_trial(t).layout.project(load_trial(t).sensory, s))
                        for t in sorted(trials) for s in TABLE_SPACES]
    expected = stats.mannwhitneyu(pooled[row["lower"]], pooled[row["higher"]],
                                  alternative="less").pvalue
    assert float(row["p"]) == pytest.approx(expected)
    assert float(row["smallest_p"]) == pytest.approx(1 / 924)  # 6 against 6 values
    assert row["verdict"] == ("yes at this n" if expected < 0.05 else "no")
    # Flat < modular: 3 flat-like conditions present (RmB, F-NN-RGB) x 2 modular, per noise.
    flat = [r for r in rows if r["table"] == "I" and r["claim"].startswith("every flat")]
    assert len(flat) == 2 * 2 * 2


def test_report_names_what_produced_it_and_links_its_figures(swept):
    text = (swept / "report.md").read_text()
    assert "Produced by the **reference** environment, DMP variant **G**, **3** trials per " \
           "condition of **400** iterations" in text
    assert "Trials finished and evaluated: **24 of 24**." in text
    assert "A tiny study for the report tests" in text
    line = next(li for li in text.splitlines() if li.startswith("| M-NN-AMB | Yes |"))
    assert "| 156 | 431 | 517 | 721 | 1453 |" in line  # the paper's row, adjacent
    for name in ("fig3_end_positions.png", "fig4_interests.png", "exploration.png",
                 "competence.png"):
        assert f"]({name})" in text
        assert (swept / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "Video not rendered (disabled)." in text
    curves = read_csv(swept / "competence_curves.csv")
    assert {r["iterations"] for r in curves} == {"0", "200", "400"}
    trials = read_csv(swept / "trials.csv")
    assert len(trials) == 24 and {"seed", "cells_magnetic1", "median_error_LWLR"} <= set(
        trials[0])


def test_partial_sweeps_are_reported_as_such(swept, tmp_path):
    partial = tmp_path / "partial"
    shutil.copytree(swept, partial)
    (partial / "RmB" / "noise-0" / "trial-002" / "competence.json").unlink()
    report.write_report(partial, video=False)
    text = (partial / "report.md").read_text()
    assert "Trials finished and evaluated: **23 of 24**." in text
    assert "Missing (not yet finished or evaluated): RmB/noise-0/trial-002." in text
    row = next(r for r in read_csv(partial / "table1.csv") if r["condition"] == "RmB/noise-0")
    assert row["trials"] == "2"


def test_a_written_analysis_beside_the_report_is_linked_and_kept(swept, tmp_path):
    study = tmp_path / "analysed"
    shutil.copytree(swept, study)
    assert "analysis.md" not in (study / "report.md").read_text()
    (study / "analysis.md").write_text("# What these trials show\n")
    report.write_report(study, video=False)
    text = (study / "report.md").read_text()
    assert "[analysis.md](analysis.md)" in text.split("## Table I")[0]
    assert (study / "analysis.md").read_text() == "# What these trials show\n"


def test_cli_report(swept, tmp_path, capsys):
    assert main(["report", str(swept), "--no-video"]) == 0
    printed = capsys.readouterr().out
    assert f"report: {swept / 'report.md'}" in printed
    assert str(swept / "table1.csv") in printed and str(swept / "exploration.png") in printed
    assert main(["report", str(tmp_path / "nothing")]) == 2
    assert "not a sweep directory" in capsys.readouterr().err


def test_fidelity_counts_the_medians_within_the_tolerances(swept):
    t1 = {r["condition"]: r for r in read_csv(swept / "table1.csv")}
    t2 = {r["condition"]: r for r in read_csv(swept / "table2.csv")}
    rows = read_csv(swept / "fidelity.csv")
    assert [r["condition"] for r in rows] == list(t1)
    for row in rows:
        cells = float(t1[row["condition"]]["median"]) / float(
            t1[row["condition"]]["paper_median"])
        error = float(t2[row["condition"]]["NN"]) / float(t2[row["condition"]]["paper_NN"])
        assert float(row["cells_ratio"]) == pytest.approx(cells)
        assert row["cells_within"] == str(0.75 <= cells <= 1.25)
        assert float(row["nn_error_ratio"]) == pytest.approx(error)
        assert row["nn_error_within"] == str(1 / 1.5 <= error <= 1.5)
    within = sum(r["cells_within"] == "True" for r in rows)
    text = (swept / "report.md").read_text()
    assert f"(within +-25%: **{within} of {len(rows)}** conditions)" in text
    # the sweep's trials are shorter than the paper's: no exact replica to compare with
    assert all(r["replica_within"] == "" for r in rows) and "Exact replica" not in text


def test_the_exact_replica_of_full_length_conditions():
    """At the paper's length each Table I row gets the replica of as many values (2 spaces x the
    trials) drawn from the paper's distribution, and the report counts what it expects."""
    t1, t2 = [], []
    for (arch, noisy), five in sorted(paper.TABLE_I.items()):
        median = five[2] * (2.0 if arch == "F-NN-RGB" else 1.1)
        t1.append({"condition": f"{arch}/{noisy}", "architecture": arch,
                   "noise": 0.1 if noisy else 0.0, "iterations": 100_000, "trials": 3,
                   "median": median, **{f"paper_{k}": v for k, v in zip(
                       ("min", "q1", "median", "q3", "max"), five, strict=True)}})
        t2.append({"NN": 0.1, "paper_NN": 0.1})
    rows = report.fidelity_rows(t1, t2)
    for one, row in zip(t1, rows, strict=True):
        five = tuple(one[f"paper_{k}"] for k in ("min", "q1", "median", "q3", "max"))
        replica = replica_median(five, 6, 0.25)
        assert row["replica_within"] == replica.within
        assert (row["replica_low"], row["replica_high"]) == (replica.low, replica.high)
        assert row["in_replica_range"] == (replica.low <= one["median"] <= replica.high)
    text = "\n".join(fidelity_lines(rows))
    expected = sum(r["replica_within"] for r in rows)
    assert f"Such a replica would have **{expected:.1f} of {len(rows)}** medians" in text
    # F-NN-RGB at twice the paper's median is still inside the replica's range at 6 values
    assert all(r["in_replica_range"] for r in rows if r["architecture"] == "F-NN-RGB")
    assert "with fewer trials a median varies more" in text
    one_short = {**t1[0], "iterations": 10_000}
    assert report.fidelity_rows([one_short], t2[:1])[0]["replica_within"] is None
    for iterations, expect in ((10_000, "with fewer iterations expect fewer cells"),
                               (200_000, "with more iterations expect more cells")):
        other = report.fidelity_rows([{**t1[0], "iterations": iterations}], t2[:1])
        assert expect in "\n".join(fidelity_lines(other))


def test_fidelity_rows_on_known_values():
    def one(median, paper_median):
        return {"condition": "c", "architecture": "a", "noise": 0.0, "trials": 1,
                "median": median, "paper_median": paper_median}

    t1 = [one(125, 100), one(126, 100), one(None, 100), one(10, None)]
    t2 = [{"NN": 0.15, "paper_NN": 0.1}, {"NN": 0.066, "paper_NN": 0.1},
          {"NN": None, "paper_NN": 0.1}, {"NN": 0.1}]
    rows = report.fidelity_rows(t1, t2)
    assert [r["cells_within"] for r in rows] == [True, False, None, None]
    assert [r["nn_error_within"] for r in rows] == [True, False, None, None]
    assert rows[0]["cells_ratio"] == 1.25 and rows[1]["nn_error_ratio"] == pytest.approx(0.66)


def test_replay_table_of_the_noisy_conditions(swept):
    """replay.csv: one row per noisy condition, its medians recomputed from the trials."""
    study, specs = read_sweep(swept)
    rows = {r["condition"]: r for r in read_csv(swept / "replay.csv")}
    noisy = [c for c in study.conditions if c.noise > 0]
    assert noisy and list(rows) == [c.name for c in noisy]
    for condition in noisy:
        coverage, replay = [], []
        for spec in (s for s in specs if s.condition == condition):
            found = nn_replay(load_trial(swept / spec.path), load_competence(swept / spec.path))
            coverage.append(found.coverage.ravel())
            replay.append(found.replay.ravel())
        coverage, replay = np.concatenate(coverage), np.concatenate(replay)
        known = ~np.isnan(coverage)
        assert float(rows[condition.name]["coverage"]) == pytest.approx(
            np.median(coverage[known]), rel=1e-12)
        assert float(rows[condition.name]["replay"]) == pytest.approx(
            np.median(replay[known]), rel=1e-12)
    assert "### Table II with noise: coverage and replay" in (swept / "report.md").read_text()


def test_a_single_checkpoint_gives_table_ii_and_no_competence_curve(tmp_path):
    conditions = tmp_path / "study.toml"
    conditions.write_text(STUDY.replace("checkpoints = [0.0, 0.5, 1.0]", "checkpoints = [1.0]")
                          .replace('"RmB", "F-NN-RGB", "M-NN-RMB", "M-NN-AMB"', '"RmB"')
                          .replace("trials = 3", "trials = 2"))
    out = tmp_path / "out"
    sweep(conditions, out, workers=1, progress=False)
    (out / "competence.png").write_bytes(b"left by an earlier report")
    report.write_report(out, video=False)
    text = (out / "report.md").read_text()
    assert not (out / "competence.png").exists() and "](competence.png)" not in text
    assert "No competence curve: the evaluation has a single checkpoint" in text
    assert (out / "exploration.png").is_file()
    rows = read_csv(out / "table2.csv")
    assert len(rows) == 2 and all(float(r["NN"]) > 0 for r in rows)


def test_many_missing_trials_and_mixed_software_are_named(swept, tmp_path):
    partial = tmp_path / "partial"
    shutil.copytree(swept, partial)
    for path in sorted(partial.glob("*/noise-*/trial-00[12]/competence.json")):
        path.unlink()  # 16 trials not evaluated
    config = partial / "RmB" / "noise-0" / "trial-000" / "config.json"
    data = json.loads(config.read_text())
    data["versions"] = {**data["versions"], "numpy": "1.26.4"}
    config.write_text(json.dumps(data))
    report.write_report(partial, video=False)
    text = (partial / "report.md").read_text()
    assert "and 6 more. Run the same `macob sweep` command" in text
    numpy = json.loads((swept / "RmB" / "noise-0" / "trial-001" / "config.json").read_text())[
        "versions"]["numpy"]
    assert f"numpy {' / '.join(sorted({'1.26.4', numpy}))}," in text


def test_the_statistics_tables_show_the_exact_replica_share_of_table_i_claims():
    """At the paper's length a Table I claim's row ends with the share of exact replicas that
    pass every pair; Table II rows and the short study's rows end with a dash."""
    conditions = study(better=3.0)
    central = central_claim_rows(conditions, ("NN",))
    tests = paper_claim_rows(conditions, ("NN",))
    text = "\n".join(claims_lines(SimpleNamespace(conditions=[c.condition for c in conditions]),
                                  central, tests))
    assert "exact replica: every pair passes |" in text
    for group in summarise(central + tests):
        line = next(x for x in text.splitlines()
                    if x.startswith(f"| {group.table} | {group.claim} | {group.noise} |")
                    and f"| {group.model or '–'} |" in x)
        cell = line.rstrip(" |").rsplit("| ", 1)[1]
        assert cell == ("–" if group.table == "II" else f"{group.replica_every:.0%}")
        row = group.weakest
        asked = passing_p(row["threshold"], row["smallest_p"], row["threshold_at_n"])
        assert f"| < {row['threshold']:g}" + ("" if asked == row["threshold"] else
                                              f" (< {format_p(asked)} at this n)") + " |" in line
    assert "| < 1e-23 (< 0.050 at this n) |" in text   # 6 values against 6: the direction
    assert "| < 1e-100 (< 0.050 at this n) |" in text  # 60 against 60
    assert "| < 0.05 |" in text                        # flat < modular: 0.05 at any n


def test_a_short_study_has_no_exact_replica_of_its_comparisons(swept):
    rows = read_csv(swept / "mannwhitney.csv")
    assert rows and {(r["replica_passes"], r["replica_every"]) for r in rows} == {("", "")}


def test_run_time_names_the_cost_and_the_trials_no_run_recorded(swept):
    """The trials' recorded seconds add up to the report's worker-hours; a history that misses
    trials (a sweep killed with SIGKILL records nothing) says how many it accounts for."""
    _, conditions = collect(swept)
    records = [json.loads((t.path / "sweep.json").read_text())["runs"]
               for c in conditions for t in c.trials]
    seconds = sum(r["explore_seconds"] + r["evaluate_seconds"] for runs in records for r in runs)
    trials = sum(len(c.trials) for c in conditions)
    history = [{"finished": "2026-12-15T00:00:00+0000", "seconds": 10.0, "executor": "x",
                "host": "h", "ran": 5, "skipped": 0, "failed": 0, "total": trials}]
    text = "\n".join(runtime_lines(conditions, history))
    assert seconds > 0 and f"The {trials} trials took {worker_time(seconds)} in all" in text
    assert worker_time(5400) == "1.5 worker-hours" and worker_time(90) == "1.5 worker-minutes"
    assert f"These runs finished 5 of the {trials} trials" in text
    history[0]["ran"] = trials
    assert "These runs finished" not in "\n".join(runtime_lines(conditions, history))
