"""`IndexSnapshot`: a frozen, read-only view of a `GrowingIndex`'s stored points.

A `GrowingIndex` stores each distinct point (a *unique*, numbered in order of first insertion)
once, with its number of copies and the chain of its insertion indices (`macob.learning.knn.ties`
describes the arrays). A snapshot hands those arrays out as read-only views, for a
`Neighbourhood` and anything else that answers queries from them without reaching into the
index. It describes the index as it was when taken, and stays valid until the next `add`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["IndexSnapshot"]


@dataclass(frozen=True, slots=True)
class IndexSnapshot:
    """The stored points of an index of `size` insertions and `len(points)` uniques.

    points: (n_unique, dim) float64, the uniques' coordinates (no -0.0); first, count:
    (n_unique,) integer, each unique's first insertion index and number of copies; nxt: (size,)
    integer, the next insertion of the same unique (-1: none); max_count: the largest count.
    """

    size: int
    points: np.ndarray
    first: np.ndarray
    count: np.ndarray
    nxt: np.ndarray
    max_count: int

    @property
    def n_unique(self) -> int:
        """The number of distinct points."""
        return len(self.points)
