"""Brute-force oracles the statistics tests compare against: every labelling or sign flip listed."""

import itertools

import numpy as np


def brute_paired_two_sided(a, b) -> float:
    """Two-sided sign-flip p of the pairs' differences b - a (a[i] with b[i]): twice the smaller
    share of the 2^n flips whose sum is as extreme as the observed one, at most 1."""
    d = np.asarray(b, dtype=float) - np.asarray(a, dtype=float)
    sums = np.array([np.dot(s, d) for s in itertools.product((1, -1), repeat=len(d))])
    observed = d.sum()
    tol = 1e-9 * max(1.0, np.abs(d).sum())
    return min(1.0, 2 * min(np.mean(sums >= observed - tol), np.mean(sums <= observed + tol)))
