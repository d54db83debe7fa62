"""Who discovers the tools first, the trial as the unit: does each active architecture (one
whose chooser reads interest: M-NN-AMB, M-LWLR-AMB) grasp a stick, move an object and (model
babbling) let a stick module's interest pass the hand's earlier than each other architecture of
the study, at the same noise?

The input is a report's discoveries.csv (`macob.report.write.discovery_rows`: per trial the
first iteration of each event, empty where it never happened). Per (event, noise, active
architecture, other architecture): each side's median iteration with its quartiles
(`macob.report.timeline.event_summary`, a trial without the event later than every trial
with it), the exact one-sided Mann-Whitney p that the active architecture's iterations are
lower ("earlier") and that they are higher ("later"), with a trial that never saw the event
ranked after every one that did and tied with the others that never did (`exact_mann_whitney`),
the floor 1 / C(n1 + n2, n1) at these numbers of trials, and Holm's adjustment of the "earlier"
p-values over every row, and of the "later" ones. Two active architectures are tested once,
in the rows' order. The first hand movement is not tested: a random first command moves
the hand, so it is iteration 1 in every trial of every study so far.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Sequence
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import numpy as np

from macob.evaluate.discoveries import INTEREST
from macob.evaluate.stats import exact_mann_whitney, format_p, smallest_p
from macob.exploration.registry import Architecture, architecture
from macob.report.compare import holm
from macob.report.tables import md_table, noise_label
from macob.report.timeline import HEADINGS, censored, event_summary

TESTED = ("stick", "object", INTEREST)
ALPHA = 0.05
COLUMNS = ("condition", "architecture", "noise", "index", "seed", "hand", "stick", "object")


@dataclass(frozen=True)
class Order:
    """One test (module docstring): the event, the noise, the two architectures, their numbers
    of trials and median iterations (with quartiles, as text), and the p-values."""

    event: str
    noise: float
    active: str
    other: str
    trials_active: int
    trials_other: int
    median_active: str
    median_other: str
    p_earlier: float
    p_later: float
    p_floor: float
    p_holm_earlier: float
    p_holm_later: float


def _iteration(text: str, where: str) -> int | None:
    if text == "":
        return None
    try:
        value = int(text)
    except ValueError:
        raise ValueError(
            f"{where}: expected an iteration count or an empty cell, got {text!r}"
        ) from None
    if value < 1:
        raise ValueError(f"{where}: expected an iteration count >= 1, got {value}")
    return value


def read_discoveries(path: str | Path) -> list[dict]:
    """The rows of a report's discoveries.csv: condition, architecture, noise (float), index,
    seed, and per event its first iteration (int) or None. ValueError names a missing column
    or a bad cell."""
    path = Path(path)
    with open(path, newline="") as f:
        reader = csv.DictReader(f)
        missing = [c for c in COLUMNS if c not in (reader.fieldnames or [])]
        if missing:
            raise ValueError(
                f"{path}: expected the columns {', '.join(COLUMNS)}; missing {missing}"
            )
        rows = []
        for line, raw in enumerate(reader, start=2):
            where = f"{path} line {line}"
            try:
                noise = float(raw["noise"])
            except ValueError:
                raise ValueError(f"{where}: expected a noise level, got {raw['noise']!r}") from None
            events = ("hand", "stick", "object", *([INTEREST] if INTEREST in raw else []))
            rows.append(
                {
                    "condition": raw["condition"],
                    "architecture": raw["architecture"],
                    "noise": noise,
                    "index": raw["index"],
                    "seed": raw["seed"],
                    **{e: _iteration(raw[e] or "", f"{where}, {e}") for e in events},
                }
            )
    return rows


def _iterations(trials: Sequence[dict], event: str) -> list[int | None]:
    return [t.get(event) for t in trials]


def _has(event: str, arch: Architecture) -> bool:
    """Whether `arch` can see `event`: the interest crossing needs a module per space."""
    return event != INTEREST or arch.modular


def _labels(groups: dict[str, list[dict]]) -> dict[str, str]:
    """How the tables name each condition: its architecture, or its condition name where two
    conditions of the study share an architecture and a noise level (e.g. two interest forms)."""
    kinds = [(rows[0]["noise"], rows[0]["architecture"]) for rows in groups.values()]
    return {
        name: rows[0]["architecture"] if kinds.count(kind) == 1 else name
        for (name, rows), kind in zip(groups.items(), kinds, strict=True)
    }


def discovery_order(rows: Sequence[dict]) -> list[Order]:
    """The tests of the module docstring over discoveries.csv `rows`, ordered by event, then
    the conditions of active architectures and the conditions at their noise they are tested
    against, in the rows' order; [] when the study has no active architecture. A condition is
    named by its architecture (`_labels`)."""
    groups: dict[str, list[dict]] = {}
    for row in rows:
        groups.setdefault(row["condition"], []).append(row)
    label = _labels(groups)
    arch = {name: architecture(trials[0]["architecture"]) for name, trials in groups.items()}
    noise = {name: trials[0]["noise"] for name, trials in groups.items()}
    keys = list(groups)
    pairs = [
        (first, second)
        for i, first in enumerate(keys)
        if arch[first].reads_interest
        for j, second in enumerate(keys)
        if noise[second] == noise[first]
        and j != i
        and (j > i or not arch[second].reads_interest)  # two active ones once
    ]
    raw = []
    for event in (e for e in TESTED if any(e in row for row in rows)):
        for first, second in pairs:
            if not _has(event, arch[second]):
                continue
            a, b = _iterations(groups[first], event), _iterations(groups[second], event)
            va, vb = censored(a), censored(b)
            raw.append(
                Order(
                    event,
                    noise[first],
                    label[first],
                    label[second],
                    len(a),
                    len(b),
                    event_summary(a),
                    event_summary(b),
                    exact_mann_whitney(va, vb).p,
                    exact_mann_whitney(vb, va).p,
                    smallest_p(len(a), len(b), exact=True),
                    np.nan,
                    np.nan,
                )
            )
    if not raw:
        return []
    earlier, later = holm([o.p_earlier for o in raw]), holm([o.p_later for o in raw])
    return [
        Order(**{**asdict(o), "p_holm_earlier": float(e), "p_holm_later": float(la)})
        for o, e, la in zip(raw, earlier, later, strict=True)
    ]


def order_csv(orders: Sequence[Order]) -> str:
    """The tests as CSV, one row per `Order`, its fields as columns (p-values in full)."""
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow([f.name for f in fields(Order)])
    for o in orders:
        writer.writerow(
            [
                repr(v) if isinstance(v, float) and f.name.startswith("p_") else v
                for f, v in zip(fields(Order), asdict(o).values(), strict=True)
            ]
        )
    return out.getvalue()


def order_table(orders: Sequence[Order]) -> str:
    """The tests as a markdown table."""
    return md_table(
        [
            "event",
            "noise",
            "active",
            "median (Q1 to Q3)",
            "other",
            "median (Q1 to Q3)",
            "trials",
            "p earlier",
            "p later",
            "floor",
            "Holm (earlier)",
            "Holm (later)",
        ],
        [
            [
                HEADINGS[o.event],
                noise_label(o.noise),
                o.active,
                o.median_active,
                o.other,
                o.median_other,
                f"{o.trials_active} v {o.trials_other}",
                format_p(o.p_earlier),
                format_p(o.p_later),
                format_p(o.p_floor),
                format_p(o.p_holm_earlier),
                format_p(o.p_holm_later),
            ]
            for o in orders
        ],
    )


ORDER_TABLE = "discovery_order.csv"


def order_lines(orders: Sequence[Order]) -> list[str]:
    """report.md's paragraph on the tests (after the Discoveries table): what was tested, then
    the comparisons that pass Holm's adjustment in either direction, as a table; nothing
    without tests."""
    if not orders:
        return []
    passing = [
        (o, direction, p, holm_p)
        for o in orders
        for direction, p, holm_p in (
            ("earlier", o.p_earlier, o.p_holm_earlier),
            ("later", o.p_later, o.p_holm_later),
        )
        if holm_p < ALPHA
    ]
    smallest = min(min(o.p_holm_earlier, o.p_holm_later) for o in orders)
    lines = [
        "Whether the active architectures get there first, the trial as the unit "
        f"([{ORDER_TABLE}]({ORDER_TABLE})): each active architecture against each other one at "
        "its noise, the exact one-sided Mann-Whitney test that its iterations are earlier and "
        "that they are later (a trial that never did ranked last), Holm's adjustment over the "
        f"{len(orders)} comparisons in each direction. "
        + (
            f"{len(passing)} pass at 0.05:"
            if passing
            else f"None passes at 0.05 (the smallest adjusted p is {format_p(smallest)})."
        ),
        "",
    ]
    if passing:
        lines += [
            md_table(
                [
                    "event",
                    "noise",
                    "active",
                    "direction",
                    "other",
                    "medians",
                    "trials",
                    "p",
                    "Holm",
                ],
                [
                    [
                        HEADINGS[o.event],
                        noise_label(o.noise),
                        o.active,
                        direction,
                        o.other,
                        f"{o.median_active} against {o.median_other}",
                        f"{o.trials_active} v {o.trials_other}",
                        format_p(p),
                        format_p(holm_p),
                    ]
                    for o, direction, p, holm_p in passing
                ],
            ),
            "",
        ]
    return lines
