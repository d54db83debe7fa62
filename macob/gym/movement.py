"""`macob/ToolArmMovement-v0` (and `-3D-v0`): one step is one movement, the paper's unit.

    action        (motor_dim,) float32 in [-1, 1]: the DMP parameters of one movement (12 in the
                  2-D scene, 15 in the 3-D one); values outside are clipped, as by `execute`
    observation   "observation": (sensory_dim,) the outcome of the last movement (the sensory
                  vector `env.execute` returns; at the reset, the scene at rest with the gripper
                  state 0), "achieved_goal": (dim,) the selected object's final position in it,
                  "desired_goal": (dim,) the episode's goal (`macob.envs.goals`)
    episode       `max_movements` movements from the scene's reset (truncated; never
                  terminated), the goal fixed; every movement starts from the reset, as in the
                  paper
    info          "is_success", "distance", "movements" (so far in the episode)

`reset(seed=...)` seeds one Generator (`np_random`) that draws the goal and is the backend's
`rng` (animals, stick-angle noise): the same seed and actions give the same episode.
`reset(options={"goal": (dim,)})` sets the goal. A rejected action (wrong shape, NaN) raises
ValueError and leaves the episode as it was; so does a MuJoCo blow-up (`SimulationError`), which
may have advanced the random stream.
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces
from gymnasium.error import ResetNeeded

from macob.dmp import DEFAULT_VARIANT
from macob.envs import make_env
from macob.envs.goals import DEFAULT_THRESHOLD, rest_positions
from macob.gym.goal_env import GoalEnv

BACKENDS = ("reference", "mujoco")


class ToolArmMovementEnv(GoalEnv):
    """The tool-use world, one movement per step.

    object: the item to bring (magnetic1, hookloop1, stick1, stick2, hand); reward_type:
    "sparse" or "dense"; backend: "reference" (2-D only) or "mujoco"; scene: "tool_arm_2d",
    "tool_arm_3d" or an MJCF path; noise: stick-angle std (units of pi); dmp: the DMP variant;
    max_movements: episode length; distance_threshold: success distance (m).
    `macob_env` is the underlying `macob.envs.Environment`.
    """

    metadata = {"render_modes": []}

    def __init__(self, object: str = "magnetic1", reward_type: str = "sparse",
                 backend: str = "reference", scene: str = "tool_arm_2d", noise: float = 0.0,
                 dmp: str = DEFAULT_VARIANT, max_movements: int = 10,
                 distance_threshold: float = DEFAULT_THRESHOLD, render_mode: str | None = None):
        if backend not in BACKENDS:
            raise ValueError(f"unknown backend {backend!r}; valid backends: {', '.join(BACKENDS)}")
        if render_mode is not None:
            raise ValueError(f"{type(self).__name__} does not render (render_mode {render_mode!r})"
                             f"; use env.unwrapped.macob_env.render_video(m, path), or "
                             f"macob/ToolArm-v0 with render_mode='rgb_array'")
        if int(max_movements) != max_movements or max_movements < 1:
            raise ValueError(f"max_movements must be an integer >= 1, got {max_movements!r}")
        self.macob_env = env = make_env(backend, noise=noise, dmp=dmp, scene=scene)
        self.max_movements = int(max_movements)
        self.render_mode = None
        self._init_goals(env.scene, object, reward_type, distance_threshold, env.sensory_dim)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(env.motor_dim,), dtype=np.float32)
        rest = rest_positions(env.scene)
        n = len(env.scene.sample_steps)
        self._rest = env.sample({k: np.broadcast_to(v, (1, n, len(v))) for k, v in rest.items()},
                                np.zeros((1, n)), at=slice(None))[0]
        self._goal_index = env.layout.final_position(object)
        self._outcome: np.ndarray | None = None
        self._movements: int | None = None

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        goal = self._episode_goal(options)
        super().reset(seed=seed)
        self.macob_env.reset_rng(self.np_random)
        self.goal = self.goals.sample(self.np_random) if goal is None else goal
        self._outcome = self._rest
        self._movements = 0
        obs, _, info = self._step_result()
        return obs, info

    def step(self, action):
        if self._movements is None or self._movements >= self.max_movements:
            raise ResetNeeded("call reset() before step(): the episode has not started or is "
                              f"over ({self.max_movements} movements)")
        self._outcome = self.macob_env.execute(action)
        self._movements += 1
        obs, reward, info = self._step_result()
        return obs, reward, False, self._movements >= self.max_movements, info

    def _step_result(self):
        s = self._outcome
        obs, reward, info = self._transition(s.copy(), s[self._goal_index])
        info["movements"] = self._movements
        return obs, reward, info
