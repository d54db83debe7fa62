"""docs/results/causes/README.md: its paired table and its tests are those of the committed
trials.csv files (the tenth's M-NN-AMB/noise-0 trials are the "code" side of each pair)."""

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
CONDITION = "M-NN-AMB/noise-0"


def trials(path: Path) -> dict[int, dict]:
    with open(path) as handle:
        return {int(r["index"]): r for r in csv.DictReader(handle) if r["condition"] == CONDITION}


def cells(row: dict) -> float:
    return (int(row["cells_magnetic1"]) + int(row["cells_hookloop1"])) / 2


@pytest.mark.skipif(not (CAUSES / "amb-paper" / "trials.csv").is_file(),
                    reason="the paper-form cause run is not committed")
def test_the_amb_pairs_table_and_tests_are_the_committed_trials():
    code = trials(ROOT / "docs" / "results" / "iros2016-tenth" / "trials.csv")
    form = trials(CAUSES / "amb-paper" / "trials.csv")
    pairs = sorted(set(code) & set(form))
    assert pairs
    seeds = {t.index: t.seed for t in load_study(
        ROOT / "experiments" / "causes-amb-paper.toml").trials()}
    for i in pairs:                              # the same seed on both sides of a pair
        assert int(code[i]["seed"]) == int(form[i]["seed"]) == seeds[i]
    text = (CAUSES / "README.md").read_text()
    rows = [line.strip("|").split("|") for line in text.split("## M-NN-AMB", 1)[1].splitlines()
            if line.startswith("| ") and line[2].isdigit()]
    expected = [[str(i), str(code[i]["seed"]), f"{cells(code[i]):g}", f"{cells(form[i]):g}",
                 f"{cells(form[i]) - cells(code[i]):+g}"] for i in pairs]
    assert [[c.strip() for c in row] for row in rows] == expected
    a = np.array([cells(code[i]) for i in pairs])
    b = np.array([cells(form[i]) for i in pairs])
    paired = paired_permutation(b, a)            # the paper form below the code's?
    assert f"paired p = {format_p(paired.p)}" in text
    assert f"unpaired p = {format_p(exact_mann_whitney(b, a).p)}" in text
    medians = {name: np.median([float(side[i]["median_error_NN"]) for i in pairs])
               for name, side in (("paper", form), ("code", code))}
    assert "median of the trials' medians: paper {paper:.3f}, code {code:.3f}".format(
        **medians) in text
    for name, side in (("code", code), ("paper", form)):
        values = np.array([[int(side[i][f"cells_{s}"]) for s in ("magnetic1", "hookloop1")]
                           for i in pairs])
        low, high = median_interval(values)
        assert f"{name}: median {int(np.median(values))} cells ({low:.0f}-{high:.0f})" in text
