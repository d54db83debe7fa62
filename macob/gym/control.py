"""`macob/ToolArm-v0` (and `-3D-v0`): one step is one control step of the MuJoCo world, through
the dm_control task `macob.envs.control.load(task="bring")`.

    action        (joints + 1,) float32 in [-1, 1]: the joints' servo targets (units of pi) and
                  the gripper command (>= 0 open); 4 numbers in 2-D, 5 in 3-D
    observation   "observation": every sensory item's position (dim each, sensory order), the
                  gripper state and the joint angles (units of pi), clipped to the sensory bound
                  (by the task);
                  "achieved_goal": (dim,) the selected object's position now; "desired_goal":
                  (dim,) the episode's goal
    episode       control steps from the scene's reset, never terminated; truncated by the
                  registered ids' TimeLimit (50 control steps, one movement's worth) or, when
                  `max_steps` is given, by the env itself
    render        render_mode="rgb_array": (height, width, 3) uint8 of the current state, from
                  the scene's video camera (MuJoCo offscreen rendering, `macob.envs.render`)

Rewards are gymnasium-robotics' (`macob.gym.goal_env`), on the same distance as the dm_control
task's. `reset(seed=...)` seeds `np_random`, which the task uses as is (goal, animals, stick
noise). A rejected action (wrong shape, NaN) raises ValueError before anything moves.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium import spaces
from numpy.typing import ArrayLike

from macob.envs.control import load
from macob.envs.goals import DEFAULT_THRESHOLD
from macob.envs.render import Offscreen
from macob.gym.goal_env import GoalEnv, Info, Observation, Step, check_limit
from macob.scene import Scene


class ToolArmEnv(GoalEnv):
    """The tool-use world, one control step per step.

    object, reward_type, noise, distance_threshold: as `ToolArmMovementEnv`; scene:
    "tool_arm_2d" or "tool_arm_3d"; max_steps: the env's own episode length in control steps
    (None: the TimeLimit's); render_mode: None or "rgb_array"; width, height: frame size
    (pixels). `dm_env` is the underlying dm_control environment, `task` its `ToolUse` task.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 25}

    def __init__(
        self,
        object: str = "magnetic1",
        reward_type: str = "sparse",
        scene: str = "tool_arm_2d",
        noise: float = 0.0,
        max_steps: int | None = None,
        distance_threshold: float = DEFAULT_THRESHOLD,
        render_mode: str | None = None,
        width: int = 480,
        height: int = 480,
    ) -> None:
        self._init_render(render_mode, width, height)
        self.max_steps = check_limit("max_steps", max_steps)
        self.dm_env = load(
            noise=noise,
            scene=scene,
            task="bring",
            object=object,
            distance_threshold=distance_threshold,
            time_limit=float("inf"),
        )
        self.task = self.dm_env.task
        self.scene: Scene = self.task.scene
        self._renderer: Offscreen | None = None
        joints = len(self.scene.arm.joints)
        self._init_goals(
            self.scene,
            object,
            reward_type,
            distance_threshold,
            len(self.scene.order) * self.scene.dim + 1 + joints,
        )
        self.action_space = spaces.Box(-1.0, 1.0, shape=(joints + 1,), dtype=np.float32)
        self._steps: int | None = None

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Observation, Info]:
        goal = self._episode_goal(options)
        super().reset(seed=seed)
        self.task.reseed(self.np_random)
        timestep = self.dm_env.reset()
        if goal is not None:
            self.task.goal = goal
        self.goal = self.task.goal
        self._steps = 0
        obs, _, info = self._step_result(timestep.observation)
        return obs, info

    def step(self, action: ArrayLike) -> Step:
        steps = self._check_running(self._steps, self.max_steps, "control steps")
        timestep = self.dm_env.step(action)
        self._steps = steps + 1
        obs, reward, info = self._step_result(timestep.observation)
        return obs, reward, False, self._over(self._steps, self.max_steps), info

    def _step_result(self, observation: dict[str, np.ndarray]) -> tuple[Observation, float, Info]:
        vector = np.concatenate(
            [observation[name] for name in self.scene.order]
            + [observation["gripper"], observation["joints"]]
        )
        obs, reward, info = self._transition(vector, observation[self.goals.item])
        info["steps"] = self._steps
        return obs, reward, info

    def render(self) -> np.ndarray | None:
        """The current state as (height, width, 3) uint8 (render_mode "rgb_array")."""
        if self.render_mode != "rgb_array":
            return None
        if self._renderer is None:
            self._renderer = Offscreen(
                self.dm_env.physics.model.ptr, self.size, camera=self.scene.camera
            )
        return self._renderer.render(self.dm_env.physics.data.ptr)

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
