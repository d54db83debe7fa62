"""The report's table of discoveries (macob/report/timeline.py): censored medians and quartiles."""

import numpy as np
import pytest

from macob.report.timeline import discovery_lines, event_summary


@pytest.mark.parametrize(
    "iterations, text",
    [
        ([100, 200, 300, 400], "250 (175 to 325)"),
        ([7], "7 (7 to 7)"),
        ([1, 2, 3], "2 (1.5 to 2.5)"),
        ([5000, 8000, 12000, None, 15000], "12,000 (8,000 to 15,000); never: 1"),
        ([100, None], "> 100 (> 100 to > 100); never: 1"),
        ([1, 2, None, None], "> 2 (1.8 to never); never: 2"),
        ([None, None, None], "never (all 3)"),
        ([], "–"),
    ],
)
def test_event_summaries(iterations, text):
    assert event_summary(iterations) == text


def test_a_quartile_is_a_number_exactly_when_the_censored_trials_cannot_move_it():
    """Brute force: a trial that never saw the event is later than every one that did, by an
    unknown amount; put it at two different such times: where a quartile stays put it is that
    number, where it moves it reads '> x' or 'never'."""
    rng = np.random.default_rng(0)
    checked = {"number": 0, "censored": 0}
    for _ in range(400):
        n = int(rng.integers(1, 9))
        seen = rng.integers(1, 100_000, n).astype(float)
        never = rng.random(n) < 0.35
        if never.all():
            continue
        late = seen[~never].max()
        cells = event_summary([None if c else int(v) for v, c in zip(seen, never, strict=True)])
        shown = cells.split("; never")[0]
        median, quartiles = shown.split(" (")
        q1, q3 = quartiles.rstrip(")").split(" to ")
        for q, cell in zip((25, 50, 75), (q1, median, q3), strict=True):
            a = np.percentile(np.where(never, late + 1e6, seen), q)
            b = np.percentile(np.where(never, late + 3e6, seen), q)
            if a == b:
                assert cell == f"{a:,.1f}".removesuffix(".0"), (seen, never, q)
                checked["number"] += 1
            else:
                assert cell == "never" or cell.startswith("> "), (seen, never, q, cell)
                checked["censored"] += 1
    assert min(checked.values()) > 100


def test_the_section_has_a_row_per_condition_and_the_interest_column_only_when_recorded():
    rows = [
        {"condition": "RmB/noise-0", "architecture": "RmB", "noise": 0.0, "hand": 1,
         "stick": 40, "object": None, "interest": None},
        {"condition": "RmB/noise-0", "architecture": "RmB", "noise": 0.0, "hand": 2,
         "stick": 60, "object": 900, "interest": None},
        {"condition": "M-NN-AMB/noise-0.1", "architecture": "M-NN-AMB", "noise": 0.1,
         "hand": 1, "stick": 30, "object": 300, "interest": 5000},
    ]  # fmt: skip
    lines = "\n".join(discovery_lines(rows)).splitlines()
    table = [line for line in lines if line.startswith("| ")]
    assert lines[0] == "## Discoveries" and len(table) == 3
    assert table[0].endswith("| a stick module's interest passes the hand's |")
    assert table[1].split(" | ") == [
        "| RmB", "No", "2", "1.5 (1.2 to 1.8)", "50 (45 to 55)",
        "> 900 (> 900 to > 900); never: 1", "– |",
    ]  # fmt: skip
    assert table[2].split(" | ") == [
        "| M-NN-AMB", "Yes", "1", "1 (1 to 1)", "30 (30 to 30)", "300 (300 to 300)",
        "5,000 (5,000 to 5,000) |",
    ]  # fmt: skip
    without = "\n".join(discovery_lines([dict(r, interest=None) for r in rows]))
    header = next(line for line in without.splitlines() if line.startswith("| architecture"))
    assert header.endswith("| first object moved |")
    assert discovery_lines([]) == []
