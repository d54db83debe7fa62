"""The statistics of the paper's tables (spec 5.1, 5.2, 8).

    five_numbers(values)        min, Q1, median, Q3, max (numpy percentiles, linear)
    table_i_numbers(values)     the same truncated with int(), as Table I prints them
    mann_whitney(lower, higher) one-sided Mann-Whitney U p-value that `lower` < `higher`
    smallest_p(n1, n2)          the smallest p-value that test can give with n1 and n2 values
    p_at_n(p, n, n1, n2)        the p-value that an effect giving p with n values each gives with
                                n1 and n2 values
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from math import comb

import numpy as np
from scipy import stats

FIVE = ("min", "q1", "median", "q3", "max")


def five_numbers(values) -> tuple[float, float, float, float, float]:
    """(min, Q1, median, Q3, max) of a 1-D sample, numpy's linear-interpolation percentiles."""
    values = np.asarray(values, dtype=float).ravel()
    if values.size == 0:
        raise ValueError("five_numbers needs at least one value")
    q = np.percentile(values, [0, 25, 50, 75, 100])
    return tuple(float(v) for v in q)


def table_i_numbers(values) -> tuple[int, int, int, int, int]:
    """Table I's row of a pooled sample of cell counts: five_numbers truncated with int()."""
    return tuple(int(v) for v in five_numbers(values))


@dataclass(frozen=True)
class Test:
    """One Mann-Whitney U test that `lower` < `higher`."""

    statistic: float
    p: float
    n_lower: int
    n_higher: int


def mann_whitney(lower, higher, exact_up_to: int = 0) -> Test:
    """One-sided Mann-Whitney U test (scipy) of the hypothesis that `lower` < `higher`.

    lower, higher: 1-D samples (pooled values of two conditions). The p-value is scipy's
    `mannwhitneyu(lower, higher, alternative="less")` (exact for small samples without ties,
    else the normal approximation with continuity correction), or, when the two samples have at
    most `exact_up_to` orderings (C(n1 + n2, n1)) and two values each, the exact permutation
    p-value, ties included (the normal approximation can fall below 1 / C(n1 + n2, n1) on tied
    small samples).
    """
    lower = np.asarray(lower, dtype=float).ravel()
    higher = np.asarray(higher, dtype=float).ravel()
    if lower.size == 0 or higher.size == 0:
        raise ValueError("mann_whitney needs two non-empty samples")
    method = "auto"
    if min(lower.size, higher.size) > 1 and \
            comb(lower.size + higher.size, lower.size) <= exact_up_to:
        method = stats.PermutationMethod(n_resamples=np.inf)
    result = stats.mannwhitneyu(lower, higher, alternative="less", method=method)
    return Test(float(result.statistic), float(result.pvalue), lower.size, higher.size)


def smallest_p(n_lower: int, n_higher: int, exact_up_to: int = 0) -> float:
    """The p-value of `mann_whitney` for two completely separated samples of these sizes (every
    `lower` value below every `higher` one, no ties): no data of these sizes can give less.
    1 / C(n1 + n2, n1) where the test is exact, its normal approximation where it is not."""
    lower = np.arange(n_lower, dtype=float)
    return mann_whitney(lower, n_lower + np.arange(n_higher, dtype=float), exact_up_to).p


def p_at_n(p: float, n: int, n_lower: int, n_higher: int) -> float:
    """The one-sided p-value with n_lower and n_higher values of an effect that gives p with n
    values on each side: the same probability of superiority U / (n1 n2), in the normal
    approximation of the Mann-Whitney U test, whose z-score grows as
    sqrt(n1 n2 / (n1 + n2 + 1)) (no tie or continuity correction). With fewer values than n, a
    bound such as the paper's p < 1e-100 over 200,000 values becomes the larger p-value that
    the weakest effect it allows gives at this n."""
    if not 0 < p < 1 or min(n, n_lower, n_higher) < 1:
        raise ValueError(f"p_at_n: p in (0, 1) and sizes >= 1 expected, got p={p!r}, n={n!r}, "
                         f"n1={n_lower!r}, n2={n_higher!r}")
    scale = math.sqrt((n_lower * n_higher / (n_lower + n_higher + 1)) / (n * n / (2 * n + 1)))
    return float(stats.norm.sf(stats.norm.isf(p) * scale))


def format_p(p: float) -> str:
    """A p-value for a table: 3 significant digits, '< 1e-300' below the float range."""
    if p == 0:
        return "< 1e-300"
    if p >= 0.001:
        return f"{p:.3f}"
    return f"{p:.1e}"
