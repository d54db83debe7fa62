"""The fast objective of the LWLR inverse, bit-equal to the plain one (spec 3.6).

The plain objective of `LWLRModel.inverse` is e(M) = |LWLR(M) - goal|^2 row by row, each row's
k nearest motor vectors found by a query of the whole motor index. `FastObjective` returns the
same values bit for bit on the batches L-BFGS-B asks (a point and its finite-difference points,
all within 1e-8 of the point), by two exact shortcuts:

* neighbourhoods: the k-NN come from `Neighbourhood`s fetched around the optimiser's points and
  reused while it stays near them (the last 4, the latest used first). The 2nd to 4th batches
  of an inverse are the first line search's trial points, far apart, whose neighbourhoods are
  almost never used again: those fetch only the k + 1 nearest points;
* the interpolant route: the batch is first tried by `interpolant_near` from the first point's
  own k-NN and gap. When that proves every row takes the interpolant route, one interpolant
  (cached by neighbour set for the inverse) answers all rows; when it proves that every row
  has the same neighbours but takes the weighted-Gram route, the rows' distances are taken to
  those k neighbours only, in the index's order (distance, then insertion index).

An objective is valid for one inverse: the index must not change while it is used.
"""

from __future__ import annotations

import numpy as np

from macob.learning.knn import GrowingIndex, Neighbourhood, distances_of
from macob.learning.lwlr import Interpolant, interpolant_near, lwlr_predict

__all__ = ["FastObjective"]

_KEPT = 4  # neighbourhoods kept by one inverse
_SMALL = range(2, 5)  # batches (counted from 1) whose neighbourhoods hold only k + 1 points


class FastObjective:
    """e(M) = |LWLR(M) - goal|^2, (q, motor_dim) -> (q,), for the batches of one inverse.

    motor: (n, motor_dim) stored motor vectors, row = insertion index of `index`; index: the
    exact k-NN index over them; sensory: the index of their outcomes (`points(idx)` gives rows
    (..., sensory_dim)); goal: (sensory_dim,); k, sigma, regression: the LWLR settings;
    neighbourhood_size: distinct motor vectors fetched around a point.
    """

    def __init__(
        self,
        motor: np.ndarray,
        index: GrowingIndex,
        sensory: GrowingIndex,
        goal: np.ndarray,
        k: int,
        sigma: float,
        regression: str,
        neighbourhood_size: int,
    ) -> None:
        self.motor, self.index, self.sensory, self.goal = motor, index, sensory, goal
        self.k, self.sigma, self.regression = k, sigma, regression
        self.neighbourhood_size = neighbourhood_size
        self.kept: list[Neighbourhood] = []  # the latest used first
        self.interpolants: dict[tuple[int, ...], Interpolant] = {}  # by neighbour set
        self.batches = 0
        # interpolant_near needs the gram regression, at most motor_dim + 1 neighbours, and
        # distinct points (for Neighbourhood.nearest)
        self.near = (
            regression == "gram" and k <= motor.shape[1] + 1 and index.n_unique == len(index)
        )

    def __call__(self, x: np.ndarray) -> np.ndarray:
        self.batches += 1
        diff = self.predict(x) - self.goal
        return (diff * diff).sum(axis=1)

    def predict(self, x: np.ndarray) -> np.ndarray:
        """LWLR at the rows of x (q, motor_dim), every row near x[0]: (q, sensory_dim)."""
        if self.near:
            found = self._nearest(x[0])
            if found is not None:
                dist, idx, gap = found
                motor_nb, sensory_nb = self.motor[idx], self.sensory.points(idx)
                pred, gram = interpolant_near(
                    x, motor_nb, sensory_nb, dist, idx, gap, self.sigma, self.interpolants
                )
                if pred is not None:
                    return pred
                if gram:  # every row has x[0]'s neighbours and takes the weighted-Gram route
                    dist, idx = self._same_neighbours(x, idx)
                    return lwlr_predict(
                        self.motor[idx],
                        self.sensory.points(idx),
                        dist,
                        x,
                        self.sigma,
                        self.regression,
                    )
        dist, idx = self._neighbours(x)
        return lwlr_predict(
            self.motor[idx], self.sensory.points(idx), dist, x, self.sigma, self.regression, ids=idx
        )

    def _same_neighbours(self, x: np.ndarray, idx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(distances (q, k), insertion indices (q, k)) of the rows of x, whose k-NN
        `interpolant_near` proved to be the points idx (k,): as `index.query`, each row's
        neighbours by distance, ties by insertion index."""
        idx = np.sort(idx)
        d = distances_of(self.motor, np.repeat(idx[None], len(x), axis=0), x)
        order = np.argsort(d, axis=1, kind="stable")
        return d[np.arange(len(x))[:, None], order], idx[order]

    def _fetch(self, y: np.ndarray) -> Neighbourhood:
        size = self.k + 1 if self.batches in _SMALL else self.neighbourhood_size
        nb = self.index.neighbourhood(y, size)
        self.kept.insert(0, nb)
        del self.kept[_KEPT:]
        return nb

    def _nearest(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray, float] | None:
        """(distances (k,), insertion indices (k,), gap) of one point y, or None."""
        for j, nb in enumerate(self.kept):
            if nb.may_answer(y):
                found = nb.nearest(y, self.k)
                if found is not None:
                    if j:
                        self.kept.insert(0, self.kept.pop(j))
                    return found
        return self._fetch(y).nearest(y, self.k)

    def _neighbours(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(distances (q, k), insertion indices (q, k)) of the rows of x, as `index.query`."""
        k, kept = self.k, self.kept
        for j, nb in enumerate(kept):  # usually the latest neighbourhood answers all
            if not nb.may_answer(x[0]):
                continue
            d, i, ok = nb.query(x, k)
            if ok.all():
                if j:
                    kept.insert(0, kept.pop(j))
                return d, i
            if ok.any():
                break
        else:
            ok = np.zeros(len(x), dtype=bool)
            d, i = np.empty((len(x), k)), np.empty((len(x), k), dtype=np.int64)
        dist, idx = d, i
        rows = np.flatnonzero(~ok)
        while rows.size:  # fetch a neighbourhood around the first point not answered
            d, i, ok = self._fetch(x[rows[0]]).query(x[rows], k)
            if not ok[0]:  # a tie at the neighbourhood's edge: ask the index
                d, i = self.index.query(x[rows], k)
                ok[:] = True
            dist[rows[ok]], idx[rows[ok]] = d[ok], i[ok]
            rows = rows[~ok]
        return dist, idx
