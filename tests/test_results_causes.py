"""docs/results/causes/README.md: each cause test's paired table and its tests are those of the
committed trials.csv files (the tenth's M-NN-AMB/noise-0 and M-LWLR-AMB/noise-0 trials are the
"code" and the "gram" side of their pairs), and the re-run trials of the tenth are the tenth's."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest

from macob.conditions import load_study
from macob.evaluate.bootstrap import median_interval
from macob.evaluate.stats import exact_mann_whitney, format_p, paired_permutation

ROOT = Path(__file__).resolve().parents[1]
CAUSES = ROOT / "docs" / "results" / "causes"
TENTH = ROOT / "docs" / "results" / "iros2016-tenth" / "trials.csv"
# section heading -> (condition, (name, trials.csv) of the side expected higher, of the other
# side, the other side's conditions file)
TESTS = {
    "## M-NN-AMB": (
        "M-NN-AMB/noise-0",
        ("code", TENTH),
        ("paper", CAUSES / "amb-paper"),
        "causes-amb-paper.toml",
    ),
    "## M-LWLR-AMB": (
        "M-LWLR-AMB/noise-0",
        ("gram", CAUSES / "lwlr-amb-gram"),
        ("pinv", CAUSES / "lwlr-amb-pinv"),
        "causes-lwlr-amb-pinv.toml",
    ),
    "## F-LWLR-RGB": (
        "F-LWLR-RGB/noise-0",
        ("gram", CAUSES / "lwlr-rgb-gram"),
        ("pinv", CAUSES / "lwlr-rgb-pinv"),
        "causes-lwlr-rgb-pinv.toml",
    ),
}
# a re-run of the tenth's trials (the same seeds and settings) -> (the tenth's condition,
# whether today's code reproduces them bit for bit)
RERUNS = {"lwlr-amb-gram": ("M-LWLR-AMB/noise-0", False)}


def trials(path: Path, condition: str) -> dict[int, dict]:
    path = path if path.suffix == ".csv" else path / "trials.csv"
    with open(path) as handle:
        return {int(r["index"]): r for r in csv.DictReader(handle) if r["condition"] == condition}


def cells(row: dict) -> float:
    return (int(row["cells_magnetic1"]) + int(row["cells_hookloop1"])) / 2


def section(heading: str) -> str:
    text = (CAUSES / "README.md").read_text()
    assert f"\n{heading}" in text, heading
    return text.split(f"\n{heading}", 1)[1].split("\n## ", 1)[0]


@pytest.mark.parametrize("heading", list(TESTS))
def test_each_pairs_table_and_tests_are_the_committed_trials(heading):
    condition, (high_name, high_path), (low_name, low_path), toml = TESTS[heading]
    if not (low_path / "trials.csv").is_file():
        pytest.skip(f"{low_path} is not committed")
    high, low = trials(high_path, condition), trials(low_path, condition)
    pairs = sorted(set(high) & set(low))
    assert pairs
    seeds = {t.index: t.seed for t in load_study(ROOT / "experiments" / toml).trials()}
    for i in pairs:  # the same seed on both sides of a pair
        assert int(high[i]["seed"]) == int(low[i]["seed"]) == seeds[i]
    text = section(heading)
    rows = [  # the pairs table: pair, seed, both sides' cells, their difference
        line.strip("|").split("|")
        for line in text.splitlines()
        if line.startswith("| ") and line[2].isdigit() and line.count("|") == 6
    ]
    expected = [
        [
            str(i),
            str(high[i]["seed"]),
            f"{cells(high[i]):g}",
            f"{cells(low[i]):g}",
            f"{cells(low[i]) - cells(high[i]):+g}",
        ]
        for i in pairs
    ]
    assert [[c.strip() for c in row] for row in rows] == expected
    text = " ".join(text.split())  # the prose, whatever its line breaks
    a = np.array([cells(high[i]) for i in pairs])
    b = np.array([cells(low[i]) for i in pairs])
    assert f"paired p = {format_p(paired_permutation(b, a).p)}" in text
    assert f"unpaired p = {format_p(exact_mann_whitney(b, a).p)}" in text
    medians = [
        np.median([float(side[i]["median_error_NN"]) for i in pairs]) for side in (low, high)
    ]
    assert (
        f"median of the trials' medians: {low_name} {medians[0]:.3f}, {high_name} {medians[1]:.3f}"
    ) in text
    for name, side in ((high_name, high), (low_name, low)):
        values = np.array(
            [[int(side[i][f"cells_{s}"]) for s in ("magnetic1", "hookloop1")] for i in pairs]
        )
        low_ci, high_ci = median_interval(values)
        assert (
            f"{name}: median {int(np.median(values))} cells ({int(low_ci)}-{int(high_ci)})"
        ) in text


@pytest.mark.parametrize("directory", sorted(RERUNS))
def test_what_the_readme_says_of_a_rerun_of_the_tenths_trials(directory):
    """The same seed and settings: the README's re-run table quotes both trials' cells and NN
    errors, and whether they are the same trial (the same cells and error) is as stated."""
    if not (CAUSES / directory / "trials.csv").is_file():
        pytest.skip(f"{directory} is not committed")
    condition, same = RERUNS[directory]
    again, tenth = trials(CAUSES / directory, condition), trials(TENTH, condition)
    assert again
    text = (CAUSES / "README.md").read_text()

    def quoted(row: dict) -> str:
        cells = f"{row['cells_magnetic1']} and {row['cells_hookloop1']}"
        return f"{cells} ({float(row['median_error_NN']):.3f})"

    for i, row in again.items():
        assert row["seed"] == tenth[i]["seed"]
        keys = ("cells_magnetic1", "cells_hookloop1", "median_error_NN")
        assert all(row[k] == tenth[i][k] for k in keys) == same
        if not same:
            assert f"| {i} | {row['seed']} | {quoted(tenth[i])} | {quoted(row)} |" in text


def test_the_second_draw_of_the_tenths_lwlr_amb_seeds_is_as_stated():
    """README: the 10 re-run "gram" trials (the tenth's M-LWLR-AMB seeds on other BLAS kernels)
    against the tenth's: the median and interval of each draw, and the one-sided exact
    Mann-Whitney test of "the tenth's draw explores more", with the trial as the unit."""
    condition = "M-LWLR-AMB/noise-0"
    again, tenth = trials(CAUSES / "lwlr-amb-gram", condition), trials(TENTH, condition)
    assert sorted(again) == sorted(tenth) == list(range(10))

    def by_trial(side: dict) -> np.ndarray:
        spaces = ("magnetic1", "hookloop1")
        return np.array([[int(side[i][f"cells_{s}"]) for s in spaces] for i in range(10)])

    text = " ".join((CAUSES / "README.md").read_text().split())
    low_ci, high_ci = median_interval(by_trial(again))
    median = int(np.median(by_trial(again)))
    assert f"give a median of {median} cells, interval {int(low_ci)}-{int(high_ci)}" in text
    assert f"where the tenth's draw gave {int(np.median(by_trial(tenth)))}" in text
    a = np.array([cells(again[i]) for i in range(10)])
    t = np.array([cells(tenth[i]) for i in range(10)])
    p = exact_mann_whitney(a, t).p
    assert f"one-sided p = {p:.2f}" in text and low_ci < 870 < high_ci
