"""Two studies' conditions side by side, the trial as the unit (`macob compare A B`).

A and B are report directories (a sweep directory after `macob report`, or a committed one
under docs/results/); each condition named in both trials.csv files is compared on three
measures:

    cells        Table I: the pooled median of the trial's two values (the cells of magnetic1
                 and hookloop1); the test's value per trial is their mean
    error_NN     Table II: the median over trials of each trial's median NN error (arm lengths)
    error_LWLR   the same with LWLR exploitation

Per condition and measure: each study's median with its 95% cluster-bootstrap interval over
trials (`macob.evaluate.bootstrap`), the ratio A / B of the medians with a percentile interval
(the two studies' trials resampled independently), and the two-sided exact Mann-Whitney test
of the trials' values (twice the smaller one-sided p, at most 1; `exact_mann_whitney`), its
floor at these numbers of trials, and Holm's step-down adjustment over every row of the
comparison. A difference is claimed only where the adjusted p is below 0.05.

`paired` (`--paired`): for two studies that ran the same seeds in different worlds (the
rule-based and the contact world; the kinematic tenth and mujoco-100k), only the trials of a
condition that both ran with the same seed, as pairs: the exact two-sided sign-flip
permutation test of the pairs' differences (`paired_permutation`, floor 2 / 2^pairs, at most 20
pairs) and the ratio's interval from the pairs resampled together.

`compare_within` (`macob compare A --within`): one study's own conditions, every two at the same
noise, the same rows unpaired, Holm's adjustment within each measure.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Sequence
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np

from macob.evaluate.bootstrap import DRAWS, LEVEL, median_interval, resampled_medians
from macob.evaluate.exploration import TABLE_SPACES
from macob.evaluate.stats import exact_mann_whitney, format_p, paired_permutation, smallest_p

__all__ = [
    "MEASURES",
    "Comparison",
    "compare_studies",
    "compare_within",
    "comparison_csv",
    "comparison_table",
    "holm",
    "two_sided",
]

MEASURES = ("cells", "error_NN", "error_LWLR")
ALPHA = 0.05
TRIALS = "trials.csv"


@dataclass(frozen=True)
class Comparison:
    """One condition and measure of A against B (module docstring); medians, intervals and
    ratios in the measure's unit (cells, or arm lengths)."""

    condition: str
    measure: str
    n_a: int
    n_b: int
    median_a: float
    median_a_ci_low: float
    median_a_ci_high: float
    median_b: float
    median_b_ci_low: float
    median_b_ci_high: float
    ratio: float
    ratio_ci_low: float
    ratio_ci_high: float
    p_two_sided: float
    p_method: str
    p_floor: float
    p_holm: float
    verdict: str


def _trials(directory: Path) -> dict[str, list[dict[str, str]]]:
    """trials.csv's rows by condition, in file order."""
    path = directory / TRIALS
    if not path.is_file():
        raise ValueError(
            f"{directory}: no {TRIALS} (run `macob report` on a sweep directory first)"
        )
    by_condition: dict[str, list[dict[str, str]]] = {}
    with open(path, newline="") as handle:
        for row in csv.DictReader(handle):
            by_condition.setdefault(row["condition"], []).append(row)
    return by_condition


def _values(rows: list[dict[str, str]], measure: str) -> np.ndarray:
    """(trials, k) values of one measure: k = 2 spaces for cells, 1 for an error."""
    if measure == "cells":
        return np.array([[float(r[f"cells_{s}"]) for s in TABLE_SPACES] for r in rows])
    return np.array([[float(r[f"median_{measure}"])] for r in rows])


def _ratio_interval(a: np.ndarray, b: np.ndarray, paired: bool) -> tuple[float, float]:
    """Percentile interval of median(A) / median(B): the two studies' trials resampled
    independently, or (paired) the pairs resampled together (the same draws of trial counts)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        ratios = resampled_medians(a, DRAWS, seed=0) / resampled_medians(
            b, DRAWS, seed=0 if paired else 1
        )
    tail = 100 * (1 - LEVEL) / 2
    low, high = np.percentile(ratios, [tail, 100 - tail])
    return float(low), float(high)


def two_sided(a: np.ndarray, b: np.ndarray, paired: bool = False) -> tuple[float, str, float]:
    """(p, method, floor) of the two-sided exact test of a (n_a,) against b (n_b,): Mann-Whitney,
    or (paired, a[i] with b[i]) the sign-flip permutation test of the differences."""
    if paired:
        less, greater = paired_permutation(a, b), paired_permutation(b, a)
        return min(1.0, 2 * min(less.p, greater.p)), "exact paired", min(1.0, 2 * 0.5 ** len(a))
    less, greater = exact_mann_whitney(a, b), exact_mann_whitney(b, a)
    floor = min(1.0, 2 * smallest_p(len(a), len(b), exact=True))
    return min(1.0, 2 * min(less.p, greater.p)), less.method, floor


def _paired_rows(
    rows_a: list[dict[str, str]], rows_b: list[dict[str, str]], name: str
) -> tuple[list[dict[str, str]], list[dict[str, str]]]:
    """The trials of one condition that A and B ran with the same seed, as pairs in A's order."""
    by_seed = {r["seed"]: r for r in rows_b}
    pairs = [(r, by_seed[r["seed"]]) for r in rows_a if r["seed"] in by_seed]
    if not pairs:
        raise ValueError(f"{name}: no trial seed in both studies; compare them without --paired")
    return [a for a, _ in pairs], [b for _, b in pairs]


def holm(p_values: Sequence[float]) -> np.ndarray:
    """Holm's step-down adjusted p-values of p (m,), each at most 1, in the given order."""
    p = np.asarray(p_values, dtype=float)
    order = np.argsort(p, kind="stable")
    adjusted = np.minimum(1.0, np.maximum.accumulate((len(p) - np.arange(len(p))) * p[order]))
    out = np.empty_like(p)
    out[order] = adjusted
    return out


def compare_studies(a: str | Path, b: str | Path, paired: bool = False) -> list[Comparison]:
    """Every condition in both A's and B's trials.csv (in A's order) x `MEASURES`; `paired`:
    only the trials both ran with the same seed, as pairs (same seeds, other worlds). Holm's
    adjustment runs over every row."""
    rows_a, rows_b = _trials(Path(a)), _trials(Path(b))
    common = [name for name in rows_a if name in rows_b]
    if not common:
        raise ValueError(f"{a} and {b} have no condition in common")
    sides = []
    for name in common:
        chosen_a, chosen_b = rows_a[name], rows_b[name]
        if paired:
            chosen_a, chosen_b = _paired_rows(chosen_a, chosen_b, name)
        sides.append((name, chosen_a, chosen_b))
    return _adjusted([_compared(*side, measure, paired) for side in sides for measure in MEASURES])


def compare_within(directory: str | Path) -> list[Comparison]:
    """Every two conditions of one study at the same noise, A before B in trials.csv's order
    (`condition` "A vs B"), x `MEASURES`, unpaired; Holm's adjustment runs within each measure
    (each is one question, e.g. which architecture explores most: with 6 trials against 6 the
    exact floor, 2 / C(12, 6) = 0.0022, survives 21 pairs, not 63)."""
    rows = _trials(Path(directory))
    noise = {name: trials[0]["noise"] for name, trials in rows.items()}
    pairs = [
        (f"{x} vs {y}", rows[x], rows[y])
        for i, x in enumerate(rows)
        for y in list(rows)[i + 1 :]
        if float(noise[x]) == float(noise[y])
    ]
    if not pairs:
        raise ValueError(f"{directory}: fewer than two conditions at one noise level")
    out: list[Comparison] = []
    for measure in MEASURES:
        out += _adjusted([_compared(*pair, measure, False) for pair in pairs])
    return out


def _compared(
    name: str,
    rows_a: list[dict[str, str]],
    rows_b: list[dict[str, str]],
    measure: str,
    paired: bool,
) -> Comparison:
    """One row, before Holm's adjustment: A's trials against B's on one measure."""
    va, vb = _values(rows_a, measure), _values(rows_b, measure)
    p, method, floor = two_sided(va.mean(axis=1), vb.mean(axis=1), paired)
    median_a, median_b = float(np.median(va)), float(np.median(vb))
    (a_low, a_high), (b_low, b_high) = median_interval(va), median_interval(vb)
    ratio_low, ratio_high = _ratio_interval(va, vb, paired)
    return Comparison(
        condition=name,
        measure=measure,
        n_a=len(va),
        n_b=len(vb),
        median_a=median_a,
        median_a_ci_low=a_low,
        median_a_ci_high=a_high,
        median_b=median_b,
        median_b_ci_low=b_low,
        median_b_ci_high=b_high,
        ratio=median_a / median_b if median_b else float("nan"),
        ratio_ci_low=ratio_low,
        ratio_ci_high=ratio_high,
        p_two_sided=p,
        p_method=method,
        p_floor=floor,
        p_holm=float("nan"),
        verdict="",
    )


def _adjusted(raw: list[Comparison]) -> list[Comparison]:
    """The rows with Holm's adjustment over all of them and their verdicts."""
    adjusted = holm([r.p_two_sided for r in raw])
    out = []
    for r, p_holm in zip(raw, adjusted, strict=True):
        verdict = "no difference shown"
        if p_holm < ALPHA:
            verdict = "A higher" if r.median_a > r.median_b else "A lower"
        out.append(replace(r, p_holm=float(p_holm), verdict=verdict))
    return out


def comparison_csv(rows: Sequence[Comparison]) -> str:
    """The rows as CSV, one column per `Comparison` field."""
    buffer = io.StringIO()
    fields = list(Comparison.__dataclass_fields__)
    writer = csv.DictWriter(buffer, fieldnames=fields, lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow(asdict(row))
    return buffer.getvalue()


def comparison_table(rows: Sequence[Comparison], labels: tuple[str, str] = ("A", "B")) -> str:
    """The rows as a markdown table: medians [95% intervals], ratio, p (two-sided, Holm)."""

    def number(value: float, measure: str) -> str:
        return f"{value:.0f}" if measure == "cells" else f"{value:.3f}"

    la, lb = labels
    lines = [
        f"| condition | measure | {la}: n, median [95%] | {lb}: n, median [95%] | "
        f"{la} / {lb} [95%] | p two-sided (floor) | Holm | |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        m = r.measure
        lines.append(
            f"| {r.condition} | {m} | {r.n_a}, {number(r.median_a, m)} "
            f"[{number(r.median_a_ci_low, m)}, {number(r.median_a_ci_high, m)}] | {r.n_b}, "
            f"{number(r.median_b, m)} [{number(r.median_b_ci_low, m)}, "
            f"{number(r.median_b_ci_high, m)}] | {r.ratio:.2f} [{r.ratio_ci_low:.2f}, "
            f"{r.ratio_ci_high:.2f}] | {format_p(r.p_two_sided)} ({format_p(r.p_floor)}) | "
            f"{format_p(r.p_holm)} | {r.verdict.replace('A ', la + ' ')} |"
        )
    return "\n".join(lines) + "\n"
