"""Goals for the goal-conditioned interfaces (`macob.gym`, `macob.envs.control` tasks): bring one
item of a scene to a position.

The item is one whose position the arm can change: the hand, a stick (its end) or an object of
tolerance > 0 (`goal_items`). Its goals are drawn uniformly from the positions the arm can bring
it to: the disc (2-D) or the upper half-ball (3-D, z >= the arm base's: on or above the table)
around the arm base whose radius is the arm's reach (the sum of its segment lengths) for the
hand, and the reach plus the length of the stick of the item's kind for a stick or an object
(the end of a held stick: the handle at the hand, the stick along the last segment), cut to the
sensory bound; a goal is never within the success distance of the item's rest position, so no
goal is met without moving the item.

    space = goal_space(scene, "magnetic1")       # GoalSpace: the region, rest, threshold
    goal = space.sample(rng)                     # (dim,)  (a numpy Generator or RandomState)
    space.distance(achieved, desired)            # (...,)  L2, vectorised over leading dims
    space.success(achieved, desired)             # (...,)  bool: distance < threshold
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from macob.scene import Scene

DEFAULT_THRESHOLD = 0.1  # m: success distance (the objects are 0.08 m boxes)


def rest_positions(scene: Scene) -> dict[str, np.ndarray]:
    """Every sensory item's position (dim,) at the scene's reset, in sensory order (the hand's
    from the model's forward kinematics at zero joints)."""
    model = mujoco.MjModel.from_xml_path(str(scene.path))
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    rest = {"hand": data.site("hand").xpos[: scene.dim].copy()}
    rest |= {s.name: np.array(s.end) for s in scene.sticks}
    rest |= {i.name: np.array(i.position) for i in scene.items}
    return {name: rest[name] for name in scene.order}


def goal_items(scene: Scene) -> tuple[str, ...]:
    """The items the arm can move, in sensory order: the hand, the sticks, the objects of
    tolerance > 0 (`magnetic1`, `hookloop1` in the shipped scenes)."""
    movable = {"hand"} | {s.name for s in scene.sticks}
    movable |= {o.name for o in scene.objects if o.tolerance > 0}
    return tuple(name for name in scene.order if name in movable)


@dataclass(frozen=True)
class GoalSpace:
    """Where one item can be brought, and when it is there.

    item: its name; center: (dim,) the arm base; radius: m; bound: the sensory bound (every
    coordinate of a goal in [-bound, bound]); rest: (dim,) the item's rest position; threshold:
    the success distance (m).
    """

    item: str
    center: np.ndarray
    radius: float
    bound: float
    rest: np.ndarray
    threshold: float

    @property
    def dim(self) -> int:
        return len(self.center)

    def _box(self) -> tuple[np.ndarray, np.ndarray]:
        """The region's bounding box cut to the bound (3-D: from the base's height up)."""
        low = np.maximum(self.center - self.radius, -self.bound)
        high = np.minimum(self.center + self.radius, self.bound)
        if self.dim == 3:
            low[2] = max(low[2], self.center[2])
        return low, high

    def contains(self, points: Any) -> np.ndarray:
        """(..., dim) -> (...,) bool: in the region and farther than the threshold from rest."""
        points = np.asarray(points, dtype=float)
        low, high = self._box()
        inside = (
            (np.linalg.norm(points - self.center, axis=-1) <= self.radius)
            & (points >= low).all(axis=-1)
            & (points <= high).all(axis=-1)
        )
        return inside & (np.linalg.norm(points - self.rest, axis=-1) >= self.threshold)

    def sample(self, rng: Any, n: int | None = None) -> np.ndarray:
        """Goals uniform in the region: (dim,), or (n, dim) with n; by rejection from the
        bounding box, one candidate at a time (`rng.uniform`: a Generator or a RandomState)."""
        low, high = self._box()
        goals = []
        for _ in range(1 if n is None else n):
            goal = rng.uniform(low, high)
            while not self.contains(goal):
                goal = rng.uniform(low, high)
            goals.append(goal)
        return goals[0] if n is None else np.array(goals).reshape(n, self.dim)

    def check(self, goal: Any) -> np.ndarray:
        """A goal given by the user as (dim,) float64, finite and within the sensory bound (it
        need not be reachable); anything else is a ValueError."""
        goal = np.asarray(goal, dtype=float)
        if (
            goal.shape != (self.dim,)
            or not np.isfinite(goal).all()
            or np.abs(goal).max() > self.bound
        ):
            raise ValueError(
                f"a goal for {self.item} must be {self.dim} finite numbers in "
                f"[-{self.bound}, {self.bound}], got {goal.tolist()!r}"
            )
        return goal

    def distance(self, achieved: Any, desired: Any) -> np.ndarray:
        """L2 distance of positions (..., dim) and goals (..., dim), broadcast -> (...,)."""
        return np.linalg.norm(np.asarray(achieved, dtype=float) - desired, axis=-1)

    def success(self, achieved: Any, desired: Any) -> np.ndarray:
        """(...,) bool: the achieved position is strictly within the threshold of the goal."""
        return self.distance(achieved, desired) < self.threshold


def goal_space(
    scene: Scene, item: str = "magnetic1", threshold: float = DEFAULT_THRESHOLD
) -> GoalSpace:
    """The goals of one movable item of a scene (see the module docstring for the region)."""
    items = goal_items(scene)
    if item not in items:
        raise ValueError(f"unknown goal object {item!r}; the arm can move: {', '.join(items)}")
    threshold = float(threshold)
    if not (np.isfinite(threshold) and threshold > 0):
        raise ValueError(f"distance_threshold must be a positive number (m), got {threshold!r}")
    kind = (
        None
        if item == "hand"
        else next(
            (s.kind for s in scene.sticks if s.name == item),
            next((o.kind for o in scene.objects if o.name == item), None),
        )
    )
    radius = sum(scene.arm.lengths)
    if kind is not None:
        radius += scene.stick_of_kind(kind).length
    center = np.array(scene.arm.base, dtype=float)
    return GoalSpace(
        item=item,
        center=center,
        radius=float(radius),
        bound=scene.sensory_bound,
        rest=rest_positions(scene)[item],
        threshold=threshold,
    )
