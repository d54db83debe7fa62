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
from macob.evaluate.claim_summary import summarise
from macob.evaluate.claims import central_claim_rows, paper_claim_rows, passing_p
from macob.evaluate.competence import load_competence
from macob.evaluate.exploration import TABLE_SPACES, exploration_cells
from macob.evaluate.replay import nn_replay
from macob.evaluate.replica import replica_median
from macob.evaluate.stats import exact_mann_whitney, format_p
from macob.exploration.store import load_trial
from macob.report.committed import GOAL_ERRORS, load_samples, read_goal_errors
from macob.report.findings import central_lines, fidelity_lines, paper_lines, picture_lines
from macob.report.markdown import runtime_lines, table_i_lines, worker_time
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
            cells += [
                exploration_cells(trial.layout.project(trial.sensory, s)) for s in TABLE_SPACES
            ]
        assert len(cells) == 6
        expected = [int(v) for v in np.percentile(cells, [0, 25, 50, 75, 100])]
        row = rows[condition.name]
        assert [int(row[k]) for k in ("min", "q1", "median", "q3", "max")] == expected
        published = paper.TABLE_I[(condition.arch, condition.noise > 0)]
        assert [int(row[f"paper_{k}"]) for k in ("min", "q1", "median", "q3", "max")] == list(
            published
        )
        assert int(row["trials"]) == 3


def test_table_ii_is_recomputed_from_the_trial_arrays(swept):
    study, specs = read_sweep(swept)
    rows = {(r["condition"], r["model"]): r for r in read_csv(swept / "table2.csv")}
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
            row = rows[(condition.name, model)]
            assert float(row["median"]) == pytest.approx(np.median(pooled), abs=1e-6)
            assert float(row["paper"]) == paper.table_ii(condition.arch, condition.noise, model)
            assert (
                float(row["median_ci_low"]) <= float(row["median"]) <= float(row["median_ci_high"])
            )


def test_goal_errors_npz_reproduces_table2_csv(swept):
    """The committed per-goal errors give table2.csv: a condition's median is the median of its
    trials' errors over spaces and goals; its interval the cluster bootstrap over them."""
    from macob.evaluate.bootstrap import median_interval

    stored = read_goal_errors(swept / GOAL_ERRORS)
    assert stored["errors"].dtype == np.float32
    assert stored["errors"].shape == (24, 2, 2, 12)
    assert stored["models"].tolist() == ["NN", "LWLR"]
    trials = read_csv(swept / "trials.csv")
    assert stored["condition"].tolist() == [r["condition"] for r in trials]
    assert stored["seed"].tolist() == [int(r["seed"]) for r in trials]
    for row in read_csv(swept / "table2.csv"):
        mine = stored["condition"] == row["condition"]
        errors = stored["errors"][mine, stored["models"].tolist().index(row["model"])]
        assert float(row["median"]) == np.median(errors)
        low, high = median_interval(errors.reshape(len(errors), -1))
        assert (float(row["median_ci_low"]), float(row["median_ci_high"])) == (low, high)
        published = paper.table_ii(row["architecture"], float(row["noise"]), row["model"])
        assert float(row["ratio_ci_low"]) == pytest.approx(low / published)
        assert float(row["trial_median"]) == pytest.approx(
            np.median(
                [
                    float(t[f"median_error_{row['model']}"])
                    for t in trials
                    if t["condition"] == row["condition"]
                ]
            )
        )


def test_discoveries_csv_lists_every_trials_first_events(swept):
    """discoveries.csv: one row per trial of trials.csv, in its order, each event's iteration
    that of the trial's own database (`trial_discoveries`), empty where it never happened."""
    from macob.evaluate.discoveries import trial_discoveries

    rows, trials = read_csv(swept / "discoveries.csv"), read_csv(swept / "trials.csv")
    key = ("condition", "index", "seed")
    assert [[r[k] for k in key] for r in rows] == [[t[k] for k in key] for t in trials]
    assert list(rows[0]) == [*key[:1], "architecture", "noise", *key[1:], "hand", "stick",
                             "object", "interest"]  # fmt: skip
    for row in rows:
        found = trial_discoveries(swept / row["condition"] / f"trial-{int(row['index']):03d}")
        for event in ("hand", "stick", "object", "interest"):
            value = found.get(event)
            assert row[event] == ("" if value is None else str(value)), (row, event)
    assert any(r["interest"] for r in rows if "AMB" in r["architecture"])
    assert not any(r["interest"] for r in rows if r["architecture"] in ("RmB", "F-NN-RGB"))
    from macob.report.timeline import event_summary

    section = (swept / "report.md").read_text().split("## Discoveries", 1)[1].split("## ", 1)[0]
    first = section.split("\n\n| ", 1)[1].split("\n\n", 1)[0]  # the section's first table
    table = [line.split(" | ") for line in ("| " + first).splitlines()][2:]
    for cells, condition in zip(table, dict.fromkeys(r["condition"] for r in rows), strict=True):
        mine = [r for r in rows if r["condition"] == condition]
        assert cells[0] == f"| {mine[0]['architecture']}" and cells[2] == str(len(mine))
        stick = [int(r["stick"]) if r["stick"] else None for r in mine]
        assert cells[4] == event_summary(stick)


def test_the_report_tests_who_discovers_first(swept):
    """discovery_order.csv is the tests of discoveries.csv, and report.md's Discoveries section
    says what was tested and what passes (3 trials against 3: Holm cannot pass)."""
    from macob.report.discovery_order import discovery_order, order_csv, read_discoveries

    orders = discovery_order(read_discoveries(swept / "discoveries.csv"))
    assert (swept / "discovery_order.csv").read_text() == order_csv(orders)
    assert {o.active for o in orders} == {"M-NN-AMB"} and len(orders) == 2 * (3 + 3 + 1)
    text = " ".join((swept / "report.md").read_text().split())
    section = text.split("## Discoveries", 1)[1].split(" ## ", 1)[0]
    assert f"Holm's adjustment over the {len(orders)} comparisons in each direction" in section
    assert "None passes at 0.05" in section
    assert "[discovery_order.csv](discovery_order.csv)" in text.split("## Files", 1)[1]


def test_table1_intervals_are_the_cluster_bootstrap_of_trials_csv(swept):
    from macob.evaluate.bootstrap import median_interval

    trials = read_csv(swept / "trials.csv")
    for row in read_csv(swept / "table1.csv"):
        cells = np.array(
            [
                [int(t[f"cells_{s}"]) for s in TABLE_SPACES]
                for t in trials
                if t["condition"] == row["condition"]
            ]
        )
        low, high = median_interval(cells)
        assert (row["median_ci_low"], row["median_ci_high"]) == (str(int(low)), str(int(high)))
        assert int(row["median_ci_low"]) <= int(row["median"]) <= int(row["median_ci_high"])
        assert float(row["ratio"]) == int(np.median(cells)) / float(row["paper_median"])
        assert float(row["ratio_ci_low"]) == int(low) / float(row["paper_median"])


def test_samples_without_goal_errors_keep_the_trial_values(swept, tmp_path):
    """A study committed before goal_errors.npz: its trials.csv alone gives Table I and the
    trial-level tests, and no pooled Table II value."""
    study, _ = read_sweep(swept)
    shutil.copy(swept / "trials.csv", tmp_path / "trials.csv")
    samples = load_samples(tmp_path, list(study.conditions), ("NN", "LWLR"))
    full = load_samples(swept, list(study.conditions), ("NN", "LWLR"))
    for bare, whole in zip(samples, full, strict=True):
        assert bare.errors is None and bare.pooled_errors("NN") is None
        assert np.array_equal(bare.cells, whole.cells)
        assert np.allclose(bare.per_trial("NN"), np.median(whole.by_trial("NN"), axis=1))
    rows = report.table_ii_rows(samples, ("NN",))
    assert {r["median"] for r in rows} == {None}
    (tmp_path / GOAL_ERRORS).write_bytes((swept / GOAL_ERRORS).read_bytes())
    (tmp_path / "trials.csv").write_text(
        "".join((swept / "trials.csv").read_text().splitlines(keepends=True)[:-1])
    )
    with pytest.raises(ValueError, match="its trials are not those of"):
        load_samples(tmp_path, list(study.conditions), ("NN",))


def test_mann_whitney_rows_match_scipy(swept):
    rows = read_csv(swept / "mannwhitney.csv")
    claims = {(r["claim"], r["noise"], r["model"]) for r in rows}
    assert ("M-NN-RMB < M-NN-AMB", "No", "") in claims
    assert (
        "every RMB condition has a larger error than every AMB condition",
        "No",
        "LWLR",
    ) in claims
    row = next(r for r in rows if r["claim"] == "M-NN-RMB < M-NN-AMB")
    pooled = {}
    for name in (row["lower"], row["higher"]):
        trials = [t for t in (swept / name).iterdir() if t.is_dir()]
        pooled[name] = [
            exploration_cells(load_trial(t).layout.project(load_trial(t).sensory, s))
            for t in sorted(trials)
            for s in TABLE_SPACES
        ]
    expected = stats.mannwhitneyu(
        pooled[row["lower"]], pooled[row["higher"]], alternative="less"
    ).pvalue
    assert float(row["p_pooled"]) == pytest.approx(expected)
    assert float(row["smallest_p_pooled"]) == pytest.approx(1 / 924)  # 6 against 6 values
    lower, higher = (
        np.mean(np.reshape(pooled[k], (3, 2)), axis=1) for k in (row["lower"], row["higher"])
    )
    assert float(row["p_trials"]) == pytest.approx(exact_mann_whitney(lower, higher).p)
    assert float(row["smallest_p_trials"]) == pytest.approx(1 / 20)  # 3 trials against 3
    assert row["verdict"] == "untestable at this n"
    # Flat < modular: 2 flat conditions present (RmB, F-NN-RGB) x 2 modular, per noise level
    # and across the two (flat without noise against modular with, and the other way).
    flat = [r for r in rows if r["table"] == "I" and r["claim"].startswith("every flat")]
    assert len(flat) == 2 * 2 * 2 * 2


def test_report_names_what_produced_it_and_links_its_figures(swept):
    text = (swept / "report.md").read_text()
    assert (
        "Produced by the **reference** environment, DMP variant **G**, **3** trials per "
        "condition of **400** iterations" in text
    )
    assert "Trials finished and evaluated: **24 of 24**." in text
    assert "A tiny study for the report tests" in text
    table_i = text.split("## Table I")[1]
    line = next(li for li in table_i.splitlines() if li.startswith("| M-NN-AMB | Yes |"))
    assert "| 156 | 431 | 517 | 721 | 1453 |" in line  # the paper's row, adjacent
    # what the run shows comes first, what needs the paper's length after the tables
    assert (
        text.index("## Per architecture")
        < text.index("## The central claim")
        < text.index("## Table I")
        < text.index("## What needs the paper's length")
    )
    for name in (
        "fig3_end_positions.png",
        "fig4_interests.png",
        "exploration.png",
        "competence.png",
        "paper_ratios.png",
        "trial_values.png",
        "discoveries.png",
    ):
        assert f"]({name})" in text
        assert (swept / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "Video not rendered (disabled)." in text
    curves = read_csv(swept / "competence_curves.csv")
    assert {r["iterations"] for r in curves} == {"0", "200", "400"}
    trials = read_csv(swept / "trials.csv")
    assert len(trials) == 24 and {"seed", "cells_magnetic1", "median_error_LWLR"} <= set(trials[0])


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
    assert "[analysis.md](analysis.md)" in text.split("## Per architecture")[0]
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
    t2 = {r["condition"]: r for r in read_csv(swept / "table2.csv") if r["model"] == "NN"}
    rows = read_csv(swept / "fidelity.csv")
    assert [r["condition"] for r in rows] == list(t1)
    for row in rows:
        cells = float(t1[row["condition"]]["ratio"])
        error = float(t2[row["condition"]]["median"]) / float(t2[row["condition"]]["paper"])
        assert float(row["cells_ratio"]) == pytest.approx(cells)
        assert row["cells_within"] == str(0.75 <= cells <= 1.25)
        assert float(row["nn_error_ratio"]) == pytest.approx(error)
        assert row["nn_error_within"] == str(1 / 1.5 <= error <= 1.5)
    within = sum(r["cells_within"] == "True" for r in rows)
    text = (swept / "report.md").read_text()
    assert f"(within +-25%: **{within} of {len(rows)}** conditions;" in text
    # the sweep's trials are shorter than the paper's: no exact replica to compare with
    assert all(r["replica_within"] == "" for r in rows) and "Exact replica" not in text


def test_the_exact_replica_of_full_length_conditions():
    """At the paper's length each Table I row gets the replica of as many values (2 spaces x the
    trials) drawn from the paper's distribution, and the report counts what it expects."""
    t1, t2 = [], []
    for (arch, noisy), five in sorted(paper.TABLE_I.items()):
        median = five[2] * (2.0 if arch == "F-NN-RGB" else 1.1)
        t1.append(
            {
                "condition": f"{arch}/{noisy}",
                "architecture": arch,
                "noise": 0.1 if noisy else 0.0,
                "iterations": 100_000,
                "trials": 3,
                "median": median,
                "ratio": median / five[2],
                "ratio_ci_low": None,
                "ratio_ci_high": None,
                **{
                    f"paper_{k}": v
                    for k, v in zip(("min", "q1", "median", "q3", "max"), five, strict=True)
                },
            }
        )
        t2.append(table_ii_row(f"{arch}/{noisy}", 0.1, 0.1))
    rows = report.fidelity_rows(t1, t2)
    for one, row in zip(t1, rows, strict=True):
        five = tuple(one[f"paper_{k}"] for k in ("min", "q1", "median", "q3", "max"))
        replica = replica_median(five, 6, 0.25)
        assert row["replica_within"] == replica.within
        assert (row["replica_low"], row["replica_high"]) == (replica.low, replica.high)
        assert row["in_replica_range"] == (replica.low <= one["median"] <= replica.high)
    text = "\n".join(fidelity_lines(rows))
    expected = sum(r["replica_within"] for r in rows)
    assert f"**{expected:.1f} of {len(rows)}** medians" in text
    # F-NN-RGB at twice the paper's median is still inside the replica's range at 6 values
    assert all(r["in_replica_range"] for r in rows if r["architecture"] == "F-NN-RGB")
    one_short = {**t1[0], "iterations": 10_000}
    assert report.fidelity_rows([one_short], t2[:1])[0]["replica_within"] is None


def table_ii_row(condition: str, median, published, low=None, high=None) -> dict:
    """A `table_ii_rows` row of the NN model (intervals on the ratio: low, high)."""
    ratio = median / published if median is not None and published else None
    return {
        "condition": condition,
        "model": "NN",
        "median": median,
        "paper": published,
        "ratio": ratio,
        "ratio_ci_low": low,
        "ratio_ci_high": high,
    }


def test_fidelity_rows_on_known_values():
    def one(name, median, paper_median, low=None, high=None):
        return {
            "condition": name,
            "architecture": "a",
            "noise": 0.0,
            "trials": 1,
            "median": median,
            "paper_median": paper_median,
            "ratio": median / paper_median if median and paper_median else None,
            "ratio_ci_low": low,
            "ratio_ci_high": high,
        }

    t1 = [
        one("a", 125, 100, 1.3, 1.4),
        one("b", 126, 100, 1.1, 1.4),
        one("c", None, 100),
        one("d", 10, None),
    ]
    t2 = [
        table_ii_row("a", 0.15, 0.1, 1.6, 1.7),
        table_ii_row("b", 0.066, 0.1),
        table_ii_row("c", None, 0.1),
        table_ii_row("d", 0.1, None),
    ]
    rows = report.fidelity_rows(t1, t2)
    text = "\n".join(fidelity_lines(rows))
    assert "1 of 2 intervals reach the tolerance; wholly outside it: a (No)" in text
    assert "0 of 1 intervals reach the tolerance; wholly outside it: a (No)" in text
    assert [r["cells_within"] for r in rows] == [True, False, None, None]
    assert [r["nn_error_within"] for r in rows] == [True, False, None, None]
    assert rows[0]["cells_ratio"] == 1.25 and rows[1]["nn_error_ratio"] == pytest.approx(0.66)


def test_one_trials_table_i_interval_is_its_median_as_printed():
    """Cells 71 and 72: the pooled median 71.5 is printed 71 (truncated, as the paper's Table
    I); its interval is printed the same way, 71-71, not 72-72, and so are the ratios."""
    from macob.conditions import Condition
    from macob.evaluate.samples import ConditionSample

    sample = ConditionSample(
        Condition("RmB/noise-0", "RmB"), np.array([[71, 72]]), {"NN": np.array([0.187])}
    )
    [row] = report.table_i_rows([sample])
    assert (row["median"], row["median_ci_low"], row["median_ci_high"]) == (71, 71, 71)
    assert row["ratio"] == row["ratio_ci_low"] == row["ratio_ci_high"] == 71 / 73
    table = "\n".join(table_i_lines([row]))
    assert "| RmB | No | 1 | 71 | 71 | 71 | 71 | 72 | 71-71 | 57 |" in table
    picture = "\n".join(picture_lines([row], []))
    assert "| RmB | No | 1 | 71 | 71-71 | 0.97 (0.97-0.97) |" in picture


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
            np.median(coverage[known]), rel=1e-12
        )
        assert float(rows[condition.name]["replay"]) == pytest.approx(
            np.median(replay[known]), rel=1e-12
        )
    assert "### Table II with noise: coverage and replay" in (swept / "report.md").read_text()


def test_a_single_checkpoint_gives_table_ii_and_no_competence_curve(tmp_path):
    conditions = tmp_path / "study.toml"
    conditions.write_text(
        STUDY.replace("checkpoints = [0.0, 0.5, 1.0]", "checkpoints = [1.0]")
        .replace('"RmB", "F-NN-RGB", "M-NN-RMB", "M-NN-AMB"', '"RmB"')
        .replace("trials = 3", "trials = 2")
    )
    out = tmp_path / "out"
    sweep(conditions, out, workers=1, progress=False)
    (out / "competence.png").write_bytes(b"left by an earlier report")
    report.write_report(out, video=False)
    text = (out / "report.md").read_text()
    assert not (out / "competence.png").exists() and "](competence.png)" not in text
    assert "No competence curve: the evaluation has a single checkpoint" in text
    assert (out / "exploration.png").is_file()
    rows = read_csv(out / "table2.csv")
    assert len(rows) == 2 * 2 and all(float(r["median"]) > 0 for r in rows)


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
        "versions"
    ]["numpy"]
    assert f"numpy {' / '.join(sorted({'1.26.4', numpy}))}," in text


def test_the_statistics_tables_lead_with_the_trials_and_show_the_replica_share():
    """At the paper's length a claim's row leads with the trial-level p and its floor, ends
    with the share of exact replicas that pass every pair (Table I) or a dash (Table II), and
    keeps the pooled p between them."""
    conditions = study(better=3.0)
    central = central_claim_rows(conditions, ("NN",))
    tests = paper_claim_rows(conditions, ("NN",))
    text = "\n".join(
        central_lines(central)
        + paper_lines(SimpleNamespace(conditions=[c.condition for c in conditions]), tests)
    )
    assert (
        "| weakest pair, trials as units: p | floor | needed | reproduces | pooled values" in text
    )
    assert "5.4e-06 for 10 trials against 10" in text
    for group in summarise(central + tests):
        scope = "–" if group.scope == paper.SAME else group.scope
        line = next(
            x
            for x in text.splitlines()
            if x.startswith(
                f"| {group.table} | {group.claim} | {scope} | "
                f"{group.noise} | {group.model or '–'} |"
            )
        )
        cell = line.rstrip(" |").rsplit("| ", 1)[1]
        assert cell == ("–" if group.table == "II" else f"{group.replica_every:.0%}")
        row = group.weakest
        assert f"| {format_p(row['smallest_p_trials'])} |" in line
        asked = passing_p(row["threshold"], row["smallest_p_trials"], row["threshold_at_n"])
        assert (
            f"| < {row['threshold']:g}"
            + ("" if asked == row["threshold"] else f" (< {format_p(asked)} at this n)")
            + " |"
            in line
        )
    assert "| < 1e-23 (< 0.050 at this n) |" in text  # 4 trials against 4: the direction
    assert "| < 1e-100 (< 0.050 at this n) |" in text
    assert "| < 0.05 |" in text  # flat < modular: 0.05 at any n


def test_a_short_study_has_no_exact_replica_of_its_comparisons(swept):
    rows = read_csv(swept / "mannwhitney.csv")
    assert rows and {(r["replica_passes"], r["replica_every"]) for r in rows} == {("", "")}


def test_run_time_names_the_cost_and_the_trials_no_run_recorded(swept):
    """The trials' recorded seconds add up to the report's worker-hours; a history that misses
    trials (a sweep killed with SIGKILL records nothing) says how many it accounts for."""
    _, conditions = collect(swept)
    records = [
        json.loads((t.path / "sweep.json").read_text())["runs"]
        for c in conditions
        for t in c.trials
    ]
    seconds = sum(r["explore_seconds"] + r["evaluate_seconds"] for runs in records for r in runs)
    trials = sum(len(c.trials) for c in conditions)
    history = [
        {
            "finished": "2026-12-15T00:00:00+0000",
            "seconds": 10.0,
            "executor": "x",
            "host": "h",
            "ran": 5,
            "skipped": 0,
            "failed": 0,
            "total": trials,
        }
    ]
    text = "\n".join(runtime_lines(conditions, history))
    assert seconds > 0 and f"The {trials} trials took {worker_time(seconds)} in all" in text
    assert worker_time(5400) == "1.5 worker-hours" and worker_time(90) == "1.5 worker-minutes"
    assert f"These runs finished 5 of the {trials} trials" in text
    history[0]["ran"] = trials
    assert "These runs finished" not in "\n".join(runtime_lines(conditions, history))


COMMITTED = {
    "iros2016-tenth": "iros2016-tenth.toml",
    "mujoco100k": "mujoco-100k.toml",
    "table1-controls": "table1-controls.toml",
    "tool3d": "tool3d.toml",
    "contact": "contact.toml",
}
ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("name", sorted(COMMITTED))
def test_committed_statistics_are_what_their_trials_give(name, tmp_path, capsys):
    """Each committed study's table1.csv, mannwhitney.csv and fidelity.csv are recomputed, to
    the byte, from its committed trials.csv (and goal_errors.npz where there is one) by
    `macob report DIR --committed`; its Table I five numbers are those of trials.csv."""
    committed = ROOT / "docs" / "results" / name
    copy = tmp_path / name
    shutil.copytree(committed, copy)
    conditions = ROOT / "experiments" / COMMITTED[name]
    assert main(["report", str(copy), "--committed", str(conditions)]) == 0
    assert f"statistics: {copy / 'statistics.md'}" in capsys.readouterr().out
    for file in ("table1.csv", "mannwhitney.csv", "fidelity.csv", "statistics.md"):
        assert (copy / file).read_text() == (committed / file).read_text(), file
    trials = read_csv(committed / "trials.csv")
    for row in read_csv(committed / "table1.csv"):
        cells = [
            int(t[f"cells_{s}"])
            for t in trials
            if t["condition"] == row["condition"]
            for s in TABLE_SPACES
        ]
        assert [int(row[k]) for k in ("min", "q1", "median", "q3", "max")] == [
            int(v) for v in np.percentile(cells, [0, 25, 50, 75, 100])
        ]
    text = (committed / "statistics.md").read_text()
    if not (committed / GOAL_ERRORS).is_file():
        assert "**Not recomputable**" in text and "no per-goal errors" in text


def test_committed_statistics_refuse_what_is_not_a_report(tmp_path, capsys):
    conditions = ROOT / "experiments" / "table1-controls.toml"
    assert main(["report", str(tmp_path), "--committed", str(conditions)]) == 2
    assert "no trials.csv; expected a report directory" in capsys.readouterr().err
    shutil.copy(ROOT / "docs" / "results" / "mujoco100k" / "trials.csv", tmp_path)
    assert main(["report", str(tmp_path), "--committed", str(tmp_path / "none.toml")]) == 2
    assert "conditions file not found" in capsys.readouterr().err
    assert not (tmp_path / "table1.csv").exists()
