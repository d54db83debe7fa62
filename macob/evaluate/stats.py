"""The statistics of the paper's tables (the paper's section V and Tables I, II).

five_numbers(values)        min, Q1, median, Q3, max (numpy percentiles, linear)
table_i_numbers(values)     the same truncated with int(), as Table I prints them
mann_whitney(lower, higher) one-sided Mann-Whitney U p-value that `lower` < `higher`
                            (scipy: the pooled values of the paper's tests)
exact_mann_whitney(lower, higher)
                            the same test exact, ties included: the permutation
                            distribution of the rank sum, enumerated by dynamic programming
                            (Monte-Carlo with its standard error beyond EXACT_CELLS)
smallest_p(n1, n2)          the smallest p-value that test can give with n1 and n2 values
paired_permutation(lower, higher)
                            one-sided exact paired test that `lower` < `higher`, pair by pair
p_at_n(p, n, n1, n2)        the p-value that an effect giving p with n values each gives with
                            n1 and n2 values
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from math import comb

import numpy as np
from numpy.typing import ArrayLike
from scipy import stats

FIVE = ("min", "q1", "median", "q3", "max")


def five_numbers(values: ArrayLike) -> tuple[float, float, float, float, float]:
    """(min, Q1, median, Q3, max) of a 1-D sample, numpy's linear-interpolation percentiles."""
    values = np.asarray(values, dtype=float).ravel()
    if values.size == 0:
        raise ValueError("five_numbers needs at least one value")
    low, q1, median, q3, high = (float(v) for v in np.percentile(values, [0, 25, 50, 75, 100]))
    return low, q1, median, q3, high


def table_i_numbers(values: ArrayLike) -> tuple[int, int, int, int, int]:
    """Table I's row of a pooled sample of cell counts: five_numbers truncated with int()."""
    low, q1, median, q3, high = five_numbers(values)
    return int(low), int(q1), int(median), int(q3), int(high)


@dataclass(frozen=True)
class Test:
    """One Mann-Whitney U test that `lower` < `higher`: U of `lower`, the one-sided p-value,
    the sample sizes, how p was computed ("exact", "monte-carlo" or "normal approximation")
    and its standard error (0 unless Monte-Carlo)."""

    statistic: float
    p: float
    n_lower: int
    n_higher: int
    method: str = "normal approximation"
    p_error: float = 0.0


def mann_whitney(lower: ArrayLike, higher: ArrayLike) -> Test:
    """One-sided Mann-Whitney U test (scipy) of the hypothesis that `lower` < `higher`.

    lower, higher: 1-D samples (pooled values of two conditions). The p-value is scipy's
    `mannwhitneyu(lower, higher, alternative="less")`: exact for small samples without ties,
    else the normal approximation with tie and continuity corrections (which can fall below
    1 / C(n1 + n2, n1) on tied or small samples: `exact_mann_whitney` does not)."""
    lower, higher = _samples(lower, higher)
    result = stats.mannwhitneyu(lower, higher, alternative="less")
    method = (
        "exact"
        if lower.size < 8
        and higher.size < 8
        and np.unique(np.concatenate([lower, higher])).size == lower.size + higher.size
        else "normal approximation"
    )
    return Test(float(result.statistic), float(result.pvalue), lower.size, higher.size, method)


# `exact_mann_whitney` enumerates while its table (n1 + 1) x (rank sum + 1) times the n1 + n2
# values it is updated with stays below this many cells (10 trials against 10: about 1e5;
# 100 against 100: about 1e8); beyond, MONTE_CARLO random orderings.
EXACT_CELLS = 500_000_000
MONTE_CARLO = 200_000
SEED = 0


def _samples(lower: ArrayLike, higher: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    lower = np.asarray(lower, dtype=float).ravel()
    higher = np.asarray(higher, dtype=float).ravel()
    if lower.size == 0 or higher.size == 0:
        raise ValueError("mann_whitney needs two non-empty samples")
    return lower, higher


def rank_sum_distribution(doubled_ranks: np.ndarray, n: int) -> np.ndarray:
    """The number of ways n of the values can be chosen with each sum of their doubled ranks:
    (sum + 1,) float64, index = the sum (doubled midranks are integers, ties included). A 0/1
    knapsack count over the values; its total is C(len(doubled_ranks), n)."""
    total = int(np.sort(doubled_ranks)[::-1][:n].sum())
    ways = np.zeros((n + 1, total + 1))
    ways[0, 0] = 1.0
    for r in doubled_ranks:
        ways[1:, r:] = ways[1:, r:] + ways[:-1, : total + 1 - r]
    return ways[n]


def exact_mann_whitney(lower: ArrayLike, higher: ArrayLike, exact_cells: int = EXACT_CELLS) -> Test:
    """One-sided Mann-Whitney U test that `lower` < `higher`, exact with ties: p is the share
    of the C(n1 + n2, n1) ways of labelling n1 of the pooled values `lower` whose rank sum
    (midranks) is at most the observed one. Enumerated (`rank_sum_distribution`) while the
    table has at most `exact_cells` cells x values; else MONTE_CARLO random labellings (fixed
    seed), p = (1 + hits) / (1 + draws) with its binomial standard error."""
    lower, higher = _samples(lower, higher)
    pooled = np.concatenate([lower, higher])
    doubled = np.rint(2 * stats.rankdata(pooled)).astype(np.int64)
    n1, n = lower.size, pooled.size
    observed = int(doubled[:n1].sum())
    u = observed / 2 - n1 * (n1 + 1) / 2
    size = (n1 + 1) * (int(np.sort(doubled)[::-1][:n1].sum()) + 1) * n
    if size <= exact_cells:
        ways = rank_sum_distribution(doubled, n1)
        return Test(
            u, float(min(1.0, ways[: observed + 1].sum() / ways.sum())), n1, higher.size, "exact"
        )
    rng = np.random.default_rng(SEED)
    hits = 0
    for start in range(0, MONTE_CARLO, 10_000):
        count = min(10_000, MONTE_CARLO - start)
        keys = rng.random((count, n))
        chosen = np.argpartition(keys, n1 - 1, axis=1)[:, :n1]
        hits += int(np.sum(doubled[chosen].sum(axis=1) <= observed))
    p = (1 + hits) / (1 + MONTE_CARLO)
    return Test(u, p, n1, higher.size, "monte-carlo", math.sqrt(p * (1 - p) / MONTE_CARLO))


def smallest_p(n_lower: int, n_higher: int, exact: bool = False) -> float:
    """The p-value of two completely separated samples of these sizes (every `lower` value
    below every `higher` one, no ties): no data of these sizes can give less. With
    exact=True, that of `exact_mann_whitney`: 1 / C(n1 + n2, n1) (5.4e-6 for 10 against 10,
    7.3e-12 for 20 against 20); else that of `mann_whitney` (scipy), the normal approximation
    beyond small samples (9.1e-5 and 3.4e-8 there)."""
    if exact:
        return 1 / comb(n_lower + n_higher, n_lower)
    lower = np.arange(n_lower, dtype=float)
    return mann_whitney(lower, n_lower + np.arange(n_higher, dtype=float)).p


def paired_permutation(lower: ArrayLike, higher: ArrayLike) -> Test:
    """One-sided exact paired permutation test that `lower` < `higher`, pair by pair (the same
    seeds run two ways): p is the share of the 2^n sign flips of the differences higher - lower
    whose sum is at least the observed one (the observed included: floor 2^-n, 9.8e-4 for 10
    pairs). statistic: the mean difference. Up to 20 pairs (2^20 flips)."""
    lower, higher = _samples(lower, higher)
    if lower.size != higher.size or lower.size > 20:
        raise ValueError(
            f"paired_permutation: two samples of the same size <= 20 expected, got "
            f"{lower.size} and {higher.size}"
        )
    d = higher - lower
    signs = 1 - 2 * ((np.arange(2**d.size)[:, None] >> np.arange(d.size)) & 1)
    sums = signs @ d
    observed = d.sum()
    p = float(np.mean(sums >= observed - 1e-9 * max(1.0, np.abs(d).sum())))
    return Test(float(d.mean()), p, lower.size, higher.size, "exact")


def p_at_n(p: float, n: int, n_lower: int, n_higher: int) -> float:
    """The one-sided p-value with n_lower and n_higher values of an effect that gives p with n
    values on each side: the same probability of superiority U / (n1 n2), in the normal
    approximation of the Mann-Whitney U test, whose z-score grows as
    sqrt(n1 n2 / (n1 + n2 + 1)) (no tie or continuity correction). With fewer values than n, a
    bound such as the paper's p < 1e-100 over 200,000 values becomes the larger p-value that
    the weakest effect it allows gives at this n."""
    if not 0 < p < 1 or min(n, n_lower, n_higher) < 1:
        raise ValueError(
            f"p_at_n: p in (0, 1) and sizes >= 1 expected, got p={p!r}, n={n!r}, "
            f"n1={n_lower!r}, n2={n_higher!r}"
        )
    scale = math.sqrt((n_lower * n_higher / (n_lower + n_higher + 1)) / (n * n / (2 * n + 1)))
    return float(stats.norm.sf(stats.norm.isf(p) * scale))


def format_p(p: float) -> str:
    """A p-value for a table: 3 significant digits, '< 1e-300' below the float range."""
    if p == 0:
        return "< 1e-300"
    if p >= 0.001:
        return f"{p:.3f}"
    return f"{p:.1e}"
