"""A frozen local copy of a `GrowingIndex` around a centre point (the LWLR inverse's k-NN).

The LWLR inverse asks the k nearest motor vectors of an optimiser's point and of its
finite-difference and line-search points, all close together. A `Neighbourhood` holds the
distinct points of the index nearest to a centre and answers the queries of nearby points with
exactly the index's results (same fixed distance formula, same ordering), or says it cannot.
It reads the index through an `IndexSnapshot` (valid until the next `add`, which it detects).
"""

from __future__ import annotations

import math
from collections.abc import Sized

import numpy as np

from macob.learning.knn.distance import REL, distances_coord_major
from macob.learning.knn.nearest import distances_between
from macob.learning.knn.snapshot import IndexSnapshot
from macob.learning.knn.ties import select

__all__ = ["Neighbourhood"]


class Neighbourhood:
    """Exact k-NN for queries near a centre, from a frozen subset of an index's distinct points.

    `members` are distinct points of `index`; every other distinct point is at distance >= `bound`
    from `center`. For a query y at distance delta from the centre, every non-member is at least
    bound - delta away (triangle inequality), so when y's k-th distance among the members is
    strictly smaller (with a 1e-12 relative margin), the members give exactly the index's answer,
    bit for bit: same fixed distance formula, same ordering.
    """

    __slots__ = (
        "index",
        "snapshot",
        "center",
        "members",
        "bound",
        "_points",
        "_points_t",
        "_first",
    )

    def __init__(
        self,
        index: Sized,
        snapshot: IndexSnapshot,
        center: np.ndarray,
        members: np.ndarray,
        bound: float,
    ) -> None:
        """index: the index the snapshot was taken of (only its length is read, to refuse
        queries once it has grown); snapshot: its stored points; center (dim,); members:
        distinct-point numbers (m,); bound: the distance from `center` beyond which every
        non-member lies."""
        self.index = index
        self.snapshot = snapshot
        self.center = center
        self.members = np.sort(members)
        self.bound = bound
        self._points = snapshot.points[self.members]  # (m, dim)
        self._points_t = np.ascontiguousarray(self._points.T)  # (dim, m)
        self._first = snapshot.first[self.members]  # each member's first insertion index

    def __len__(self) -> int:
        return len(self.members)

    def may_answer(self, y: np.ndarray) -> bool:
        """False when `query` certainly answers nothing for the point y (dim,): y lies at least
        `bound` from the centre (a cheap test before a query)."""
        off = y - self.center
        return math.sqrt(off.dot(off)) * (1.0 + REL) < self.bound

    def _check_current(self) -> None:
        if len(self.index) != self.snapshot.size:
            raise RuntimeError(
                "Neighbourhood: the index changed since this neighbourhood was built"
            )

    def nearest(self, y: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray, float] | None:
        """The k nearest stored points of one point y (dim,), with a gap: (distances (k,),
        insertion indices (k,), gap), every other stored point lying at least `gap` from y, and
        the k-th distance strictly below it (distances by the fixed formula, as `query`).

        None when the neighbourhood cannot tell (y too far from the centre, a tie at the k-th
        distance) or the index holds duplicate points: then ask `query` or the index.
        """
        self._check_current()
        m = len(self.members)
        if self.snapshot.max_count != 1 or not 1 <= k <= m:
            return None
        off = y - self.center
        bound = (self.bound - math.sqrt(off.dot(off)) * (1.0 + REL)) * (1.0 - REL)
        d = distances_between(self._points, 0, m, y[None])[0]
        order = np.argsort(d, kind="stable")  # members are by increasing insertion index
        gap = min(bound, d[order[k]]) if m > k else bound
        if not d[order[k - 1]] < gap:
            return None
        return d[order[:k]], self._first[order[:k]], gap

    def query(self, y: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(distances (q, k), insertion indices (q, k), ok (q,)) for queries y (q, dim).

        Rows where ok is False are not answered (garbage): ask the index itself.
        """
        self._check_current()
        snap = self.snapshot
        q = len(y)
        k = min(int(k), snap.size)
        if len(self.members) == 0 or k == 0:
            return np.empty((q, k)), np.empty((q, k), dtype=np.int64), np.zeros(q, dtype=bool)
        off = y - self.center  # any formula will do here: the margin covers its rounding
        delta = np.sqrt((off * off).sum(axis=1))
        bound = (self.bound - delta * (1.0 + REL)) * (1.0 - REL)
        y_t = np.ascontiguousarray(y.T)
        d = distances_coord_major(y_t[:, :, None] - self._points_t[:, None, :])
        if k > 1 and snap.max_count == 1 and len(self.members) >= k:
            # distinct points only, members by increasing number: a stable sort is the order
            order = np.argsort(d, axis=1, kind="stable")[:, :k]
            dist = d[np.arange(q)[:, None], order]
            return dist, self._first[order], dist[:, k - 1] < bound
        u = np.broadcast_to(self.members, d.shape)
        return select(
            u, d, bound, k, snap.first, snap.count, snap.nxt, snap.max_count, uid_sorted=True
        )
