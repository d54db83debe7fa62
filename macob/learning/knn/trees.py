"""Static k-d trees over a block of a `GrowingIndex`'s distinct points (its tree backends).

A tree answers `query(q, k)` -> (tree distances (r, k), row numbers (r, k)) for queries q
(r, dim), and `nbytes()`. Its distances serve only to choose candidates and bound the others;
the index recomputes the candidates' distances by its fixed formula (`macob.learning.knn.distance`).

* `ScipyTree` (backend "scipy", the default below 33 dimensions): `scipy.spatial.cKDTree`,
  built twice, the second time over a copy of the points in the first tree's leaf order, so
  that a leaf's points sit next to each other in memory (the same structure; a search reads
  contiguous memory instead of scattered rows).
* `SklearnTree` (backend "sklearn", kept for comparison; the answers are identical):
  `sklearn.neighbors.KDTree`, the usual choice, slower here because its `query` validates its
  input through scikit-learn's array checks on every call, its search is slower in 12-D and it
  builds more slowly (docs/results/speed.md has the figures).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

__all__ = ["BACKENDS", "ScipyTree", "SklearnTree", "Tree"]


class ScipyTree:
    """Static tree over (size, dim) points: `scipy.spatial.cKDTree` (the default backend).

    Built over a copy of the points in leaf order (module docstring); `order` maps the copy's
    rows back to the caller's.
    """

    __slots__ = ("tree", "order")

    def __init__(self, points: np.ndarray) -> None:
        options = {"leafsize": 32, "balanced_tree": False, "compact_nodes": False}
        self.order = cKDTree(points, **options).indices
        self.tree = cKDTree(points[self.order], **options)

    def query(self, q: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
        d, i = self.tree.query(q, k=k)
        if k == 1:
            d, i = d[:, None], i[:, None]
        return d, self.order[i]

    def nbytes(self) -> int:
        """The sorted copy, `order`, and the tree's index permutation and nodes (estimated)."""
        size, dim = self.tree.data.shape
        return self.tree.data.nbytes + 2 * self.order.nbytes + _node_bytes(size, dim)


class SklearnTree:
    """Static tree over (size, dim) points: `sklearn.neighbors.KDTree` (for comparison)."""

    __slots__ = ("tree", "size", "dim")

    def __init__(self, points: np.ndarray) -> None:
        from sklearn.neighbors import KDTree  # lazy: heavy, and only for comparison

        self.tree = KDTree(points, leaf_size=40)
        self.size, self.dim = points.shape

    def query(self, q: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
        return self.tree.query(q, k=k)

    def nbytes(self) -> int:
        """Its copy of the points, index permutation and nodes (estimated)."""
        return self.size * (8 * self.dim + 8) + _node_bytes(self.size, self.dim)


def _node_bytes(size: int, dim: int) -> int:
    """Estimated node arrays of a k-d tree over `size` points: one node per ~4 points with its
    bounding box."""
    return (size // 8 + 1) * 2 * (8 * 4 + 16 * dim)


Tree = ScipyTree | SklearnTree
BACKENDS: dict[str, type[Tree]] = {"scipy": ScipyTree, "sklearn": SklearnTree}
