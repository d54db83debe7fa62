"""The sensory layout: named subspaces of the sensory vector, their slices and bounds.

Each sensory item (hand, stick ends, objects, animals, statics) contributes its components
(x, y, and the gripper state for the hand) sampled at a few time steps, component-major:
an object's 6-D space in the 2-D scene is (x@15, x@32, x@49, y@15, y@32, y@49) (spec 2.6).
The layout is derived from a scene, so a new scene gets its subspaces (and hence its
exploration modules) for free.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from macob.scene import Scene


@dataclass(frozen=True)
class Subspace:
    """One item's block of the sensory vector."""

    name: str
    start: int
    components: tuple[str, ...]
    n_samples: int

    @property
    def dim(self) -> int:
        return len(self.components) * self.n_samples

    @property
    def stop(self) -> int:
        return self.start + self.dim

    def dims(self, component: str, sample: int = -1) -> int:
        """Index in the full vector of one component at one sample (default: the last)."""
        k = self.components.index(component)
        return self.start + k * self.n_samples + range(self.n_samples)[sample]


@dataclass(frozen=True)
class SensoryLayout:
    """Ordered named subspaces covering the whole sensory vector, all in [-bound, bound]."""

    subspaces: tuple[Subspace, ...]
    bound: float

    @classmethod
    def from_items(
        cls, items: list[tuple[str, tuple[str, ...]]], n_samples: int, bound: float
    ) -> SensoryLayout:
        """Build a layout from (name, components) pairs in sensory order."""
        start, subspaces = 0, []
        for name, components in items:
            subspaces.append(Subspace(name, start, tuple(components), n_samples))
            start = subspaces[-1].stop
        return cls(tuple(subspaces), float(bound))

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.subspaces)

    @property
    def dim(self) -> int:
        return self.subspaces[-1].stop if self.subspaces else 0

    def __getitem__(self, name: str) -> Subspace:
        for subspace in self.subspaces:
            if subspace.name == name:
                return subspace
        raise KeyError(f"unknown sensory subspace {name!r}; valid names: {', '.join(self.names)}")

    def slice(self, name: str) -> slice:
        """The slice of the full vector that holds one subspace."""
        subspace = self[name]
        return slice(subspace.start, subspace.stop)

    def project(self, s: np.ndarray, name: str) -> np.ndarray:
        """Project sensory vector(s) (..., dim) onto one subspace (..., d)."""
        return np.asarray(s)[..., self.slice(name)]

    def bounds(self, name: str | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper bounds of one subspace, or of the whole vector when name is None."""
        d = self.dim if name is None else self[name].dim
        return np.full(d, -self.bound), np.full(d, self.bound)

    def final_position(self, name: str) -> list[int]:
        """Full-vector indices of an item's position at the last sample ([23, 26] for magnetic1)."""
        subspace = self[name]
        return [subspace.dims(c) for c in subspace.components if c != "gripper"]


def layout_of(scene: Scene) -> SensoryLayout:
    """The sensory layout of a `macob.scene.Scene`: its items in order, the hand with gripper."""
    items = [
        (name, scene.components + (("gripper",) if name == "hand" else ())) for name in scene.order
    ]
    return SensoryLayout.from_items(items, len(scene.sample_steps), scene.sensory_bound)
