"""The nearest earlier point of every point of a sequence, exactly, in one batch.

For points x_0 .. x_{n-1}, `nearest_earlier(points, start)` gives for each i in start .. n-1 the
j < i minimising (|x_i - x_j|, j), |.| by `GrowingIndex`'s fixed distance formula
(`macob.learning.knn.nearest.fixed_distance`): the answer of a `GrowingIndex` holding x_0 .. x_{i-1}
asked for the nearest (k = 1) of x_i, ties to the earliest insertion, for every i at once
(-1 for i = 0, which has no earlier point).

`nearest_earlier_brute` is the definition, one pass per point; `nearest_earlier` the fast path
beside it, tested equal: blocks of queries against tiles of earlier points by one float32
matrix product, a = |x_i|^2 + |x_j|^2 - 2 x_i.x_j, a rigorous bound on that product's rounding
to keep every j that may be nearest, and the fixed formula over those candidates alone.

The bound: with u = 2^-24 (float32), the rounding of the coordinates to float32 moves a squared
distance by at most 4 u (|x_i|^2 + |x_j|^2), and the float32 dot product of d terms is within
d u |x_i| |x_j| <= d u (|x_i|^2 + |x_j|^2) / 2 of the exact one (any summation order), so
|a - |x_i - x_j|^2| <= (d + 8) u (|x_i|^2 + |x_j|^2) = delta_i with |x_j| the largest norm.
Every j with a_ij <= min_j a_ij + 2 delta_i is a candidate; the nearest is among them.
"""

from __future__ import annotations

import numba
import numpy as np

from macob.learning.knn.nearest import fixed_distance

__all__ = ["nearest_earlier", "nearest_earlier_brute"]

QUERY_BLOCK = 512  # queries per matrix product
POINT_TILE = 4096  # earlier points per matrix product (the product is QUERY_BLOCK x POINT_TILE)
_U32 = 2.0**-24


def nearest_earlier_brute(points: np.ndarray, start: int = 0) -> np.ndarray:
    """(n - start,) int64: for each i in start .. n-1 the j < i nearest to points[i] (n, d)
    float64, ties to the lowest j; -1 for i = 0."""
    out = np.full(len(points) - start, -1, dtype=np.int64)
    for i in range(max(start, 1), len(points)):
        distances = [fixed_distance(points[j], points[i]) for j in range(i)]
        out[i - start] = int(np.argmin(distances))  # the first of equal minima
    return out


def nearest_earlier(points: np.ndarray, start: int = 0) -> np.ndarray:
    """`nearest_earlier_brute`, fast: (n - start,) int64 for points (n, d) float64, finite."""
    points = np.ascontiguousarray(points, dtype=np.float64)
    n, d = points.shape
    out = np.full(n - start, -1, dtype=np.int64)
    first = max(start, 1)
    if first >= n:
        return out
    single = points.astype(np.float32)
    sqnorm = np.einsum("ij,ij->i", single, single, dtype=np.float64)
    slack = 2.0 * (d + 8) * _U32 * (sqnorm + sqnorm.max())
    for q0 in range(first, n, QUERY_BLOCK):
        q1 = min(q0 + QUERY_BLOCK, n)
        best = np.full(q1 - q0, np.inf)
        found = _Candidates()
        for p0 in range(0, q1 - 1, POINT_TILE):
            p1 = min(p0 + POINT_TILE, q1 - 1)
            product = single[q0:q1] @ single[p0:p1].T
            found.scan(product, sqnorm[q0:q1], sqnorm[p0:p1], q0, p0, slack[q0:q1], best)
        out[q0 - start : q1 - start] = _exact_nearest(
            points, q0, best, slack[q0:q1], *found.arrays()
        )
    return out


class _Candidates:
    """The (query row, point, approximate squared distance) triples of one query block."""

    def __init__(self) -> None:
        self._parts: list[tuple[np.ndarray, np.ndarray, np.ndarray]] = []
        self._room = 1024

    def scan(
        self,
        product: np.ndarray,
        q_sqnorm: np.ndarray,
        p_sqnorm: np.ndarray,
        q0: int,
        p0: int,
        slack: np.ndarray,
        best: np.ndarray,
    ) -> None:
        """`_scan_tile` into buffers that are made larger and the tile scanned again until the
        tile's candidates fit (`best` is only lowered by a scan, so a repeat finds the same)."""
        while True:
            rows, cols = np.empty(self._room, np.int64), np.empty(self._room, np.int64)
            approx = np.empty(self._room)
            count = _scan_tile(product, q_sqnorm, p_sqnorm, q0, p0, slack, best, rows, cols, approx)
            if count <= self._room:
                self._parts.append((rows[:count], cols[:count], approx[:count]))
                return
            self._room = 2 * count

    def arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        rows, cols, approx = zip(*self._parts, strict=True)
        return np.concatenate(rows), np.concatenate(cols), np.concatenate(approx)


@numba.njit(cache=True)
def _scan_tile(
    product: np.ndarray,
    q_sqnorm: np.ndarray,
    p_sqnorm: np.ndarray,
    q0: int,
    p0: int,
    slack: np.ndarray,
    best: np.ndarray,
    rows: np.ndarray,
    cols: np.ndarray,
    approx: np.ndarray,
) -> int:
    """Approximate squared distances of one tile (b, t): lower `best` (b,) to the minimum over
    the earlier points (j < i), then store as candidates (row, j, a) the a within `slack` of it
    (a superset of the final candidates, as `best` may fall further in later tiles). Returns
    the number of candidates, which may exceed the buffers' length (then the rest is lost)."""
    count = 0
    b, t = product.shape
    for r in range(b):
        stop = min(t, q0 + r - p0)  # earlier points only
        q_norm, low = q_sqnorm[r], best[r]
        for c in range(stop):
            low = min(low, q_norm + p_sqnorm[c] - 2.0 * product[r, c])
        best[r] = low
        limit = low + slack[r]
        for c in range(stop):
            a = q_norm + p_sqnorm[c] - 2.0 * product[r, c]
            if a <= limit:
                if count < len(rows):
                    rows[count], cols[count], approx[count] = r, p0 + c, a
                count += 1
    return count


@numba.njit(cache=True)
def _exact_nearest(
    points: np.ndarray,
    q0: int,
    best: np.ndarray,
    slack: np.ndarray,
    rows: np.ndarray,
    cols: np.ndarray,
    approx: np.ndarray,
) -> np.ndarray:
    """For each query row r (point q0 + r): among its candidates within slack[r] of best[r], the
    one nearest by the fixed formula, ties to the lowest index."""
    b = len(best)
    nearest = np.full(b, -1, dtype=np.int64)
    distance = np.full(b, np.inf)
    for t in range(len(rows)):
        r, j = rows[t], cols[t]
        if approx[t] > best[r] + slack[r]:
            continue
        dist = fixed_distance(points[j], points[q0 + r])
        if dist < distance[r] or (dist == distance[r] and j < nearest[r]):
            distance[r], nearest[r] = dist, j
    return nearest
