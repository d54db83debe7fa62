"""`macob compare A B` (macob.report.compare): medians, intervals, the two-sided exact test with
the trial as the unit against brute-force enumeration, Holm's adjustment, the CSV round trip,
bad input."""

import csv
import io
import itertools
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from oracles import brute_paired_two_sided

from macob.report.compare import MEASURES, compare_studies, compare_within, comparison_csv, holm

ROOT = Path(__file__).resolve().parents[1]
FIELDS = "condition,architecture,noise,index,seed,cells_magnetic1,cells_hookloop1,"
FIELDS += "median_error_NN,median_error_LWLR,explore_seconds,evaluate_seconds"


def study(directory: Path, trials: dict[str, list[tuple[int, int, float, float]]]) -> Path:
    """A report directory holding only trials.csv: condition -> (cells x2, NN, LWLR) per trial."""
    directory.mkdir(parents=True)
    lines = [FIELDS]
    for condition, rows in trials.items():
        arch, noise = condition.split("/noise-")
        for i, (c1, c2, nn, lwlr) in enumerate(rows):
            lines.append(f"{condition},{arch},{noise},{i},{100 + i},{c1},{c2},{nn},{lwlr},1.0,1.0")
    (directory / "trials.csv").write_text("\n".join(lines) + "\n")
    return directory


def brute_two_sided(a, b) -> float:
    """Twice the smaller one-sided share of labellings whose rank sum is as extreme, <= 1."""
    pooled = np.concatenate([a, b])
    ranks = np.array([(pooled < v).sum() + ((pooled == v).sum() + 1) / 2 for v in pooled])
    observed = ranks[: len(a)].sum()
    sums = [ranks[list(c)].sum() for c in itertools.combinations(range(len(pooled)), len(a))]
    sums = np.array(sums)
    low, high = np.mean(sums <= observed + 1e-9), np.mean(sums >= observed - 1e-9)
    return min(1.0, 2 * min(low, high))


def test_holm_is_the_step_down_adjustment():
    rng = np.random.default_rng(4)
    for _ in range(50):
        p = rng.uniform(0, 0.2, rng.integers(1, 9))
        m, order = len(p), np.argsort(p, kind="stable")
        want = np.empty(m)
        for rank, i in enumerate(order):
            want[i] = min(1.0, max((m - r) * p[order[r]] for r in range(rank + 1)))
        assert np.allclose(holm(p), want, rtol=0, atol=1e-15)


def test_each_row_is_the_trials_median_interval_ratio_and_exact_two_sided_test(tmp_path):
    a = study(
        tmp_path / "a",
        {
            "RmB/noise-0": [(70, 80, 0.2, 0.7), (75, 75, 0.19, 0.8), (60, 90, 0.21, 0.6)],
            "M-NN-AMB/noise-0": [(600, 640, 0.03, 0.04), (610, 620, 0.03, 0.05)],
        },
    )
    amb_b = [(500, 520, 0.05, 0.06), (480, 470, 0.04, 0.07), (490, 510, 0.06, 0.05)]
    rmb_b = [(72, 78, 0.2, 0.7), (74, 74, 0.22, 0.71), (80, 70, 0.2, 0.9), (77, 76, 0.18, 0.5)]
    b = study(
        tmp_path / "b",
        {"M-NN-AMB/noise-0": amb_b, "RmB/noise-0": rmb_b, "F-NN-RGB/noise-0": [(1, 1, 1.0, 1.2)]},
    )
    rows = compare_studies(a, b)
    assert [(r.condition, r.measure) for r in rows] == [
        (c, m) for c in ("RmB/noise-0", "M-NN-AMB/noise-0") for m in MEASURES
    ]
    rmb_cells = rows[0]
    assert (rmb_cells.n_a, rmb_cells.n_b) == (3, 4)
    assert rmb_cells.median_a == np.median([70, 80, 75, 75, 60, 90]) == 75
    assert rmb_cells.median_b == np.median([72, 78, 74, 74, 80, 70, 77, 76]) == 75
    assert rmb_cells.ratio == 1.0
    assert rmb_cells.p_two_sided == pytest.approx(
        brute_two_sided(np.array([75, 75, 75.0]), np.array([75, 74, 75, 76.5])), abs=1e-12
    )
    amb_nn = rows[4]
    assert amb_nn.median_a == 0.03 and amb_nn.median_b == 0.05
    assert amb_nn.p_two_sided == pytest.approx(brute_two_sided([0.03, 0.03], [0.05, 0.04, 0.06]))
    assert amb_nn.p_floor == pytest.approx(2 / 10)
    for r in rows:
        assert r.median_a_ci_low <= r.median_a <= r.median_a_ci_high
        assert r.median_b_ci_low <= r.median_b <= r.median_b_ci_high
        assert r.ratio_ci_low <= r.ratio <= r.ratio_ci_high
        assert r.p_two_sided >= r.p_floor and r.p_holm >= r.p_two_sided
        assert r.verdict == "no difference shown"  # 2 or 3 trials: nothing can pass Holm
    assert np.allclose([r.p_holm for r in rows], holm([r.p_two_sided for r in rows]))


def test_separated_trials_are_called_a_difference_after_holm(tmp_path):
    high = [(600 + i, 610 + i, 0.03, 0.04) for i in range(7)]
    low = [(400 + i, 420 + i, 0.05 + 0.001 * i, 0.06) for i in range(7)]
    a = study(tmp_path / "a", {"M-NN-AMB/noise-0": high})
    b = study(tmp_path / "b", {"M-NN-AMB/noise-0": low})
    cells, nn, lwlr = compare_studies(a, b)
    assert cells.p_two_sided == pytest.approx(2 / 3432) and cells.p_floor == cells.p_two_sided
    assert cells.p_holm == pytest.approx(3 * 2 / 3432) and cells.verdict == "A higher"
    assert nn.verdict == "A lower" and lwlr.verdict == "A lower"
    assert cells.ratio == pytest.approx(
        np.median([r[:2] for r in high]) / np.median([r[:2] for r in low])
    )


def run_cli(*args: str) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    return subprocess.run(
        [sys.executable, "-m", "macob", "compare", *args], capture_output=True, text=True, env=env
    )


def test_the_command_prints_the_table_and_writes_the_csv_that_reads_back(tmp_path):
    out = tmp_path / "cmp.csv"
    done = run_cli(
        str(ROOT / "docs/results/mujoco-tenth"),
        str(ROOT / "docs/results/iros2016-tenth"),
        "--labels", "MuJoCo", "kinematic", "--out", str(out),
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    rows = compare_studies(ROOT / "docs/results/mujoco-tenth", ROOT / "docs/results/iros2016-tenth")
    assert len(rows) == 14 * 3 and out.read_text() == comparison_csv(rows)
    table = done.stdout.splitlines()
    assert table[0].startswith("| condition | measure | MuJoCo: n, median [95%] | kinematic:")
    assert len([line for line in table if line.startswith("| ")]) == 1 + 14 * 3
    back = list(csv.DictReader(io.StringIO(out.read_text())))
    assert [float(r["p_holm"]) for r in back] == [r.p_holm for r in rows]


def test_bad_input_is_one_line_and_exit_2(tmp_path):
    empty = tmp_path / "empty"
    empty.mkdir()
    done = run_cli(str(empty), str(ROOT / "docs/results/iros2016-tenth"))
    assert done.returncode == 2 and done.stdout == ""
    assert done.stderr.splitlines() == [
        f"macob: error: {empty}: no trials.csv (run `macob report` on a sweep directory first)"
    ]
    other = study(tmp_path / "other", {"X-ARCH/noise-0": [(1, 2, 0.1, 0.2)]})
    done = run_cli(str(other), str(ROOT / "docs/results/iros2016-tenth"))
    assert done.returncode == 2 and len(done.stderr.splitlines()) == 1
    assert "have no condition in common" in done.stderr


def study_with_seeds(directory: Path, condition: str, trials: list[tuple[int, int, int]]) -> Path:
    """trials.csv of one condition: (seed, cells of magnetic1, cells of hookloop1) per trial."""
    directory.mkdir(parents=True)
    arch, noise = condition.split("/noise-")
    lines = [FIELDS] + [
        f"{condition},{arch},{noise},{i},{seed},{c1},{c2},0.1,0.2,1.0,1.0"
        for i, (seed, c1, c2) in enumerate(trials)
    ]
    (directory / "trials.csv").write_text("\n".join(lines) + "\n")
    return directory


def test_paired_compares_the_same_seeds_as_pairs(tmp_path):
    a = study_with_seeds(
        tmp_path / "a",
        "M-NN-AMB/noise-0",
        [(5, 600, 620), (9, 500, 540), (7, 700, 650), (3, 410, 430), (11, 800, 790)],
    )
    b = study_with_seeds(
        tmp_path / "b",
        "M-NN-AMB/noise-0",
        [(7, 640, 660), (3, 400, 420), (5, 590, 600), (9, 480, 500), (13, 1, 1)],
    )
    cells = compare_studies(a, b, paired=True)[0]
    assert (cells.n_a, cells.n_b) == (4, 4) and cells.p_method == "exact paired"
    mean_a, mean_b = [610, 520, 675, 420], [595, 490, 650, 410]  # seeds 5, 9, 7, 3
    assert cells.p_two_sided == pytest.approx(brute_paired_two_sided(mean_b, mean_a))
    assert cells.p_two_sided == pytest.approx(2 / 16) and cells.p_floor == pytest.approx(2 / 16)
    same = compare_studies(a, a, paired=True)[0]
    assert same.p_two_sided == 1.0 and same.ratio_ci_low == same.ratio_ci_high == 1.0
    unpaired = compare_studies(a, b)[0]
    assert (unpaired.n_a, unpaired.n_b) == (5, 5) and unpaired.p_method == "exact"
    done = run_cli(str(a), str(b), "--paired")
    assert done.returncode == 0 and "| M-NN-AMB/noise-0 | cells | 4, " in done.stdout
    other = study_with_seeds(tmp_path / "other", "M-NN-AMB/noise-0", [(99, 1, 1)])
    done = run_cli(str(a), str(other), "--paired")
    assert done.returncode == 2 and done.stderr.splitlines() == [
        "macob: error: M-NN-AMB/noise-0: no trial seed in both studies; compare them without "
        "--paired"
    ]


def test_a_reader_that_leaves_early_ends_the_command_quietly():
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    args = [str(ROOT / "docs/results/mujoco-tenth"), str(ROOT / "docs/results/iros2016-tenth")]
    child = subprocess.Popen(
        [sys.executable, "-m", "macob", "compare", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env=env,
    )
    child.stdout.close()  # `| head` gone before the table is printed
    assert child.wait(timeout=120) == 141
    assert child.stderr.read() == b""
    child.stderr.close()


def test_a_broken_pipe_elsewhere_is_an_error_line(monkeypatch, capfd):
    from macob import cli

    def broken(args):
        raise BrokenPipeError(32, "Broken pipe")

    monkeypatch.setattr(cli, "cmd_compare", broken)
    assert cli.main(["compare", "a", "b"]) == 2
    assert capfd.readouterr().err == "macob: error: [Errno 32] Broken pipe\n"


def test_the_committed_comparison_is_that_of_the_committed_studies():
    committed = ROOT / "docs/results/mujoco-tenth/against-kinematic.csv"
    rows = compare_studies(ROOT / "docs/results/mujoco-tenth", ROOT / "docs/results/iros2016-tenth")
    assert committed.read_text() == comparison_csv(rows)


def test_within_compares_every_two_conditions_at_one_noise_holm_per_measure(tmp_path):
    one = study(
        tmp_path / "one",
        {
            "RmB/noise-0": [(70, 72, 0.2, 0.7), (75, 71, 0.21, 0.72), (69, 80, 0.19, 0.69)],
            "M-NN-AMB/noise-0": [(500, 620, 0.05, 0.09), (480, 700, 0.04, 0.08)],
            "RmB/noise-0.1": [(60, 61, 0.3, 0.8), (66, 64, 0.31, 0.81)],
            "M-NN-RMB/noise-0": [(400, 410, 0.06, 0.1), (430, 390, 0.07, 0.11)],
            "M-NN-AMB/noise-0.1": [(300, 310, 0.09, 0.2), (320, 330, 0.08, 0.21)],
        },
    )
    rows = compare_within(one)
    pairs = [
        "RmB/noise-0 vs M-NN-AMB/noise-0",
        "RmB/noise-0 vs M-NN-RMB/noise-0",
        "M-NN-AMB/noise-0 vs M-NN-RMB/noise-0",
        "RmB/noise-0.1 vs M-NN-AMB/noise-0.1",
    ]
    assert [(r.condition, r.measure) for r in rows] == [(p, m) for m in MEASURES for p in pairs]
    amb_rmb = rows[2]
    assert amb_rmb.median_a == 560 and amb_rmb.median_b == 405  # pooled: 2 trials x 2 spaces
    assert amb_rmb.p_two_sided == pytest.approx(brute_two_sided([560, 590], [405, 410]))
    for measure in MEASURES:
        family = [r for r in rows if r.measure == measure]
        assert np.allclose([r.p_holm for r in family], holm([r.p_two_sided for r in family]))
    done = run_cli(str(one), "--within")
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("| condition | measure | first: n, median [95%] | second:")
    for args in ([str(one)], [str(one), str(one), "--within"], [str(one), "--within", "--paired"]):
        bad = run_cli(*args)
        assert bad.returncode == 2 and len(bad.stderr.splitlines()) == 1, args
    lonely = study(tmp_path / "lonely", {"RmB/noise-0": [(1, 2, 0.1, 0.2)]})
    bad = run_cli(str(lonely), "--within")
    assert bad.returncode == 2 and "fewer than two conditions at one noise" in bad.stderr
