"""`macob/ToolArmMovement-v0` (and `-3D-v0`, `...Dense-v0`): one step is one movement, the
paper's unit.

    action        (motor_dim,) float32 in [-1, 1]: the DMP parameters of one movement (12 in the
                  2-D scene, 15 in the 3-D one); values outside are clipped, as by `execute`
    observation   "observation": (sensory_dim,) the outcome of the last movement (the sensory
                  vector `env.execute` returns; at the reset, the scene at rest with the gripper
                  state 0), "achieved_goal": (dim,) the selected object's final position in it,
                  "desired_goal": (dim,) the episode's goal (`macob.envs.goals`)
    episode       movements from the scene's reset with the goal fixed, every movement from the
                  reset, as in the paper; never terminated; truncated by the registered ids'
                  TimeLimit (10 movements) or, when `max_movements` is given, by the env itself
    info          "is_success", "distance", "movements" (so far in the episode)
    render        render_mode="rgb_array": `render()` is the last movement's final frame
                  (height, width, 3) uint8 (after reset: the scene at rest); `render_movement()`
                  its 50 frames, one per control step. Both replay the movement with the random
                  draws it had, from a copy: the episode's random stream is untouched

`reset(seed=...)` seeds one Generator (`np_random`) that draws the goal and is the backend's
`rng` (animals, stick-angle noise): the same seed and actions give the same episode.
`reset(options={"goal": (dim,)})` sets the goal. A rejected action (wrong shape, NaN) raises
ValueError and leaves the episode as it was; so does a MuJoCo blow-up (`SimulationError`), which
may have advanced the random stream.
"""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
from gymnasium import spaces
from numpy.typing import ArrayLike

from macob.dmp import DEFAULT_VARIANT
from macob.envs import make_env
from macob.envs.base import Trajectory
from macob.envs.goals import DEFAULT_THRESHOLD, rest_positions
from macob.envs.render import player
from macob.gym.goal_env import GoalEnv, Info, Observation, Step, check_limit

BACKENDS = ("reference", "mujoco")


class ToolArmMovementEnv(GoalEnv):
    """The tool-use world, one movement per step.

    object: the item to bring (magnetic1, hookloop1, stick1, stick2, hand); reward_type:
    "sparse" or "dense"; backend: "reference" (2-D only) or "mujoco"; scene: "tool_arm_2d",
    "tool_arm_3d" or an MJCF path; noise: stick-angle std (units of pi); dmp: the DMP variant;
    max_movements: the env's own episode length (None: the TimeLimit's); distance_threshold:
    success distance (m); render_mode: None or "rgb_array"; width, height: frame size (pixels).
    `macob_env` is the underlying `macob.envs.Environment`.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 2}

    def __init__(
        self,
        object: str = "magnetic1",
        reward_type: str = "sparse",
        backend: str = "reference",
        scene: str = "tool_arm_2d",
        noise: float = 0.0,
        dmp: str = DEFAULT_VARIANT,
        max_movements: int | None = None,
        distance_threshold: float = DEFAULT_THRESHOLD,
        render_mode: str | None = None,
        width: int = 480,
        height: int = 480,
    ) -> None:
        if backend not in BACKENDS:
            raise ValueError(f"unknown backend {backend!r}; valid backends: {', '.join(BACKENDS)}")
        self._init_render(render_mode, width, height)
        self.max_movements = check_limit("max_movements", max_movements)
        self.macob_env = env = make_env(backend, noise=noise, dmp=dmp, scene=scene)
        self._init_goals(env.scene, object, reward_type, distance_threshold, env.sensory_dim)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(env.motor_dim,), dtype=np.float32)
        rest = rest_positions(env.scene)
        n = len(env.scene.sample_steps)
        self._rest = env.sample(
            {k: np.broadcast_to(v, (1, n, len(v))) for k, v in rest.items()},
            np.zeros((1, n)),
            at=slice(None),
        )[0]
        self._rest_pose = Trajectory(
            joints=np.zeros((1, len(env.scene.arm.joints))),
            gripper=np.zeros(1),
            positions={k: v[None] for k, v in rest.items()},
            handles={s.name: np.asarray(s.handle)[None] for s in env.scene.sticks},
            sensory=self._rest,
        )
        self._goal_index = env.layout.final_position(object)
        self._outcome: np.ndarray | None = None
        self._movements: int | None = None
        self._replay: tuple[np.ndarray, np.random.Generator] | None = None

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Observation, Info]:
        goal = self._episode_goal(options)
        super().reset(seed=seed)
        self.macob_env.reset_rng(self.np_random)
        self.goal = self.goals.sample(self.np_random) if goal is None else goal
        self._outcome = self._rest
        self._movements = 0
        self._replay = None
        obs, _, info = self._step_result(self._outcome)
        return obs, info

    def step(self, action: ArrayLike) -> Step:
        movements = self._check_running(self._movements, self.max_movements, "movements")
        before = copy.deepcopy(self.macob_env.rng) if self.render_mode else None
        self._outcome = self.macob_env.execute(action)
        if before is not None:
            self._replay = (np.array(action, dtype=float), before)
        self._movements = movements + 1
        obs, reward, info = self._step_result(self._outcome)
        return obs, reward, False, self._over(self._movements, self.max_movements), info

    def _step_result(self, s: np.ndarray) -> tuple[Observation, float, Info]:
        """The transition to the outcome s (sensory_dim,)."""
        obs, reward, info = self._transition(s.copy(), s[self._goal_index])
        info["movements"] = self._movements
        return obs, reward, info

    def render(self) -> np.ndarray | None:
        """The last movement's final frame, (height, width, 3) uint8 (render_mode "rgb_array";
        after reset, the scene at rest); None without a render mode."""
        if self.render_mode != "rgb_array":
            return None
        return self._frames(steps=[-1])[0]

    def render_movement(self) -> np.ndarray:
        """The last movement's frames, (50, height, width, 3) uint8, one per control step
        (after reset, (1, height, width, 3): the scene at rest). Needs render_mode "rgb_array"."""
        if self.render_mode != "rgb_array":
            raise ValueError(
                f"render_movement() needs render_mode='rgb_array', got {self.render_mode!r}"
            )
        return self._frames(steps=None)

    def _frames(self, steps: list[int] | None) -> np.ndarray:
        """Frames of the last movement (or the rest pose), replayed from a copy of the random
        state it started from."""
        if self._replay is None:
            return player(self.macob_env).frames(self._rest_pose, self.size, steps=[0])
        action, before = self._replay
        env, live = self.macob_env, self.macob_env.rng
        env.reset_rng(copy.deepcopy(before))
        try:
            trajectory = env.trajectory(action)
        finally:
            env.reset_rng(live)
        steps = None if steps is None else [t % len(trajectory.gripper) for t in steps]
        return player(env).frames(trajectory, self.size, steps=steps)
