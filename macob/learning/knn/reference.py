"""`BruteIndex`: exact k-NN by its definition, the reference the engine is tested against.

Every query measures every stored point by the fixed distance formula (`distances_to`) and
sorts them stably by distance, so equal distances keep insertion order. Slow (O(n) per query,
O(n) per `add` for the stacked copy) and obviously right.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from macob.learning.knn.distance import distances_to

__all__ = ["BruteIndex"]


class BruteIndex:
    """A `KnnIndex` holding its points (n, dim) float64 in one array, searched in full."""

    def __init__(self, dim: int) -> None:
        self.dim = int(dim)
        self._rows = np.empty((0, self.dim))

    def __len__(self) -> int:
        return len(self._rows)

    def add(self, x: ArrayLike) -> None:
        self.add_many(np.reshape(x, (1, self.dim)))

    def add_many(self, x: ArrayLike) -> None:
        self._rows = np.vstack([self._rows, np.asarray(x, dtype=np.float64)])

    def points(self, idx: ArrayLike) -> np.ndarray:
        return self._rows[np.asarray(idx)]

    def query(self, x: ArrayLike, k: int) -> tuple[np.ndarray, np.ndarray]:
        q = np.asarray(x, dtype=np.float64)
        d = distances_to(self._rows[None] - np.atleast_2d(q)[:, None])  # (q, n)
        idx = np.argsort(d, axis=1, kind="stable")[:, : min(k, len(self))]
        dist = np.take_along_axis(d, idx, axis=1)
        return (dist[0], idx[0]) if q.ndim == 1 else (dist, idx)
