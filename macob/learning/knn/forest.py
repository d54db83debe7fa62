"""Static k-d trees and a brute-force buffer over a `GrowingIndex`'s distinct points (its
"scipy" and "sklearn" backends: the default from 10 to 32 dimensions).

`StaticTrees(backend, buffer_size)` arranges the uniques (distinct points, numbered in order of
first insertion) in at most two static trees (`macob.learning.knn.trees`): a `big` tree over
the oldest uniques [0, a) and a `mid` tree over more recent ones [a, b), plus a brute-force
buffer of the newest uniques [b, nu), at most `buffer_size` of them. A full buffer is merged into
the mid tree; when the mid tree outgrows ``sqrt(2 * buffer_size * a)`` everything is merged into
the big tree. Inserts cost O(log n) amortised tree building, a query two tree searches and a
small brute-force pass.

Every candidate's distance is recomputed with the fixed formula; each part also yields a lower
bound on the distance of everything it did not return (the last tree distance shrunk by a
relative 1e-12 margin, far larger than the rounding difference between a tree's arithmetic and
the fixed formula). The index redoes a query with more candidates when its k-th best distance
is not strictly below the bound, so its answers are exact.

The coordinates are the index's own `points` (cap, dim) float64 array, passed to every call; the
trees are not pickled (`rebuild` makes them again from the points).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from macob.learning.knn.distance import REL
from macob.learning.knn.fullscan import Candidates
from macob.learning.knn.nearest import distances_between, distances_of, nearest_of
from macob.learning.knn.trees import BACKENDS, Tree

__all__ = ["StaticTrees"]

_NO_CANDIDATES = np.empty(0, dtype=np.int64)


class StaticTrees:
    """A big and a mid static tree and a brute-force buffer over uniques 0 .. nu - 1 (module
    docstring). backend: a key of `macob.learning.knn.trees.BACKENDS`."""

    def __init__(self, backend: str, buffer_size: int) -> None:
        self.backend = backend
        self.buffer_size = int(buffer_size)
        self.reset()

    def reset(self) -> None:
        """No trees: every unique is in the buffer."""
        self.big: Tree | None = None  # tree over uniques [0, a)
        self.mid: Tree | None = None  # tree over uniques [a, b)
        self.a = 0
        self.b = 0  # brute-force buffer: uniques [b, nu)

    def __getstate__(self) -> dict[str, Any]:
        return {"backend": self.backend, "buffer_size": self.buffer_size}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.backend, self.buffer_size = state["backend"], state["buffer_size"]
        self.reset()

    def nbytes(self) -> int:
        """Memory held by the trees, in bytes."""
        return sum(t.nbytes() for t in (self.big, self.mid) if t is not None)

    def rebuild(self, points: np.ndarray, nu: int) -> None:
        """The trees over uniques 0 .. nu - 1 made anew (after unpickling)."""
        self.reset()
        if nu > self.buffer_size:
            self._compact(points, nu)

    def grown(self, points: np.ndarray, nu: int) -> None:
        """Uniques up to nu - 1 were added: merge the buffer when it is full."""
        if nu - self.b > self.buffer_size:
            self._compact(points, nu)

    def _compact(self, points: np.ndarray, nu: int) -> None:
        """Merge the buffer into the mid tree, or everything into the big tree."""
        a = self.a
        mid_cap = max(4 * self.buffer_size, int(math.sqrt(2.0 * self.buffer_size * a)))
        if nu - a > mid_cap:
            self.big, self.mid = BACKENDS[self.backend](points[:nu]), None
            self.a = self.b = nu
        else:
            self.mid = BACKENDS[self.backend](points[a:nu])
            self.b = nu

    def candidates(self, points: np.ndarray, nu: int, q: np.ndarray, kq: int) -> Candidates:
        """Candidate uniques for queries q (r, dim): (uids (r, c), exact distances (r, c),
        bound (r,)), every other unique at exact distance >= bound."""
        r = len(q)
        bound = np.full(r, np.inf)
        us, ds = [], []
        for tree, lo, size in ((self.big, 0, self.a), (self.mid, self.a, self.b - self.a)):
            if tree is None or size == 0:
                continue
            if size <= kq + 1:
                u = np.broadcast_to(np.arange(lo, lo + size), (r, size))
            else:
                td, ti = tree.query(q, kq + 1)
                u = ti + lo
                np.minimum(bound, td[:, -1] * (1.0 - REL), out=bound)
            us.append(u)
            ds.append(distances_of(points, u, q))
        nb = nu - self.b
        if nb:
            d = distances_between(points, self.b, nu, q)
            if nb <= 2 * (kq + 1):
                us.append(np.broadcast_to(np.arange(self.b, nu), (r, nb)))
                ds.append(d)
            else:
                part = np.argpartition(d, kq, axis=1)[:, : kq + 1]
                d = np.take_along_axis(d, part, axis=1)
                us.append(part + self.b)
                ds.append(d)
                np.minimum(bound, d.max(axis=1), out=bound)
        if len(us) == 1:
            return us[0], ds[0], bound
        return np.concatenate(us, axis=1), np.concatenate(ds, axis=1), bound

    def nearest(self, points: np.ndarray, nu: int, q: np.ndarray) -> tuple[float, int] | None:
        """(exact distance, unique) of the nearest unique to one query q (dim,), ties to the
        lowest unique, in fewer numpy calls than `candidates` (the NN inverse and the interest
        model ask one nearest point per iteration); None when a tie at a tree's boundary or a
        tiny tree leaves it to the general path."""
        found: list[np.ndarray] = []
        bound = np.inf
        for tree, lo, size in ((self.big, 0, self.a), (self.mid, self.a, self.b - self.a)):
            if tree is None or size == 0:
                continue
            if size <= 2:
                return None
            td, ti = tree.query(q[None], 2)
            found.append(ti[0] + lo)
            bound = min(bound, td[0, 1] * (1.0 - REL))
        if len(found) == 1:
            candidates = found[0]
        else:
            candidates = np.concatenate(found) if found else _NO_CANDIDATES
        dmin, umin = nearest_of(points, candidates.astype(np.int64, copy=False), self.b, nu, q)
        if not dmin < bound:
            return None
        return dmin, umin
