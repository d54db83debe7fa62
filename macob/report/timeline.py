"""The report's table of discoveries.csv: per condition, when its trials first moved the hand,
grasped a stick and moved an object, and (model babbling) when a stick module's interest first
exceeded the hand's, against the paper's story (hand, then sticks near 10,000 iterations, then
objects near 20,000).

Each cell is the median iteration over the condition's trials with its quartiles (numpy's linear
percentiles). A trial that never saw the event counts as later than every trial that did (its
time is censored at the trial's length): a quartile that falls between such a trial and one that
did reads "> x" (later than x, by how much unknown), one between two such trials "never", and the
cell says how many trials never did. The interest crossing of an architecture without a module
per space (RmB, the flat ones) reads "–".
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from macob.evaluate.discoveries import EVENTS, INTEREST
from macob.exploration.registry import architecture
from macob.report.tables import md_table, noise_label

HEADINGS = {
    "hand": "first hand movement",
    "stick": "first stick grasp",
    "object": "first object moved",
    INTEREST: "a stick module's interest passes the hand's",
}


def _number(value: float) -> str:
    """An iteration count, or a percentile between two: '12,000', '1.5'."""
    return f"{value:,.1f}".removesuffix(".0")


def _quantile(low: float, high: float, linear: float) -> str:
    """One percentile of iterations with inf for a trial that never saw the event, from its
    neighbouring trials `low` and `high` and numpy's linear value: that value where it lies on
    or between trials that did; '> low' between one that did and a censored trial (only known
    to be later than low); 'never' on censored trials."""
    if low == high:
        return _number(low) if np.isfinite(low) else "never"
    if np.isfinite(high):
        return _number(linear)
    return f"> {_number(low)}" if np.isfinite(low) else "never"


def _quantiles(values: np.ndarray) -> list[str]:
    """Q1, median, Q3 (`_quantile`) of iterations (n,), inf for a trial without the event."""
    q = [25, 50, 75]
    low = np.percentile(values, q, method="lower")
    high = np.percentile(values, q, method="higher")
    with np.errstate(invalid="ignore"):  # (inf * 0 next to a censored trial; not used)
        linear = np.percentile(values, q)
    return [_quantile(*v) for v in zip(low, high, linear, strict=True)]


def censored(iterations: Sequence[int | None]) -> np.ndarray:
    """The iterations of an event over trials as floats (n,), inf for a trial that never saw it
    (later than every trial that did)."""
    return np.array([np.inf if v is None else v for v in iterations], dtype=float)


def event_summary(iterations: Sequence[int | None]) -> str:
    """'median (Q1 to Q3)' of the iterations of an event over trials (None: never, counted as
    later than any; `_quantiles`), then '; never: k' when k trials never saw it; '–' without
    trials."""
    if not iterations:
        return "–"
    values = censored(iterations)
    never = int(np.isinf(values).sum())
    if never == len(values):
        return f"never (all {never})"
    q1, median, q3 = _quantiles(values)
    text = f"{median} ({q1} to {q3})"
    return f"{text}; never: {never}" if never else text


def _applies(event: str, row: dict) -> bool:
    """Whether the row's architecture can see the event: the interest crossing needs a
    module per sensory space (model babbling); the other events any architecture."""
    return event != INTEREST or architecture(row["architecture"]).modular


def discovery_lines(rows: Sequence[dict]) -> list[str]:
    """The report's section on discoveries.csv `rows` (`macob.report.write.discovery_rows`),
    one table row per condition in order; no section without rows."""
    if not rows:
        return []
    conditions: dict[str, list[dict]] = {}
    for row in rows:
        conditions.setdefault(row["condition"], []).append(row)
    events = [*EVENTS, *([INTEREST] if any(r[INTEREST] is not None for r in rows) else [])]
    table = [
        [
            trials[0]["architecture"],
            noise_label(trials[0]["noise"]),
            len(trials),
            *(
                event_summary([t[e] for t in trials]) if _applies(e, trials[0]) else "–"
                for e in events
            ),
        ]
        for trials in conditions.values()
    ]
    return [
        "## Discoveries",
        "",
        "When each condition's trials first moved the hand, grasped a stick and moved an object "
        "(a final position away from its rest), and for model babbling when a stick module's "
        "interest first exceeded the hand's: the iteration's median over the trials (Q1 to Q3); "
        'a trial that never did counts as later than every one that did ("> x": later than x, '
        "by how much unknown). The paper's story: "
        "hand, then sticks near 10,000 iterations, then objects near 20,000. Per trial: "
        "[discoveries.csv](discoveries.csv) (discoveries.png draws it).",
        "",
        md_table(["architecture", "noise", "trials", *(HEADINGS[e] for e in events)], table),
        "",
    ]
