"""A compiled k-d tree with insertion over a `GrowingIndex`'s distinct points (the "tree" backend).

`KdTree(dim)` indexes the distinct points (*uniques*, numbered in order of first insertion) of
an index whose rows live in the index's own array: `extend(points, hi)` inserts the uniques
`size .. hi - 1`, `knn(points, q, k)` returns the k nearest uniques of each query, exactly.

Structure: a binary tree whose leaves are buckets of at most `LEAF - 1` uniques. An inserted
point descends to its leaf (left when its coordinate on the node's split dimension is below
the split value) and widens the bounding box of every node on the way; a full leaf splits in
two along the widest side of its box, at the distinct value nearest its median. No rebuilds:
insertion costs O(depth), about 2 log2(n / 16) levels for points that do not arrive sorted. A tree
whose depth exceeds `depth_limit` (a stream that arrives sorted along some direction) is rebuilt
by inserting its points again in a shuffled order, at most once per doubling of its size.

Exactness: the distances are `macob.learning.knn.nearest.fixed_distance` (the index's one fixed
formula) of the stored coordinates, and a node is skipped only when `box_bound`, its box's
distance computed by the same operations in the same order, is strictly greater than the k-th
best distance so far. IEEE rounding is monotone, so `box_bound` never exceeds the fixed-formula
distance of a point inside the box: the result is the brute-force one, ordered by (distance,
unique), ties to the lowest unique, whatever the tree's shape.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from macob.learning.knn.nearest import fixed_distance

__all__ = ["LEAF", "KdTree", "box_bound", "depth_limit"]

LEAF = 32  # bucket capacity: a leaf holding LEAF uniques splits (scipy's leafsize, best in 12-D)
_CHUNK = 4096  # uniques inserted per compiled call (room for 2 new nodes each is reserved)
_IN_ORDER = np.empty(0, dtype=np.int64)  # `_insert`'s order: the uniques' own
_NO_UID = np.iinfo(np.int64).max


def depth_limit(size: int) -> int:
    """Depth above which a tree of `size` uniques is rebuilt (about three times a balanced
    tree's)."""
    return 12 + 3 * int(math.log2(1 + size / LEAF))


@numba.njit(cache=True)
def box_bound(lo: np.ndarray, hi: np.ndarray, q: np.ndarray) -> float:
    """Distance from q (dim,) to the box [lo, hi] (dim,) by the fixed formula's operations: a
    lower bound, never above `fixed_distance(p, q)` for p in the box (module docstring)."""
    acc = 0.0
    for j in range(len(q)):
        if q[j] < lo[j]:
            t = lo[j] - q[j]
        elif q[j] > hi[j]:
            t = q[j] - hi[j]
        else:
            t = 0.0
        acc += t * t
    return math.sqrt(acc)


@numba.njit(cache=True)
def _widen(lo: np.ndarray, hi: np.ndarray, p: np.ndarray) -> None:
    """Widen the box [lo, hi] (dim,) in place to hold the point p (dim,)."""
    for j in range(len(p)):
        lo[j] = min(lo[j], p[j])
        hi[j] = max(hi[j], p[j])


@numba.njit(cache=True)
def _split(
    points: np.ndarray,
    node: int,
    lo: np.ndarray,
    hi: np.ndarray,
    split_dim: np.ndarray,
    split_val: np.ndarray,
    child: np.ndarray,
    bucket: np.ndarray,
    fill: np.ndarray,
    n_nodes: int,
) -> int:
    """Split the full leaf `node` into two new leaves; returns the new node count."""
    width = hi[node] - lo[node]
    j = int(np.argmax(width))  # > 0: the leaf's uniques are distinct points
    members = bucket[node, : fill[node]].copy()
    values = np.empty(len(members))
    for t in range(len(members)):
        values[t] = points[members[t], j]
    order = np.argsort(values)
    half = len(members) // 2
    cut = -1  # the split value: the distinct value nearest the median
    for step in range(len(members)):
        for i in (half - step, half + step):
            if 1 <= i < len(members) and values[order[i - 1]] < values[order[i]]:
                cut = i
                break
        if cut >= 0:
            break
    value = values[order[cut]]
    split_dim[node], split_val[node] = j, value
    for side in range(2):
        c = n_nodes + side
        child[node, side] = c
        child[c, 0] = child[c, 1] = -1
        fill[c] = 0
    for t in range(len(members)):
        u = members[t]
        c = n_nodes + (1 if points[u, j] >= value else 0)
        if fill[c] == 0:
            lo[c] = points[u]
            hi[c] = points[u]
        else:
            _widen(lo[c], hi[c], points[u])
        bucket[c, fill[c]] = u
        fill[c] += 1
    return n_nodes + 2


@numba.njit(cache=True)
def _insert(
    points: np.ndarray,
    order: np.ndarray,
    start: int,
    stop: int,
    lo: np.ndarray,
    hi: np.ndarray,
    split_dim: np.ndarray,
    split_val: np.ndarray,
    child: np.ndarray,
    bucket: np.ndarray,
    fill: np.ndarray,
    n_nodes: int,
    depth: int,
) -> tuple[int, int]:
    """Insert the uniques order[start:stop] (order (n,) int64; empty: the uniques start ..
    stop - 1), rows of points (cap, dim); room for n_nodes + 2 (stop - start) nodes is reserved.
    Returns (node count, depth of the deepest leaf)."""
    for t in range(start, stop):
        u = order[t] if len(order) else t
        p = points[u]
        if n_nodes == 0:
            lo[0] = p
            hi[0] = p
            child[0, 0] = child[0, 1] = -1
            fill[0] = 0
            n_nodes = 1
        node, level = 0, 0
        while True:
            _widen(lo[node], hi[node], p)
            if child[node, 0] < 0:
                break
            node = child[node, 0] if p[split_dim[node]] < split_val[node] else child[node, 1]
            level += 1
        bucket[node, fill[node]] = u
        fill[node] += 1
        if fill[node] == LEAF:
            n_nodes = _split(
                points, node, lo, hi, split_dim, split_val, child, bucket, fill, n_nodes
            )
            level += 1
        depth = max(depth, level)
    return n_nodes, depth


@numba.njit(cache=True)
def _knn(
    points: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    child: np.ndarray,
    bucket: np.ndarray,
    fill: np.ndarray,
    depth: int,
    q: np.ndarray,
    k: int,
) -> tuple[np.ndarray, np.ndarray]:
    """The k nearest uniques of each query q (r, dim) (k <= the tree's size): (distances (r, k)
    by the fixed formula, uniques (r, k) int64), each row by (distance, unique)."""
    r = q.shape[0]
    out_d = np.full((r, k), np.inf)
    out_u = np.full((r, k), _NO_UID, dtype=np.int64)
    stack = np.empty(depth + 2, dtype=np.int64)  # depth-first: at most depth + 1 pending nodes
    stack_lb = np.empty(depth + 2)
    for i in range(r):
        x, bd, bu = q[i], out_d[i], out_u[i]
        found = 0
        stack[0], stack_lb[0], sp = 0, 0.0, 1
        while sp:
            sp -= 1
            node = stack[sp]
            if found == k and stack_lb[sp] > bd[k - 1]:
                continue
            if child[node, 0] < 0:
                for t in range(fill[node]):
                    u = bucket[node, t]
                    d = fixed_distance(points[u], x)
                    last = bd[k - 1]
                    if found < k or d < last or (d == last and u < bu[k - 1]):
                        j = found if found < k else k - 1
                        while j > 0 and (bd[j - 1] > d or (bd[j - 1] == d and bu[j - 1] > u)):
                            bd[j], bu[j] = bd[j - 1], bu[j - 1]
                            j -= 1
                        bd[j], bu[j] = d, u
                        found = min(found + 1, k)
                continue
            a, b = child[node, 0], child[node, 1]
            la, lb = box_bound(lo[a], hi[a], x), box_bound(lo[b], hi[b], x)
            if lb < la:  # visit the nearer child first: push it last
                a, b, la, lb = b, a, lb, la
            if found < k or not lb > bd[k - 1]:
                stack[sp], stack_lb[sp] = b, lb
                sp += 1
            if found < k or not la > bd[k - 1]:
                stack[sp], stack_lb[sp] = a, la
                sp += 1
    return out_d, out_u


def _grown(a: np.ndarray, need: int) -> np.ndarray:
    """`a` with room for at least `need` rows (capacity at least doubles)."""
    if need <= len(a):
        return a
    b = np.empty((max(16, 2 * len(a), need),) + a.shape[1:], dtype=a.dtype)
    b[: len(a)] = a
    return b


class KdTree:
    """Exact k-NN over the uniques 0 .. size - 1 of an index, in R^dim (module docstring).

    The tree keeps unique numbers only; the coordinates are the index's `points` (cap, dim)
    float64 array, passed to every call (rows 0 .. size - 1 never change).
    """

    __slots__ = (
        "dim",
        "size",
        "n_nodes",
        "depth",
        "rebuilt_at",
        "lo",
        "hi",
        "split_dim",
        "split_val",
        "child",
        "bucket",
        "fill",
    )

    def __init__(self, dim: int) -> None:
        self.dim = int(dim)
        self.size = self.n_nodes = self.depth = self.rebuilt_at = 0
        self.lo = np.empty((0, self.dim))  # (cap, dim) bounding box of each node's uniques
        self.hi = np.empty((0, self.dim))
        self.split_dim = np.empty(0, dtype=np.int32)  # (cap,) inner nodes: split coordinate
        self.split_val = np.empty(0)  # (cap,) inner nodes: below it left, else right
        self.child = np.empty((0, 2), dtype=np.int32)  # (cap, 2) children, -1 at a leaf
        self.bucket = np.empty((0, LEAF), dtype=np.int32)  # (cap, LEAF) a leaf's uniques
        self.fill = np.empty(0, dtype=np.int32)  # (cap,) uniques in a leaf's bucket

    def nbytes(self) -> int:
        """Memory held by the node arrays, in bytes."""
        arrays = (self.lo, self.hi, self.split_dim, self.split_val, self.child, self.bucket)
        return sum(a.nbytes for a in arrays) + self.fill.nbytes

    def extend(self, points: np.ndarray, hi: int) -> None:
        """Insert the uniques size .. hi - 1, rows of points (cap, dim)."""
        for start in range(self.size, hi, _CHUNK):
            self._insert(points, _IN_ORDER, start, min(start + _CHUNK, hi))
        self.size = hi
        if self.depth > depth_limit(hi) and hi >= 2 * self.rebuilt_at:
            self.rebuild(points)

    def rebuild(self, points: np.ndarray) -> None:
        """Insert every unique again, in a shuffled order (a tree of the usual depth)."""
        self.n_nodes = self.depth = 0
        self.rebuilt_at = self.size
        order = np.random.default_rng(self.size).permutation(self.size)
        for start in range(0, self.size, _CHUNK):
            self._insert(points, order, start, min(start + _CHUNK, self.size))

    def _insert(self, points: np.ndarray, order: np.ndarray, start: int, stop: int) -> None:
        """`_insert` (the kernel) with room reserved for its new nodes."""
        need = self.n_nodes + 2 * (stop - start) + 1
        if need > len(self.fill):
            for name in ("lo", "hi", "split_dim", "split_val", "child", "bucket", "fill"):
                setattr(self, name, _grown(getattr(self, name), need))
        self.n_nodes, self.depth = _insert(
            points,
            order,
            start,
            stop,
            self.lo,
            self.hi,
            self.split_dim,
            self.split_val,
            self.child,
            self.bucket,
            self.fill,
            self.n_nodes,
            self.depth,
        )

    def knn(self, points: np.ndarray, q: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
        """The k nearest uniques (1 <= k <= size) of each query q (r, dim), C-contiguous float64:
        (distances (r, k) by the fixed formula, uniques (r, k) int64), each row ordered by
        (distance, unique)."""
        return _knn(points, self.lo, self.hi, self.child, self.bucket, self.fill, self.depth, q, k)
