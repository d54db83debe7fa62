"""docs/results/mujoco-tenth/analysis.md against the committed CSVs beside it: its per-condition
table is the one computed here from table1.csv, table2.csv and against-kinematic.csv, and the
number of trials and rounds it states is trials.csv's. Regenerate the table with
`python -c "from tests.test_mujoco_tenth_analysis import per_condition_table as t; print(t())"`.
"""

import csv
from pathlib import Path

from macob.evaluate.stats import format_p

STUDY = Path(__file__).resolve().parent.parent / "docs" / "results" / "mujoco-tenth"
HEADING = "## Per condition"


def _rows(name):
    with open(STUDY / name, newline="") as f:
        return list(csv.DictReader(f))


def _interval(value, low, high, digits):
    return f"{float(value):.{digits}f} ({float(low):.{digits}f}-{float(high):.{digits}f})"


def _tested(row):
    return f"{format_p(float(row['p_two_sided']))}, {format_p(float(row['p_holm']))}"


def per_condition_table():
    """The markdown table of analysis.md's "Per condition" section, from the committed CSVs."""
    table1 = _rows("table1.csv")
    table2 = {r["condition"]: r for r in _rows("table2.csv") if r["model"] == "NN"}
    against = {(r["condition"], r["measure"]): r for r in _rows("against-kinematic.csv")}
    lines = [
        "| architecture | noise | trials | cells (95%) | paper | / paper (95%) "
        "| kinematic tenth (95%) | / kinematic (95%) | p, Holm | NN error (95%) | paper "
        "| / paper (95%) | / kinematic (95%) | p, Holm |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for t1 in table1:
        name = t1["condition"]
        t2, cells, error = table2[name], against[name, "cells"], against[name, "error_NN"]
        cells_median = (
            f"{int(t1['median'])} ({int(t1['median_ci_low'])}-{int(t1['median_ci_high'])})"
        )
        lines.append(
            "| "
            + " | ".join(
                [
                    t1["architecture"],
                    "no" if float(t1["noise"]) == 0 else t1["noise"],
                    t1["trials"],
                    cells_median,
                    t1["paper_median"],
                    _interval(t1["ratio"], t1["ratio_ci_low"], t1["ratio_ci_high"], 2),
                    _interval(
                        cells["median_b"], cells["median_b_ci_low"], cells["median_b_ci_high"], 1
                    ),
                    _interval(cells["ratio"], cells["ratio_ci_low"], cells["ratio_ci_high"], 2),
                    _tested(cells),
                    _interval(t2["median"], t2["median_ci_low"], t2["median_ci_high"], 3),
                    t2["paper"],
                    _interval(t2["ratio"], t2["ratio_ci_low"], t2["ratio_ci_high"], 2),
                    _interval(error["ratio"], error["ratio_ci_low"], error["ratio_ci_high"], 2),
                    _tested(error),
                ]
            )
            + " |"
        )
    return "\n".join(lines)


def _section(text):
    start = text.index(HEADING)
    table = [line for line in text[start:].splitlines()[1:] if line.startswith("|")]
    body = text[start:].split("\n\n")
    return "\n".join(table[: 2 + len(_rows("table1.csv"))]), body


def test_the_per_condition_table_is_the_committed_csvs():
    text = (STUDY / "analysis.md").read_text()
    table, _ = _section(text)
    assert table == per_condition_table()


def test_the_analysis_states_the_committed_number_of_trials_and_rounds():
    trials = _rows("trials.csv")
    conditions = {r["condition"] for r in trials}
    per_condition = {sum(r["condition"] == c for r in trials) for c in conditions}
    assert len(conditions) == 14 and len(per_condition) == 1  # whole rounds
    rounds = per_condition.pop()
    text = (STUDY / "analysis.md").read_text()
    assert f"{len(trials)} of 140 trials" in text and f"Rounds 1 to {rounds} of 10" in text


def test_the_stated_reading_against_the_kinematic_tenth_holds():
    """analysis.md: every MuJoCo / kinematic interval, on cells and on the NN error, contains 1;
    no row of against-kinematic.csv passes Holm's adjustment."""
    rows = _rows("against-kinematic.csv")
    excluding = {
        (r["condition"], r["measure"])
        for r in rows
        if r["measure"] in ("cells", "error_NN")
        and not float(r["ratio_ci_low"]) <= 1 <= float(r["ratio_ci_high"])
    }
    assert excluding == set()
    assert min(float(r["p_holm"]) for r in rows) >= 0.05
    text = " ".join((STUDY / "analysis.md").read_text().split())
    assert "Every MuJoCo / kinematic interval, on cells and on the NN error, contains 1" in text
