"""Exact distances to a few stored points, by `GrowingIndex`'s fixed distance formula.

`fixed_distance` is `macob.learning.knn.distance.distances_to` for one difference: the squares added
in coordinate order, then the square root, no fused operations, so the values are bit for bit
those of the index. The loops below use it in one compiled call (numba, cached on disk) instead
of a dozen small numpy calls each:

* `fixed_distance` itself, for the compiled k-d tree's search (`macob.learning.knn.kdtree`);
* `distances_of`: the exact distances of candidate rows, one query per row of candidates (the
  candidates of a k-NN query, a neighbourhood's members);
* `distances_between`: the exact distances of the rows lo .. hi - 1 (a neighbourhood's members).

The Python bodies (`.py_func`) are the readable reference, tested equal.
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = ["distances_between", "distances_of", "fixed_distance"]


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
