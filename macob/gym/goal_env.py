"""What macob's Gymnasium environments share: the goal-conditioned observation, the reward and
the goal of an episode, in gymnasium-robotics' convention.

    observation   Dict("observation": (n,), "achieved_goal": (dim,), "desired_goal": (dim,)),
                  float64 in [-bound, bound] (the scene's sensory bound, 1.5)
    reward        sparse: 0 when the achieved position is strictly within `distance_threshold`
                  of the goal, else -1; dense: -distance (m)
    info          "is_success" (1.0 / 0.0) and "distance" (m)

`compute_reward(achieved_goal, desired_goal, info)` takes (..., dim) arrays (hindsight relabelling
calls it on batches) and returns (...,) float64; `info` is not used.
"""

from __future__ import annotations

import gymnasium
import numpy as np
from gymnasium import spaces

from macob.envs.goals import GoalSpace, goal_space
from macob.scene import Scene

REWARD_TYPES = ("sparse", "dense")


class GoalEnv(gymnasium.Env):
    """A goal-conditioned macob environment (subclasses set the action space and the dynamics).

    `goals` is the `GoalSpace` of the selected object; `goal` the current episode's (dim,).
    """

    def _init_goals(self, scene: Scene, object: str, reward_type: str,
                    distance_threshold: float, observation_dim: int):
        if reward_type not in REWARD_TYPES:
            raise ValueError(f"reward_type must be one of {', '.join(REWARD_TYPES)}, got "
                             f"{reward_type!r}")
        self.reward_type = reward_type
        self.goals: GoalSpace = goal_space(scene, object, distance_threshold)
        bound = scene.sensory_bound

        def box(n: int) -> spaces.Box:
            return spaces.Box(-bound, bound, shape=(n,), dtype=np.float64)

        self.observation_space = spaces.Dict({"observation": box(observation_dim),
                                              "achieved_goal": box(scene.dim),
                                              "desired_goal": box(scene.dim)})
        self.goal: np.ndarray | None = None

    def compute_reward(self, achieved_goal, desired_goal, info) -> np.ndarray:
        """Rewards of positions (..., dim) for goals (..., dim) -> (...,) float64."""
        if self.reward_type == "sparse":
            return self.goals.success(achieved_goal, desired_goal).astype(np.float64) - 1.0
        return -self.goals.distance(achieved_goal, desired_goal)

    def _episode_goal(self, options) -> np.ndarray | None:
        """The goal given by `reset(options={"goal": (dim,)})`, checked, or None."""
        options = {} if options is None else dict(options)
        unknown = set(options) - {"goal"}
        if unknown:
            raise ValueError(f"unknown reset option(s) {sorted(unknown)}; valid: 'goal'")
        return None if options.get("goal") is None else self.goals.check(options["goal"])

    def _transition(self, observation: np.ndarray, achieved: np.ndarray):
        """The Dict observation, the reward and the info of a state."""
        obs = {"observation": observation, "achieved_goal": achieved,
               "desired_goal": self.goal.copy()}
        distance = float(self.goals.distance(achieved, self.goal))
        info = {"is_success": float(distance < self.goals.threshold), "distance": distance}
        return obs, float(self.compute_reward(achieved, self.goal, info)), info


__all__ = ["GoalEnv", "REWARD_TYPES"]
