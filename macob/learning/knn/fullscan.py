"""Candidates by a scan of every distinct point: the "brute" and "scan" backends of `GrowingIndex`.

Each function returns, for queries q (r, dim) and the index's distinct points (nu, dim), the
candidate uniques of every query with their exact distances by the fixed formula, and a bound:
every other distinct point lies at exact distance >= bound from its query (see
`GrowingIndex._candidates`).

* `every_point`: all of them (an index of at most kq + 1 distinct points);
* `blas_candidates` ("brute"): squared distances |p|^2 - 2 p.q + |q|^2 by one float64 BLAS
  product, off by at most e = (dim + 4) eps (max|p| + |q|)^2: the points within 2e of the
  (kq+1)-th smallest are candidates (at least kq + 1 of them), and every other point is farther
  than that value + e, the bound;
* `varying_candidates` ("scan"): the float32 filter of `macob.learning.knn.scan.VaryingScan`.
"""

from __future__ import annotations

import math

import numpy as np

from macob.learning._blas import one_blas_thread
from macob.learning.knn.distance import REL, distances_to
from macob.learning.knn.scan import VaryingScan

__all__ = ["Candidates", "blas_candidates", "every_point", "varying_candidates"]

Candidates = tuple[np.ndarray, np.ndarray, np.ndarray]  # uids (r, c), distances (r, c), bound (r,)


def every_point(points: np.ndarray, q: np.ndarray) -> Candidates:
    """Every distinct point (nu, dim) a candidate of every query q (r, dim); bound inf."""
    u = np.broadcast_to(np.arange(len(points)), (len(q), len(points)))
    return u, distances_to(points[u] - q[:, None, :]), np.full(len(q), np.inf)


def blas_candidates(points: np.ndarray, sqnorm: np.ndarray, q: np.ndarray, kq: int) -> Candidates:
    """The "brute" backend's candidates among points (nu, dim) with squared norms sqnorm (nu,),
    nu > kq + 1, for queries q (r, dim) (module docstring)."""
    qq = np.einsum("ij,ij->i", q, q)
    err = (q.shape[1] + 4) * 2.3e-16 * (math.sqrt(sqnorm.max()) + np.sqrt(qq)) ** 2
    with one_blas_thread():  # a threaded product stalls on a busy machine
        d2 = q @ points.T
    d2 *= -2.0
    d2 += sqnorm
    d2 += qq[:, None]
    kth = np.partition(d2, kq, axis=1)[:, kq]
    rows, cols = np.nonzero(d2 <= (kth + 2.0 * err)[:, None])
    u, d = _padded(points, q, rows, cols)
    return u, d, np.sqrt(np.maximum(kth + err, 0.0)) * (1.0 - REL)


def varying_candidates(scan: VaryingScan, points: np.ndarray, q: np.ndarray, kq: int) -> Candidates:
    """The "scan" backend's candidates among points (nu, dim), nu > kq + 1, which `scan` holds,
    for queries q (r, dim) whose coordinates it can answer (`VaryingScan.can_answer`)."""
    rows, cols, bound = scan.candidates(q, kq)
    u, d = _padded(points, q, rows, cols)
    return u, d, bound


def _padded(
    points: np.ndarray, q: np.ndarray, rows: np.ndarray, cols: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Candidate pairs (query row, distinct point), by row then point, as (uids (r, c),
    exact distances (r, c)); a short row is padded with its first candidate."""
    r = len(q)
    counts = np.bincount(rows, minlength=r)
    starts = np.cumsum(counts) - counts
    width = int(counts.max())
    u = np.repeat(cols[starts][:, None], width, axis=1)  # pad: 1st
    d = np.full((r, width), np.inf)
    pos = np.arange(len(rows)) - starts[rows]
    u[rows, pos] = cols
    d[rows, pos] = distances_to(points[cols] - q[rows])
    return u, d
