"""Candidate filter for exact k-NN in many dimensions: a float32 scan over the varying coordinates.

`VaryingScan` keeps a float32 copy of a growing set of float64 points, restricted to the
coordinates in which some point differs from the first one (the *varying* coordinates; the
others are constant over the set). For a query q it returns every point that can be among the
kq + 1 nearest, and a lower bound on the distance of every point it does not return, so that an
exact re-check of the candidates (by the caller's own distance formula, on the float64 points)
gives exactly the brute-force answer.

Why it is exact. Over the constant coordinates every point adds the same C = sum (q_j - c_j)^2 to
the squared distance, so only V = |q_v - p_v|^2 over the varying coordinates ranks the points.
The kernel computes V' = sum (q32 - p32)^2 in float32 (any summation order), with q32, p32 the
float32 roundings. With u = 2^-24 and n_v varying coordinates:

    V' / |q32 - p32|^2 lies in [1 - g, 1 + g],  g = (n_v + 2) u / (1 - (n_v + 2) u)
        (a sum of non-negative rounded terms),
    | |q32 - p32| - |q_v - p_v| | <= h = u (|p_v| + |q_v|) + tiny   (the roundings of p and q),

so sqrt(V) lies in [L(V'), U(V')] with L(x) = sqrt(x / (1 + g)) - h, U(x) = sqrt(x / (1 - g)) + h.
With t the (kq + 1)-th smallest V', at least kq + 1 points have sqrt(V) <= U(t); the candidates
are the points with L(V') <= U(t), and every other point is at distance > sqrt(U(t)^2 + C). Both
g and h are doubled for safety. The scan is used only while every coordinate is below 1e17 in
magnitude (no float32 overflow); `can_answer` says so.

`sq_distances32` is the kernel (numba, compiled once and cached on disk); its plain Python body is
`sq_distances32.py_func`, the reference the tests compare with.
"""

from __future__ import annotations

from collections.abc import Callable

import numba
import numpy as np

__all__ = ["VaryingScan", "sq_distances32"]

_U = 2.0**-24  # unit roundoff of float32
_SAFETY = 2.0
_MAX_ABS = 1e17  # larger coordinates could overflow a float32 sum of squares
_TINY = 1e-35  # covers float32 underflow of tiny differences and their squares


@numba.njit(cache=True, fastmath={"reassoc", "contract"})
def sq_distances32(points: np.ndarray, queries: np.ndarray, out: np.ndarray) -> None:
    """out[i, j] = sum over c of (queries[i, c] - points[j, c])^2, in float32.

    points: (n, n_v) float32; queries: (r, n_v) float32; out: (r, n) float32, written. The sum
    may be taken in any order (so the compiler can vectorise it); the module docstring bounds
    its error.
    """
    n, nv = points.shape
    for j in range(n):
        for i in range(queries.shape[0]):
            acc = np.float32(0.0)
            for c in range(nv):
                t = queries[i, c] - points[j, c]
                acc += t * t
            out[i, j] = acc


class VaryingScan:
    """Float32 copy of a growing set of (dim,) float64 points over their varying coordinates.

    `extend(points)` appends rows (m, dim) in order; `candidates(q, kq)` filters them for queries
    q (r, dim). A coordinate that starts varying late is added to the copy then (the copy is
    rebuilt from the float64 points the caller passes as `everything`).
    """

    def __init__(self, dim: int) -> None:
        self.dim = int(dim)
        self.n = 0
        self.first: np.ndarray | None = None  # (dim,) the first point
        self.varying = np.zeros(self.dim, dtype=bool)  # (dim,) some point differs from `first`
        self.cols = np.empty(0, dtype=np.int64)  # the varying coordinates, increasing
        self.data = np.empty((0, 0), dtype=np.float32)  # (capacity, n_v) rows [0, n) in use
        self.max_norm = 0.0  # max |p_v| over the points (float64, rounded up)
        self.max_abs = 0.0  # max |coordinate| over the points

    def nbytes(self) -> int:
        return self.data.nbytes

    def can_answer(self, q: np.ndarray) -> bool:
        """Whether every stored and query (r, dim) coordinate is below 1e17 in magnitude."""
        return self.max_abs < _MAX_ABS and float(np.abs(q).max()) < _MAX_ABS

    def extend(self, rows: np.ndarray, everything: np.ndarray) -> None:
        """Append rows (m, dim) float64; `everything` (n + m, dim): all points, these last."""
        if len(rows) == 0:
            return
        if self.first is None:
            self.first = rows[0].copy()
        self.max_abs = max(self.max_abs, float(np.abs(rows).max()))
        new = (rows != self.first).any(axis=0) & ~self.varying
        if new.any():  # new varying coordinates: rebuild the copy with them
            self.varying |= new
            self.cols = np.flatnonzero(self.varying)
            self.n = 0
            self.data = np.empty((0, len(self.cols)), dtype=np.float32)
            rows = everything
        n, m = self.n, len(rows)
        if n + m > len(self.data):
            data = np.empty((max(16, 2 * len(self.data), n + m), len(self.cols)), np.float32)
            data[:n] = self.data[:n]
            self.data = data
        part = rows[:, self.cols]
        self.data[n : n + m] = part
        norm = float(np.sqrt(np.einsum("ij,ij->i", part, part).max())) if len(self.cols) else 0.0
        self.max_norm = max(self.max_norm, norm * (1.0 + 1e-12))
        self.n = n + m

    def candidates(
        self, q: np.ndarray, kq: int, kernel: Callable[..., None] = sq_distances32
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Candidates for queries q (r, dim) float64, 0 <= kq < n: (rows (c,), points (c,),
        bound (r,)). Pairs (rows[i], points[i]) are the candidates of each query, by query then
        increasing point; every other point lies at Euclidean distance >= bound[row] (float64,
        over all dim coordinates) from its query. `kernel`: the distance kernel (the compiled one,
        or its plain Python body)."""
        if self.first is None:
            raise ValueError("VaryingScan.candidates: no point stored")
        r, n = len(q), self.n
        qv = q[:, self.cols]
        const = np.delete(q, self.cols, axis=1) - np.delete(self.first, self.cols)
        c2 = np.einsum("ij,ij->i", const, const)
        out = np.empty((r, n), dtype=np.float32)
        kernel(self.data[:n], qv.astype(np.float32), out)
        t = np.partition(out, kq, axis=1)[:, kq].astype(np.float64)
        nv = len(self.cols)
        g = _SAFETY * (nv + 2) * _U / (1.0 - _SAFETY * (nv + 2) * _U)
        h = _SAFETY * _U * (self.max_norm + np.sqrt(np.einsum("ij,ij->i", qv, qv))) + _TINY
        upper = np.sqrt(t / (1.0 - g)) + h  # >= sqrt(V) of kq + 1 points
        thr = (1.0 + g) * (upper + h) ** 2  # L(V') > upper for every V' > thr
        rows, points = np.nonzero(out <= thr.astype(np.float32)[:, None])
        # an outside point has V' > float32(thr) >= thr * (1 - u): lower the bound by that much
        outside = np.sqrt(thr * (1.0 - _SAFETY * _U) / (1.0 + g)) - h
        bound = np.sqrt(np.maximum(outside, 0.0) ** 2 + c2) * (1.0 - 1e-12)
        return rows, points, bound
