"""What an exact replica of the paper would show with fewer values: the spread of a Table I median.

The paper gives each Table I condition's distribution of cells by five numbers over its 200
values (min, Q1, median, Q3, max). `paper_quantile` is the distribution they define under one
assumption: its quantile function is linear in log(cells) between them (cells >= 1; a repeated
number, such as F-NN-RGB's min = Q1 = 1, is a point mass holding that quarter). `replica_median`
draws many studies of n values from it and says how often their median falls within a tolerance
of the paper's median, and between which values it falls 90% of the time. A miss that an exact
replica would also make most of the time at this n (a bimodal condition, few values) is then
told apart from a miss that points at a difference. The values are drawn independently; the two
spaces of one trial share its database and are not, so a real study's median spreads somewhat
more than the replica's (its 90% range is, if anything, too narrow).

`replica_pass_shares` asks the same of a comparison: how often an exact replica with a study's
sample sizes passes a one-sided Mann-Whitney test between two conditions (or pooled groups of
them), per pair and for all pairs of a claim at once (each condition drawn once per replica
study and shared by its pairs, as in a real study). A claim that an exact replica passes only
half the time at this n can fail without anything being wrong.

The draws use a fixed seed: the same arguments give the same answer (and the same report).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from scipy import stats

PROBABILITIES = (0.0, 0.25, 0.5, 0.75, 1.0)  # of the five numbers
DRAWS = 20_000
PASS_DRAWS = 5_000  # replica studies per claim in `replica_pass_shares`
SEED = 0


def paper_quantile(five: tuple[float, ...], u: np.ndarray) -> np.ndarray:
    """The quantile function of the five numbers (min, Q1, median, Q3, max; all >= 1, in order)
    at u (any shape, in [0, 1]): log-linear between them. Same shape as u."""
    if len(five) != 5 or min(five) < 1 or list(five) != sorted(five):
        raise ValueError(f"paper_quantile: five increasing numbers >= 1 expected, got {five!r}")
    return np.exp(np.interp(u, PROBABILITIES, np.log(np.asarray(five, dtype=float))))


@dataclass(frozen=True)
class ReplicaMedian:
    """The median of n values drawn from the paper's distribution, over `DRAWS` studies.

    within: the share of studies whose median is within +-tolerance of the paper's median
    low, high: the 5th and 95th percentiles of the median (cells)
    """

    within: float
    low: float
    high: float


def replica_median(five: tuple[float, ...], n: int, tolerance: float) -> ReplicaMedian:
    """`ReplicaMedian` of n >= 1 values drawn from `paper_quantile(five)`; tolerance relative
    (0.25: +-25%)."""
    if int(n) != n or n < 1:
        raise ValueError(f"replica_median: n must be a positive integer, got {n!r}")
    rng = np.random.default_rng(SEED)
    medians = np.median(paper_quantile(five, rng.random((DRAWS, int(n)))), axis=1)
    within = float(np.mean(np.abs(medians / five[2] - 1.0) <= tolerance))
    low, high = np.percentile(medians, [5.0, 95.0])
    return ReplicaMedian(within=within, low=float(low), high=float(high))


@dataclass(frozen=True)
class ReplicaPasses:
    """How often exact replica studies pass a claim's tests, over `PASS_DRAWS` studies.

    pairs: per pair (in the order given), the share whose test passes
    every: the share in which every pair passes at once
    """

    pairs: tuple[float, ...]
    every: float


def replica_pass_shares(
    fives: Mapping[str, tuple[float, ...]],
    sizes: Mapping[str, int],
    pairs: list[tuple[tuple[str, ...], tuple[str, ...], float]],
    values_per_trial: int = 1,
) -> ReplicaPasses:
    """`ReplicaPasses` of replica studies drawing sizes[name] trials of each condition, each
    trial the mean of `values_per_trial` values drawn from `paper_quantile(fives[name])`,
    truncated to whole cells as Table I counts them (values_per_trial 2: a trial's mean cells
    over its two spaces, the value the trial-level tests compare).

    pairs: (the conditions pooled on the side with the smaller values, those on the side with
    the larger values, the p-value to pass); a pair passes when the one-sided Mann-Whitney U
    test (scipy, normal approximation with tie correction and continuity correction) that the
    first side is smaller gives p below its threshold.
    """
    if not pairs:
        raise ValueError("replica_pass_shares: no pairs to test")
    for name in sorted(fives):
        if int(sizes[name]) != sizes[name] or sizes[name] < 1:
            raise ValueError(
                f"replica_pass_shares: the size of {name} must be a positive "
                f"integer, got {sizes[name]!r}"
            )
    rng = np.random.default_rng(SEED)
    cells = {
        name: np.floor(
            paper_quantile(fives[name], rng.random((PASS_DRAWS, sizes[name], values_per_trial)))
        ).mean(axis=2)
        for name in sorted(fives)
    }
    passed = []
    for lower, higher, threshold in pairs:
        x = np.concatenate([cells[name] for name in lower], axis=1)
        y = np.concatenate([cells[name] for name in higher], axis=1)
        p = stats.mannwhitneyu(x, y, alternative="less", axis=1, method="asymptotic").pvalue
        passed.append(p < threshold)
    passes = np.asarray(passed)
    return ReplicaPasses(
        pairs=tuple(float(v) for v in passes.mean(axis=1)), every=float(passes.all(axis=0).mean())
    )
