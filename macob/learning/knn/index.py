"""Growing exact k-nearest-neighbour index (spec 3.2).

`GrowingIndex` stores a dataset that grows one point (or a batch) at a time and answers exact
Euclidean k-nearest-neighbour queries at any time.

Exactness and determinism
-------------------------
Results are those of a brute-force search that orders the stored points by
``(distance, insertion index)``: ties (exact duplicates, equal distances) go to the lowest
insertion index (`macob.learning.knn.ties`). Returned distances are always computed by one fixed
formula, `distances_to` (`macob.learning.knn.distance`: coordinate differences squared and summed in
coordinate order, then `sqrt`), on the stored coordinates, never taken from a tree. A result
therefore depends only on the sequence of inserted points, not on how the index is organised
inside: adding 1 000 points one at a time or as one batch gives bit-identical answers, distances
included.

Structure
---------
* Points are deduplicated: each distinct point (a *unique*, numbered in order of first insertion)
  is stored once with its number of copies and a linked list of its insertion indices (found
  and inserted through a hash table by the kernels of `macob.learning.knn.rows`). The "object at
  rest" outcome that repeats tens of thousands of times costs one row.
* Up to 9 dimensions (a planar world's sensory modules: 6 and 9 coordinates) the uniques live
  in one compiled k-d tree with insertion (backend "tree", `macob.learning.knn.kdtree.KdTree`):
  a new unique descends to its leaf, a full leaf splits, nothing is rebuilt. Its search computes
  the fixed formula itself and returns the k nearest uniques exactly, by (distance, unique);
  since uniques are numbered in order of first insertion, the k best entries (copies included)
  are among them, and `macob.learning.knn.ties.select` expands the copies.
* From 10 to 32 dimensions (the 12-D motor space, whose 32-neighbour fetches by the LWLR inverse
  scipy's incremental bound serves faster than the compiled tree's box bound) the uniques live
  in at most two static trees and a brute-force buffer (`macob.learning.knn.forest.StaticTrees`:
  scipy's cKDTree by default). A query asks every part for its nearest uniques, recomputes their
  distances with the fixed formula and keeps the k best entries; each part also yields a lower
  bound on the distance of everything it did not return. When the k-th best distance is not
  strictly below every bound (ties at the boundary), the query is redone with more candidates,
  so the answer is exact in all cases.
* Above 32 dimensions (the 93-D flat outcome space) a tree prunes almost nothing, and the "auto"
  backend scans all distinct points instead ("scan": `macob.learning.knn.scan.VaryingScan`, a
  float32 pass over the coordinates that vary among the stored points with a rigorous rounding
  bound; the candidates are then re-checked with the fixed formula). The plain "brute" backend
  does the same scan by one float64 BLAS product over every coordinate (|p|^2 - 2 p.q + |q|^2).

`snapshot` returns a read-only `IndexSnapshot` of the stored points (`macob.learning.knn.snapshot`),
and `neighbourhood` a `Neighbourhood` built on one: a frozen local copy of the index around a
centre point that answers queries from nearby points with identical results (used by the LWLR
inverse, whose finite-difference and line-search points are close together).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from macob.arrays import finite_array
from macob.learning.knn.forest import StaticTrees
from macob.learning.knn.fullscan import Candidates, blas_candidates, every_point, varying_candidates
from macob.learning.knn.kdtree import KdTree
from macob.learning.knn.neighbourhood import Neighbourhood
from macob.learning.knn.rows import add_rows, rehash, table_size
from macob.learning.knn.scan import VaryingScan
from macob.learning.knn.snapshot import IndexSnapshot
from macob.learning.knn.ties import select
from macob.learning.knn.trees import BACKENDS

__all__ = ["GrowingIndex"]

_INT = np.int32  # stored indices and counts (half the memory of int64; 2**31 points at most)
# above this dimension a k-d tree prunes little (a uniform goal in the 93-D flat space is far from
# every stored outcome): the "auto" backend scans instead
_BRUTE_ABOVE_DIM = 32
# up to this dimension the "auto" backend is the compiled tree (docs/results/speed.md: its k = 1
# queries, the modules' NN inverse and interest model, 3-7x faster than scipy's trees; its
# 32-neighbour fetches, the LWLR inverse's in the 12-D motor space, up to 1.8x slower)
_TREE_MAX_DIM = 9
_ADD_ROWS = 4096  # rows inserted together (room for as many new uniques is reserved)
_BRUTE_ROWS = 16  # queries scanned together by the brute backend (memory: rows x n floats)


def _grown(a: np.ndarray, need: int, fill: int = 0) -> np.ndarray:
    """`a` with room for at least `need` rows (capacity at least doubles, so appends cost O(1)
    amortised; a large batch gets exactly the room it needs)."""
    if need <= len(a):
        return a
    cap = max(16, 2 * len(a), need)
    b = np.full((cap,) + a.shape[1:], fill, dtype=a.dtype)
    b[: len(a)] = a
    return b


def _auto_backend(dim: int) -> str:
    """The "auto" backend of `dim` coordinates (module docstring)."""
    if dim > _BRUTE_ABOVE_DIM:
        return "scan"
    return "tree" if dim <= _TREE_MAX_DIM else "scipy"


class GrowingIndex:
    """Exact k-NN over a growing set of points in R^dim (spec 3.2).

    dim: number of coordinates. buffer_size: most recent distinct points searched by brute force
    before they are merged into a static tree. backend: "tree" (a compiled k-d tree with
    insertion), "scipy" (static cKDTrees), "sklearn" (static KDTrees), "brute" (a float64 BLAS
    scan with exact re-check), "scan" (a float32 scan over the varying coordinates with exact
    re-check) or "auto" (default: "tree" up to 9 dimensions, "scipy" up to 32, "scan" above,
    where trees prune little).

    A `KnnIndex` (`macob.learning.knn.protocol`): `add(x)` with x (dim,) (or (n, dim), as
    `add_many`), `add_many(x)` with x (n, dim); `query(x, k)` -> (distances float64, indices
    int64) with shapes (k,) for one query (dim,) and (q, k) for a batch (q, dim); k is capped at
    `len(index)` (an empty index answers with empty arrays). Indices are insertion indices
    (0-based). Ordering is by (distance, insertion index); see the module docstring for the
    exactness guarantee.
    """

    def __init__(self, dim: int, *, buffer_size: int = 256, backend: str = "auto") -> None:
        if int(dim) != dim or dim < 1:
            raise ValueError(f"GrowingIndex: dim must be a positive integer, got {dim!r}")
        choices = sorted([*BACKENDS, "brute", "scan", "tree", "auto"])
        if backend not in choices:
            raise ValueError(f"GrowingIndex: backend must be one of {choices}, got {backend!r}")
        if backend == "auto":
            backend = _auto_backend(int(dim))
        if buffer_size < 1:
            raise ValueError(f"GrowingIndex: buffer_size must be >= 1, got {buffer_size!r}")
        self.dim = int(dim)
        self.backend = backend
        self._n = 0  # insertions
        self._nu = 0  # distinct points
        self._max_count = 0
        self._points = np.empty((0, self.dim))  # (cap_u, dim) distinct points, by first insertion
        self._count = np.empty(0, dtype=_INT)  # copies of each distinct point
        self._first = np.empty(0, dtype=_INT)  # first insertion index of each distinct point
        self._last = np.empty(0, dtype=_INT)  # last insertion index of each distinct point
        self._next = np.empty(0, dtype=_INT)  # next insertion of the same point, or -1
        self._uid = np.empty(0, dtype=_INT)  # distinct point of each insertion
        self._sqnorm = np.empty(0)  # squared norm of each distinct point (brute, scan backends)
        self._scan = VaryingScan(self.dim) if backend == "scan" else None
        self._tree = KdTree(self.dim) if backend == "tree" else None
        self._trees = StaticTrees(backend, buffer_size) if backend in BACKENDS else None
        self._slots: np.ndarray | None = np.full(table_size(0), -1, dtype=_INT)  # hash table

    # ------------------------------------------------------------------ structure

    @property
    def _scanned(self) -> bool:
        """Whether queries scan every distinct point (no tree)."""
        return self.backend in ("brute", "scan")

    def _ensure_trees(self) -> None:
        if self._slots is None:  # after unpickling: rebuild the hash table, scan and trees
            self._slots = np.full(table_size(self._nu), -1, dtype=_INT)
            rehash(self._points, self._nu, self._slots)
            if self.backend == "scan":
                self._scan = VaryingScan(self.dim)
                self._scan.extend(self._points[: self._nu], self._points[: self._nu])
            if self.backend == "tree":
                self._tree = KdTree(self.dim)
                self._tree.extend(self._points, self._nu)
            if self._trees is not None:
                self._trees.rebuild(self._points, self._nu)

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        nu, n = self._nu, self._n
        state.update(
            _points=self._points[:nu].copy(),
            _count=self._count[:nu].copy(),
            _first=self._first[:nu].copy(),
            _last=self._last[:nu].copy(),
            _next=self._next[:n].copy(),
            _uid=self._uid[:n].copy(),
            _sqnorm=self._sqnorm[:nu].copy(),
            _slots=None,
            _scan=None,
            _tree=None,
        )
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        """Restore a pickled state, also one of an older version (its trees in the index itself;
        its default "scipy" backend up to 9 dimensions now the compiled tree: the same answers)."""
        if "_big" in state:
            for key in ("_big", "_mid", "_a", "_b"):
                del state[key]
            if state["backend"] == "scipy":
                state["backend"] = _auto_backend(state["dim"])
            backend = state["backend"]
            state["_tree"] = None
            buffer_size = state.pop("buffer_size")
            state["_trees"] = StaticTrees(backend, buffer_size) if backend in BACKENDS else None
        self.__dict__.update(state)

    # ------------------------------------------------------------------ sizes

    def __len__(self) -> int:
        return self._n

    @property
    def n_unique(self) -> int:
        """Number of distinct points stored."""
        return self._nu

    def nbytes(self) -> int:
        """Approximate memory held by the index (arrays, hash table, trees), in bytes."""
        total = sum(
            a.nbytes
            for a in (
                self._points,
                self._count,
                self._first,
                self._last,
                self._next,
                self._uid,
                self._sqnorm,
            )
        )
        if self._slots is not None:
            total += self._slots.nbytes
        for part in (self._scan, self._tree, self._trees):
            if part is not None:
                total += part.nbytes()
        return total

    # ------------------------------------------------------------------ data access

    def points(self, idx: ArrayLike) -> np.ndarray:
        """Stored coordinates of the insertions `idx`: shape idx.shape + (dim,)."""
        return self._points[self._uid[np.asarray(idx)]]

    def __getitem__(self, i: ArrayLike) -> np.ndarray:
        return self.points(i)

    # ------------------------------------------------------------------ insertion

    def _as_points(self, x: ArrayLike, what: str, ndim: tuple[int, ...] = (1, 2)) -> np.ndarray:
        # + 0.0: a fresh contiguous copy, with -0.0 turned into 0.0
        return finite_array(x, self.dim, f"GrowingIndex.{what}", ndim) + 0.0

    def _reserve(self, n_new: int, nu_new: int) -> None:
        self._uid = _grown(self._uid, n_new)
        self._next = _grown(self._next, n_new, fill=-1)
        if nu_new > len(self._points):
            self._points = _grown(self._points, nu_new)
            self._count = _grown(self._count, nu_new)
            self._first = _grown(self._first, nu_new)
            self._last = _grown(self._last, nu_new)
            if self._scanned:
                self._sqnorm = _grown(self._sqnorm, nu_new)

    def add(self, x: ArrayLike) -> None:
        """Append one point x (dim,); a batch x (n, dim) is appended as by `add_many`."""
        x = self._as_points(x, "add: points")
        self._append(x[None] if x.ndim == 1 else x)

    def add_many(self, x: ArrayLike) -> None:
        """Append the points x (n, dim), in row order."""
        self._append(self._as_points(x, "add_many: points", (2,)))

    def _append(self, rows: np.ndarray) -> None:
        """Append the rows (m, dim) of a fresh C-contiguous float64 array with no -0.0."""
        self._ensure_trees()
        for start in range(0, len(rows), _ADD_ROWS):  # bounded room reserved for new uniques
            self._insert(rows[start : start + _ADD_ROWS])

    def _insert(self, x: np.ndarray) -> None:
        """Append the rows x (m, dim), C-contiguous, with no -0.0 (`macob.learning.knn.rows`)."""
        m, i0, nu0 = len(x), self._n, self._nu
        self._reserve(i0 + m, nu0 + m)
        slots = self._slots
        if slots is None or len(slots) < 2 * (nu0 + m):
            slots = self._slots = np.full(table_size(nu0 + m), -1, dtype=_INT)
            rehash(self._points, nu0, slots)
        self._nu, top = add_rows(
            x,
            self._points,
            nu0,
            slots,
            self._count,
            self._first,
            self._last,
            self._next,
            self._uid,
            i0,
        )
        self._n = i0 + m
        self._max_count = max(self._max_count, top)
        if self._nu > nu0:
            new = self._points[nu0 : self._nu]
            if self._scanned:
                self._sqnorm[nu0 : self._nu] = np.einsum("ij,ij->i", new, new)
            if self._scan is not None:
                self._scan.extend(new, self._points[: self._nu])
            if self._tree is not None:
                self._tree.extend(self._points, self._nu)
        if self._trees is not None:
            self._trees.grown(self._points, self._nu)

    # ------------------------------------------------------------------ queries

    def _candidates(self, q: np.ndarray, kq: int) -> Candidates:
        """Candidate distinct points for queries q (r, dim): (uids (r, c), exact distances (r, c),
        bound (r,)). Every distinct point that is not a candidate is at exact distance >= bound
        (inf when all are candidates)."""
        if self._trees is not None:
            return self._trees.candidates(self._points, self._nu, q, kq)
        points = self._points[: self._nu]  # every distinct point examined (knn.fullscan) ...
        if self._nu <= kq + 1:
            return every_point(points, q)
        if self._tree is not None:  # ... or the kq + 1 nearest: the others are at least as far
            d, u = self._tree.knn(self._points, q, kq + 1)
            return u, d, d[:, -1].copy()
        if self._scan is not None and self._scan.can_answer(q):
            return varying_candidates(self._scan, points, q, kq)
        return blas_candidates(points, self._sqnorm[: self._nu], q, kq)

    def _select(
        self, u: np.ndarray, d: np.ndarray, bound: np.ndarray, k: int
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """`macob.learning.knn.ties.select` of candidates u (r, c) at exact distances d (r, c)."""
        return select(u, d, bound, k, self._first, self._count, self._next, self._max_count)

    def _tree_knn(self, q: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
        """Exact k-NN of q (r, dim) by the compiled tree, 1 <= k <= len(self): the k nearest
        uniques by (distance, unique) hold the k best entries (a unique ahead of an entry's own
        has an entry ahead of it), so their copies expanded give the answer."""
        assert self._tree is not None
        d, u = self._tree.knn(self._points, q, min(k, self._nu))
        if k == 1 or self._max_count == 1:
            return d, self._first[u]
        return self._select(u, d, np.full(len(q), np.inf), k)[:2]

    def _knn(self, q: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
        """Exact k-NN of q (r, dim), 1 <= k <= len(self)."""
        self._ensure_trees()
        if self._tree is not None:
            return self._tree_knn(q, k)
        if k == 1 and len(q) == 1 and self._trees is not None:
            found = self._trees.nearest(self._points, self._nu, q[0])
            if found is not None:
                return np.array([[found[0]]]), np.array([[self._first[found[1]]]], dtype=np.int64)
        if self._scanned and len(q) > _BRUTE_ROWS:
            parts = [self._knn(q[i : i + _BRUTE_ROWS], k) for i in range(0, len(q), _BRUTE_ROWS)]
            return (np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts]))
        kq = k
        u, d, bound = self._candidates(q, kq)
        dist, idx, ok = self._select(u, d, bound, k)
        rows = np.flatnonzero(~ok)
        while rows.size:  # ties at a boundary: retry those rows with more candidates
            kq = min(4 * kq, self._nu)
            u, d, bound = self._candidates(q[rows], kq)
            dr, ir, okr = self._select(u, d, bound, k)
            if kq == self._nu:  # every distinct point was a candidate: the answer is exact
                okr[:] = True
            dist[rows[okr]], idx[rows[okr]] = dr[okr], ir[okr]
            rows = rows[~okr]
        return dist, idx

    def query(self, x: ArrayLike, k: int) -> tuple[np.ndarray, np.ndarray]:
        """k nearest stored points of x (dim,) or of each row of x (q, dim).

        Returns (distances float64, insertion indices int64), shapes (k,) or (q, k), sorted by
        (distance, insertion index); k is capped at len(self).
        """
        if int(k) != k or k < 1:
            raise ValueError(f"GrowingIndex.query: k must be a positive integer, got {k!r}")
        q = self._as_points(x, "query: points")
        single = q.ndim == 1
        q2 = q[None] if single else q
        k = min(int(k), self._n)
        if k == 0:
            dist, idx = np.empty((len(q2), 0)), np.empty((len(q2), 0), dtype=np.int64)
        elif len(q2) == 0:
            dist, idx = np.empty((0, k)), np.empty((0, k), dtype=np.int64)
        else:
            dist, idx = self._knn(q2, k)
            idx = idx.astype(np.int64, copy=False)
        return (dist[0], idx[0]) if single else (dist, idx)

    def snapshot(self) -> IndexSnapshot:
        """Read-only views of the stored points and their insertion chains, as they are now
        (valid until the next `add`)."""
        nu, n = self._nu, self._n
        views = [
            a[:size]
            for a, size in (
                (self._points, nu),
                (self._first, nu),
                (self._count, nu),
                (self._next, n),
            )
        ]
        for view in views:
            view.flags.writeable = False
        points, first, count, nxt = views
        return IndexSnapshot(n, points, first, count, nxt, self._max_count)

    def neighbourhood(self, center: ArrayLike, size: int) -> Neighbourhood:
        """A frozen local index around `center` (dim,) holding at least its `size` nearest
        distinct points; valid until the next `add`."""
        c = self._as_points(center, "neighbourhood: center", (1,))
        if self._nu == 0:
            return Neighbourhood(self, self.snapshot(), c, np.empty(0, dtype=np.int64), np.inf)
        self._ensure_trees()
        u, d, bound = self._candidates(c[None], max(1, min(int(size), self._nu)))
        members = u[0][d[0] < bound[0]]
        return Neighbourhood(self, self.snapshot(), c, members, float(bound[0]))
