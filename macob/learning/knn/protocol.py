"""The small interface of an exact k-NN index over a growing point set (spec 3.2).

`GrowingIndex` (the engine) and `BruteIndex` (the reference the tests compare it with) both
implement it. Points keep their insertion index (0-based, the row of `points`); a query orders
the stored points by (distance, insertion index), distances by the fixed formula of
`macob.learning.knn.distance`.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike

__all__ = ["KnnIndex"]


@runtime_checkable
class KnnIndex(Protocol):
    """Exact k-nearest-neighbour search over points of R^dim added one or many at a time."""

    dim: int

    def __len__(self) -> int:
        """The number of points added (copies counted)."""
        ...

    def add(self, x: ArrayLike) -> None:
        """Add one point x (dim,) float64, finite."""
        ...

    def add_many(self, x: ArrayLike) -> None:
        """Add the points x (n, dim) float64, finite, in row order."""
        ...

    def query(self, x: ArrayLike, k: int) -> tuple[np.ndarray, np.ndarray]:
        """The k nearest stored points of x (dim,) or of each row of x (q, dim), k capped at
        len(self): (distances float64, insertion indices int64) of shape (k,) or (q, k), each
        row ordered by (distance, insertion index)."""
        ...

    def points(self, idx: ArrayLike) -> np.ndarray:
        """Coordinates of the insertions idx (any integer shape): idx.shape + (dim,) float64."""
        ...
