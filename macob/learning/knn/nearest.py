"""Exact distances to a few stored points, by `GrowingIndex`'s fixed distance formula.

`fixed_distance` is `macob.learning.knn.distance.distances_to` for one difference: the squares added
in coordinate order, then the square root, no fused operations, so the values are bit for bit
those of the index. The loops below use it in one compiled call (numba, cached on disk) instead
of a dozen small numpy calls each:

* `nearest_of`: the last step of a k = 1 query (the NN inverse and the interest model ask one
  per iteration): the exact distances of the trees' candidates and of the brute-force buffer,
  and the nearest with ties to the lowest unique;
* `distances_of`: the exact distances of candidate rows, one query per row of candidates (the
  candidates of a k-NN query, a neighbourhood's members);
* `distances_between`: the exact distances of the rows lo .. hi - 1 (the brute-force buffer).

The Python bodies (`.py_func`) are the readable reference, tested equal.
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = ["distances_between", "distances_of", "fixed_distance", "nearest_of"]


@numba.njit(cache=True)
def fixed_distance(p: np.ndarray, q: np.ndarray) -> float:
    """|p - q| for p, q (dim,) float64: ((p0-q0)^2 + (p1-q1)^2) + (p2-q2)^2 + ..., then sqrt."""
    t = p[0] - q[0]
    acc = t * t
    for j in range(1, len(q)):
        t = p[j] - q[j]
        acc += t * t
    return math.sqrt(acc)


@numba.njit(cache=True)
def nearest_of(
    points: np.ndarray, candidates: np.ndarray, lo: int, hi: int, q: np.ndarray
) -> tuple[float, int]:
    """(distance, unique) of the nearest to q (dim,) among the uniques `candidates` (c,) int64
    and lo .. hi - 1, whose rows are in points (cap, dim); ties go to the lowest unique.
    At least one unique must be given."""
    best, best_u = math.inf, -1
    c = len(candidates)
    for t in range(c + hi - lo):
        u = candidates[t] if t < c else lo + t - c
        d = fixed_distance(points[u], q)
        if d < best or (d == best and u < best_u):
            best, best_u = d, u
    return best, best_u


@numba.njit(cache=True)
def distances_of(points: np.ndarray, rows: np.ndarray, queries: np.ndarray) -> np.ndarray:
    """(r, c) float64: out[i, j] = |points[rows[i, j]] - queries[i]|, for rows (r, c) integer
    row numbers of points (cap, dim) and queries (r, dim)."""
    r, c = rows.shape
    out = np.empty((r, c))
    for i in range(r):
        for j in range(c):
            out[i, j] = fixed_distance(points[rows[i, j]], queries[i])
    return out


@numba.njit(cache=True)
def distances_between(points: np.ndarray, lo: int, hi: int, queries: np.ndarray) -> np.ndarray:
    """(r, hi - lo) float64: out[i, j] = |points[lo + j] - queries[i]|, for points (cap, dim)
    and queries (r, dim)."""
    r = queries.shape[0]
    out = np.empty((r, hi - lo))
    for i in range(r):
        for j in range(hi - lo):
            out[i, j] = fixed_distance(points[lo + j], queries[i])
    return out
