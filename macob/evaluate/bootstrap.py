"""Cluster-bootstrap intervals over trials: the trial, not the pooled value, is resampled.

A condition's Table I median pools 2 values per trial (its two spaces), its Table II median
2 x goals errors per trial; those of one trial share its database and are not independent. A
bootstrap draw takes as many trials as the condition has, with replacement, pools all values of
the trials drawn (a trial drawn twice counts twice) and takes the median; the 95% interval is
the 2.5th and 97.5th percentiles of DRAWS such medians (percentile interval, fixed seed: the
same values give the same interval).

    median_interval(by_trial)   (low, high) of the pooled median of (trials, k) values
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

DRAWS = 4000
LEVEL = 0.95
SEED = 0


def resampled_medians(by_trial: ArrayLike, draws: int = DRAWS, seed: int = SEED) -> np.ndarray:
    """The pooled median of `draws` cluster-bootstrap resamples of by_trial: (trials, k) values
    (k per trial), as `numpy.median` of the resample's trials * k values; (draws,) float64.

    Each draw counts how often each trial is taken (multinomial); its median is read off the
    values sorted once: the trials * k / 2-th and the next order statistics of the resample
    (averaged when trials * k is even; exactly numpy's median of the pooled resample), found by
    a binary search on the resample's cumulative count, a trial's count times its values at or
    below a position."""
    values = np.asarray(by_trial, dtype=float)
    if values.ndim != 2 or values.shape[0] < 1 or values.shape[1] < 1:
        raise ValueError(
            f"resampled_medians: (trials, k) values expected, got shape {values.shape}"
        )
    trials, k = values.shape
    order = np.argsort(values, axis=None, kind="stable")
    sorted_values = values.ravel()[order]
    below = np.cumsum(np.eye(trials, dtype=np.int64)[order // k], axis=0)  # (trials * k, trials)
    total = trials * k
    counts = np.random.default_rng(seed).multinomial(
        trials, np.full(trials, 1 / trials), size=draws
    )
    middle = []
    for rank in ((total - 1) // 2 + 1, total // 2 + 1):  # 1-based order statistics
        low, high = np.zeros(draws, dtype=np.int64), np.full(draws, total - 1)
        while np.any(low < high):
            mid = (low + high) // 2
            reached = np.einsum("dt,dt->d", below[mid], counts) >= rank
            high, low = np.where(reached, mid, high), np.where(reached, low, mid + 1)
        middle.append(sorted_values[low])
    return (middle[0] + middle[1]) / 2


def median_interval(
    by_trial: ArrayLike, draws: int = DRAWS, seed: int = SEED
) -> tuple[float, float]:
    """The LEVEL cluster-bootstrap percentile interval of the pooled median of by_trial:
    (trials, k) values. One trial gives the interval of its own values' median: (m, m)."""
    medians = resampled_medians(by_trial, draws, seed)
    tail = 100 * (1 - LEVEL) / 2
    low, high = np.percentile(medians, [tail, 100 - tail])
    return float(low), float(high)
