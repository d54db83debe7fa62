"""What macob's Gymnasium environments share: the goal-conditioned observation, the reward and
the goal of an episode, in gymnasium-robotics' convention.

    observation   Dict("observation": (n,), "achieved_goal": (dim,), "desired_goal": (dim,)),
                  float64 in [-bound, bound] (the scene's sensory bound, 1.5)
    reward        sparse: 0 when the achieved position is strictly within `distance_threshold`
                  of the goal, else -1; dense: -distance (m)
    info          "is_success" (1.0 / 0.0) and "distance" (m)

`compute_reward(achieved_goal, desired_goal, info)` takes (..., dim) arrays (hindsight relabelling
calls it on batches) and returns (...,) float64; `info` is not used. `compute_terminated` and
`compute_truncated` (gymnasium-robotics' other two) are False of the same shape: an episode never
terminates, and its length is the TimeLimit's (or the env's own `max_movements` / `max_steps`).

With gymnasium-robotics installed, `GoalEnv` is a `gymnasium_robotics.core.GoalEnv` (importing
`macob.gym` then imports it, about 1 s, its release notice on stderr silenced); without it, a
`gymnasium.Env` with the same methods.
"""

from __future__ import annotations

import contextlib
import importlib.util
import io
from collections.abc import Mapping
from typing import Any

import gymnasium
import numpy as np
from gymnasium import spaces
from gymnasium.error import ResetNeeded
from numpy.typing import ArrayLike

from macob.envs.goals import GoalSpace, goal_space
from macob.scene import Scene

if importlib.util.find_spec("gymnasium_robotics") is not None:
    with contextlib.redirect_stderr(io.StringIO()):  # its import prints a release notice
        from gymnasium_robotics.core import GoalEnv as _Base
else:
    _Base = gymnasium.Env

REWARD_TYPES = ("sparse", "dense")
RENDER_MODES = (None, "rgb_array")

Observation = dict[str, np.ndarray]  # "observation", "achieved_goal", "desired_goal"
Info = dict[str, Any]
Step = tuple[Observation, float, bool, bool, Info]  # obs, reward, terminated, truncated, info


def check_limit(name: str, limit: object) -> int | None:
    """An env's own episode length: None (no limit of its own) or an integer >= 1."""
    if limit is None:
        return None
    if isinstance(limit, bool) or not isinstance(limit, int | np.integer) or limit < 1:
        raise ValueError(f"{name} must be None or an integer >= 1, got {limit!r}")
    return int(limit)


class GoalEnv(_Base):
    """A goal-conditioned macob environment (subclasses set the action space and the dynamics).

    `goals` is the `GoalSpace` of the selected object; `goal` the current episode's (dim,).
    """

    def _init_goals(
        self,
        scene: Scene,
        object: str,
        reward_type: str,
        distance_threshold: float,
        observation_dim: int,
    ) -> None:
        if reward_type not in REWARD_TYPES:
            raise ValueError(
                f"reward_type must be one of {', '.join(REWARD_TYPES)}, got {reward_type!r}"
            )
        self.reward_type = reward_type
        self.goals: GoalSpace = goal_space(scene, object, distance_threshold)
        bound = scene.sensory_bound

        def box(n: int) -> spaces.Box:
            return spaces.Box(-bound, bound, shape=(n,), dtype=np.float64)

        self.observation_space = spaces.Dict(
            {
                "observation": box(observation_dim),
                "achieved_goal": box(scene.dim),
                "desired_goal": box(scene.dim),
            }
        )
        self.goal: np.ndarray | None = None

    def _init_render(self, render_mode: str | None, width: int, height: int) -> None:
        if render_mode not in RENDER_MODES:
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.render_mode = render_mode
        self.size = (int(width), int(height))

    @staticmethod
    def _check_running(done: int | None, limit: int | None, unit: str) -> int:
        """`done`, the steps so far; ResetNeeded before the first reset, or after the env's own
        limit."""
        if done is None or (limit is not None and done >= limit):
            raise ResetNeeded(
                f"call reset() before step(): the episode has not started or is "
                f"over ({limit} {unit})"
            )
        return done

    @staticmethod
    def _over(done: int, limit: int | None) -> bool:
        """Whether the env's own limit truncates the episode now."""
        return limit is not None and done >= limit

    def compute_reward(
        self, achieved_goal: ArrayLike, desired_goal: ArrayLike, info: object
    ) -> np.ndarray:
        """Rewards of positions (..., dim) for goals (..., dim) -> (...,) float64."""
        if self.reward_type == "sparse":
            return self.goals.success(achieved_goal, desired_goal).astype(np.float64) - 1.0
        return -self.goals.distance(achieved_goal, desired_goal)

    def compute_terminated(
        self, achieved_goal: ArrayLike, desired_goal: ArrayLike, info: object
    ) -> np.ndarray:
        """(...,) bool, all False: reaching the goal does not end an episode."""
        return np.zeros(
            np.broadcast_shapes(np.shape(achieved_goal)[:-1], np.shape(desired_goal)[:-1]),
            dtype=bool,
        )

    def compute_truncated(
        self, achieved_goal: ArrayLike, desired_goal: ArrayLike, info: object
    ) -> np.ndarray:
        """(...,) bool, all False: the episode's length is not a function of the goals."""
        return self.compute_terminated(achieved_goal, desired_goal, info)

    def _episode_goal(self, options: Mapping[str, Any] | None) -> np.ndarray | None:
        """The goal given by `reset(options={"goal": (dim,)})`, checked, or None."""
        given = {} if options is None else dict(options)
        unknown = set(given) - {"goal"}
        if unknown:
            raise ValueError(f"unknown reset option(s) {sorted(unknown)}; valid: 'goal'")
        return None if given.get("goal") is None else self.goals.check(given["goal"])

    def _transition(
        self, observation: np.ndarray, achieved: np.ndarray
    ) -> tuple[Observation, float, Info]:
        """The Dict observation, the reward and the info of a state."""
        if self.goal is None:
            raise ResetNeeded("call reset() before step(): the episode has no goal")
        obs = {
            "observation": observation,
            "achieved_goal": achieved,
            "desired_goal": self.goal.copy(),
        }
        distance = float(self.goals.distance(achieved, self.goal))
        info: Info = {"is_success": float(distance < self.goals.threshold), "distance": distance}
        return obs, float(self.compute_reward(achieved, self.goal, info)), info


__all__ = ["GoalEnv", "Info", "Observation", "REWARD_TYPES", "Step", "check_limit"]
