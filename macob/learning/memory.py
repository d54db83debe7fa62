"""Growing point arrays with a lazily maintained k-NN index; the shared motor memory.

`PointMemory` is a growing (n, dim) float64 array whose `GrowingIndex` is brought up to date
only when it is asked for (the interest model's goals: a batch of updates needs the array, a
single update the index).

In a modular explorer every module appends the same executed motor vector at every iteration
(spec 4.2 step 5), so the 15 modules' databases hold identical motor arrays. `MotorMemory` holds
that array once, with one lazily maintained `GrowingIndex` over it (the LWLR forward query and the
NN forward), and each model keeps only its sensory side.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from macob.arrays import finite_array
from macob.learning.knn import GrowingIndex

__all__ = ["MotorMemory", "PointMemory"]


class PointMemory:
    """A growing (n, dim) float64 array of points with a lazily maintained k-NN index.

    dim: point dimension. Storage grows by doubling; `array` is a read-only view of the n rows.
    `index` is a `GrowingIndex` over the rows, brought up to date when it is accessed (so a
    memory whose index is never asked for never builds one).
    """

    def __init__(self, dim: int) -> None:
        if int(dim) != dim or dim < 1:
            raise ValueError(f"{type(self).__name__}: dim must be a positive integer, got {dim!r}")
        self.dim = int(dim)
        self._data = np.empty((0, self.dim))
        self._n = 0
        self._index: GrowingIndex | None = None

    def __len__(self) -> int:
        return self._n

    @property
    def array(self) -> np.ndarray:
        """(n, dim) read-only view of the stored motor vectors."""
        view = self._data[: self._n]
        view.flags.writeable = False
        return view

    @property
    def index(self) -> GrowingIndex:
        """Exact k-NN index over `array` (insertion index = row), up to date."""
        if self._index is None:
            self._index = GrowingIndex(self.dim)
        done = len(self._index)
        if done < self._n:
            self._index.add_many(self._data[done : self._n])
        return self._index

    def _reserve(self, need: int) -> None:
        if need > len(self._data):
            cap = max(64, 2 * len(self._data), need)  # doubling, or exactly a large batch
            data = np.empty((cap, self.dim))
            data[: self._n] = self._data[: self._n]
            self._data = data

    def append(self, x: ArrayLike) -> None:
        """Append one point x (dim,)."""
        self._append(finite_array(x, self.dim, f"{type(self).__name__}.append", (1,)))

    def _append(self, x: np.ndarray) -> None:
        if self._n == len(self._data):
            self._reserve(self._n + 1)
        self._data[self._n] = x
        self._n += 1

    def extend(self, points: ArrayLike) -> None:
        """Append points (n, dim) in row order."""
        points = finite_array(points, self.dim, f"{type(self).__name__}.extend", (2,))
        self._reserve(self._n + len(points))
        self._data[self._n : self._n + len(points)] = points
        self._n += len(points)

    def nbytes(self) -> int:
        """Approximate memory held (array capacity and index), in bytes."""
        return self._data.nbytes + (self._index.nbytes() if self._index is not None else 0)

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_data"] = self._data[: self._n].copy()
        state["_index"] = None  # rebuilt in one batch on first use
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)


class MotorMemory(PointMemory):
    """The motor vectors of an explorer's models, held once (a `PointMemory` of dimension dim).

    Models append through `claim(position, m)`: the first model to store its position-th point
    appends m, the others check that the memory already holds exactly that m there.
    """

    def claim(self, position: int, m: np.ndarray) -> None:
        """Make row `position` hold m (dim,): append it if position == len(self), else check it.

        Raises ValueError when the memory holds a different vector there, or when position is
        beyond the end (a model cannot skip points).
        """
        if position == self._n:
            self._append(finite_array(m, self.dim, "MotorMemory.claim: m", (1,)))
        elif position < self._n:
            if not (self._data[position] == m).all():
                raise ValueError(
                    f"MotorMemory: row {position} holds {self._data[position]!r}, "
                    f"not the motor vector {m!r} given by a model sharing it"
                )
        else:
            raise ValueError(
                f"MotorMemory: a model at position {position} is ahead of the "
                f"shared memory ({self._n} rows)"
            )

    def claim_many(self, position: int, motor: np.ndarray) -> None:
        """`claim` for the rows position .. position + len(motor) - 1 at once."""
        if position > self._n:
            raise ValueError(
                f"MotorMemory: a model at position {position} is ahead of the "
                f"shared memory ({self._n} rows)"
            )
        overlap = min(self._n - position, len(motor))
        if overlap and not np.array_equal(
            self._data[position : position + overlap], motor[:overlap]
        ):
            raise ValueError(
                f"MotorMemory: rows {position}..{position + overlap - 1} differ from "
                f"the motor vectors given by a model sharing the memory"
            )
        if overlap < len(motor):
            self.extend(motor[overlap:])
