"""A dm_control environment of the tool-use world, for RL code and `dm_control.viewer`.

One environment step is one control step of `macob.envs.mujoco` (`substeps` physics steps):

    action       (joints + 1,) float32 in [-1, 1]: the joints' servo targets (units of pi,
                 relative to the parent link, like the DMP outputs) and the gripper command
                 (>= 0 open, < 0 closed); 4 numbers in the 2-D scene, 5 in the 3-D one
    observation  {item: (dim,) position} for the hand, the stick ends, the objects, the animals
                 and the statics (the sensory layout's names; dim is the scene's space_dim, 2 or
                 3), "gripper" (1,): the gripper state (+1 open, -1 closed, 0 before the first
                 step), "joints" (joints,): the simulated joint angles (units of pi), and in a
                 goal task "goal" (dim,); float64, clipped to the scene's sensory bound, with a
                 bounded spec known before the first reset (`observation_spec`)
    reward       the task's (below)

Tasks (`load(task=...)`):

    "play"          the paper's world: no goal; reward `reward(physics) -> float` when given,
                    else 0
    "bring"         bring `object` (default magnetic1; any of `macob.envs.goals.goal_items`) to
                    a goal drawn at each episode start from the task's random state (uniform in
                    the positions the arm can bring it to, `macob.envs.goals`), or to the fixed
                    `goal`; dense reward in [0, 1]: 1 within `distance_threshold` of the goal,
                    then falling linearly with the distance d, clip(1 - (d - threshold) / (2 r),
                    0, 1), r the goal region's radius
    "bring_sparse"  the same goal, reward 1 within `distance_threshold`, else 0

Rewards follow the Control Suite's convention (in [0, 1]); the Gymnasium environments
(`macob.gym`) use gymnasium-robotics' (0 / -1 and -d) on the same distance. Episodes never
terminate: they end at the time limit (discount 1).

The grasp, release and attach rules are the MuJoCo env's (`ToolWorld`), applied to the simulated
hand after every step; animals random-walk (std 0.01 per step) from the task's random state.
An episode lasts 50 steps by default (one movement), or `time_limit` seconds.

    from macob.envs.control import load
    env = load(seed=0)                        # or load(scene="tool_arm_3d")
    env = load(task="bring_sparse", object="hookloop1", seed=0)
    timestep = env.reset()
    timestep = env.step([0.1, -0.2, 0.3, -1.0])
    from dm_control import viewer; viewer.launch(env)   # with a display
"""

from __future__ import annotations

import collections
from collections.abc import Callable
from typing import Any

import mujoco
import numpy as np

from macob.envs import render  # noqa: F401  (sets MUJOCO_GL before dm_control picks a backend)

# isort: split
from dm_control import mujoco as dm_mujoco
from dm_control.mujoco.wrapper import core
from dm_control.rl import control
from dm_control.suite import base
from dm_env import specs

from macob.arrays import finite_array
from macob.dmp import N_STEPS
from macob.envs.goals import DEFAULT_THRESHOLD, GoalSpace, goal_space
from macob.envs.models import compile_models
from macob.envs.physics import PhysicsSettings, physics_settings
from macob.envs.world import ToolWorld
from macob.scene import Scene, load_scene


class Physics(dm_mujoco.Physics):
    """The tool-use scene's MuJoCo physics (a `dm_control.mujoco.Physics`)."""

    def space_dim(self) -> int:
        """2 (planar scene) or 3 (spatial): the model's `space_dim` numeric, 2 when absent."""
        model = self.model.ptr
        i = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_NUMERIC, "space_dim")
        return 2 if i < 0 else int(model.numeric_data[model.numeric_adr[i]])

    def hand(self) -> np.ndarray:
        """The hand position (space_dim,)."""
        return self.named.data.site_xpos["hand", : self.space_dim()].copy()


TASKS = {"play": None, "bring": "dense", "bring_sparse": "sparse"}


class ToolUse(base.Task):
    """The paper's world as a dm_control task: servo targets in, item positions out.

    goal_space: a `GoalSpace` for the goal tasks (None: play); reward_type: "dense" or "sparse";
    fixed_goal: (dim,) the goal of every episode (None: drawn at each episode start);
    reward: `reward(physics) -> float` of the play task. `goal` holds the current episode's goal.
    """

    def __init__(
        self,
        scene: Scene,
        noise: float = 0.0,
        random: Any = None,
        reward: Callable[[Any], float] | None = None,
        goal_space: GoalSpace | None = None,
        reward_type: str = "dense",
        fixed_goal: Any = None,
    ) -> None:
        if reward_type not in ("dense", "sparse"):
            raise ValueError(f"reward_type must be 'dense' or 'sparse', got {reward_type!r}")
        if fixed_goal is not None and goal_space is None:
            raise ValueError("a fixed goal needs a goal task (task='bring' or 'bring_sparse')")
        super().__init__()
        self._world: ToolWorld | None = None
        self.reseed(random)
        self.scene = scene
        self.noise = float(noise)
        self.reward = reward
        self.goal_space = goal_space
        self.reward_type = reward_type
        self.fixed_goal = (
            None if goal_space is None or fixed_goal is None else goal_space.check(fixed_goal)
        )
        self.goal: np.ndarray | None = None
        self._rest = {s.name: np.array(s.end) for s in scene.sticks}
        self._rest |= {i.name: np.array(i.position) for i in scene.items}

    def reseed(self, random: Any) -> None:
        """Replace the task's random state (goals, animals, stick noise): a seed, a RandomState,
        or a numpy Generator used as is (a Gymnasium env's `np_random`). Setting `_random`
        directly (dm_control's convention, shimmy's `reset(seed=...)`) does the same."""
        if not isinstance(random, np.random.RandomState | np.random.Generator):
            random = np.random.RandomState(random)
        self._random = random

    def world(self, physics: Physics) -> ToolWorld:
        """The rules bound to this physics (built on first use), drawing the stick noise from
        the task's current random state."""
        model = physics.model.ptr
        if self._world is None or self._world.model is not model:
            self._world = ToolWorld(
                self.scene, model, physics.data.ptr, noise=self.noise, rng=self.random
            )
        self._world.rng = self.random
        return self._world

    def initialize_episode(self, physics: Physics) -> None:
        self.world(physics).reset()
        if self.goal_space is not None:
            self.goal = (
                self.goal_space.sample(self.random)
                if self.fixed_goal is None
                else self.fixed_goal.copy()
            )

    def action_spec(self, physics: Physics) -> specs.BoundedArray:
        joints = self.scene.arm.joints
        return specs.BoundedArray(
            shape=(len(joints) + 1,),
            dtype=np.float32,
            minimum=-1.0,
            maximum=1.0,
            name="\t".join(joints + ("gripper",)),
        )

    def observation_spec(self, physics: Physics) -> collections.OrderedDict:
        """Bounded float64 arrays, known before the first episode: every item's position and
        the goal (dim,) in [-bound, bound] (the scene's sensory bound), "gripper" (1,) in
        [-1, 1], "joints" (joints,) in [-bound, bound]."""
        bound, dim = self.scene.sensory_bound, self.scene.dim

        def box(name: str, n: int, limit: float = bound) -> specs.BoundedArray:
            return specs.BoundedArray((n,), np.float64, -limit, limit, name=name)

        spec = collections.OrderedDict((name, box(name, dim)) for name in self.scene.order)
        spec["gripper"] = box("gripper", 1, 1.0)
        spec["joints"] = box("joints", len(self.scene.arm.joints))
        if self.goal_space is not None:
            spec["goal"] = box("goal", dim)
        return spec

    def before_step(self, action: Any, physics: Physics) -> None:
        world = self.world(physics)
        dofs = len(self.scene.arm.joints) + 1  # checked before clipping: inf is refused too
        world.control(np.clip(finite_array(action, dofs, "action", (1,)), -1.0, 1.0))
        if len(world.animals):
            dim = self.scene.dim
            step = self.random.normal(0.0, self.scene.animal_step_std, (len(world.animals), dim))
            physics.data.mocap_pos[world.animals, :dim] += step
        if physics.legacy_step:  # mj_step2 would reuse constraints computed before a release
            mujoco.mj_step1(physics.model.ptr, physics.data.ptr)

    def after_step(self, physics: Physics) -> None:
        world = self.world(physics)
        world.apply_rules()
        world.kinematics()
        world.check("a control step")

    def position(self, physics: Physics, name: str) -> np.ndarray:
        """The current position (dim,) of one sensory item (a copy)."""
        world = self.world(physics)
        d, dim = physics.data.ptr, self.scene.dim
        if name == "hand":
            return d.site_xpos[world.hand, :dim].copy()
        for k, stick in enumerate(self.scene.sticks):
            if stick.name == name and world.grasped[k]:
                return d.site_xpos[world.stick_ends[k], :dim].copy()
        for k, item in enumerate(world.objects):
            if item.name == name and world.caught[k]:
                return d.xpos[world.object_bodies[k].body, :dim].copy()
        for k, animal in enumerate(self.scene.animals):
            if animal.name == name:
                return d.mocap_pos[world.animals[k], :dim].copy()
        return self._rest[name].copy()

    def get_observation(self, physics: Physics) -> collections.OrderedDict:
        """The observation of `observation_spec`, positions and joints clipped to the bound."""
        world, bound = self.world(physics), self.scene.sensory_bound
        obs = collections.OrderedDict(
            (name, self.position(physics, name)) for name in self.scene.order
        )
        obs["gripper"] = np.array([world.gripper], dtype=np.float64)
        obs["joints"] = physics.data.qpos[world.joint_qpos] / np.pi
        if self.goal is not None:
            obs["goal"] = self.goal.copy()
        for name in obs:
            np.clip(obs[name], -bound, bound, out=obs[name])
        return obs

    def distance(self, physics: Physics) -> float:
        """Distance (m) of the goal object to the goal (goal tasks)."""
        if self.goal_space is None:
            raise ValueError("the play task has no goal: no distance to it")
        return float(
            self.goal_space.distance(self.position(physics, self.goal_space.item), self.goal)
        )

    def get_reward(self, physics: Physics) -> float:
        if self.goal_space is None:
            return 0.0 if self.reward is None else float(self.reward(physics))
        d, space = self.distance(physics), self.goal_space
        if self.reward_type == "sparse":
            return float(d < space.threshold)
        return float(np.clip(1.0 - (d - space.threshold) / (2.0 * space.radius), 0.0, 1.0))


def load(
    noise: float = 0.0,
    seed: Any = None,
    scene: Scene | str = "tool_arm_2d",
    time_limit: float | None = None,
    reward: Callable[[Any], float] | None = None,
    *,
    task: str = "play",
    object: str = "magnetic1",
    goal: Any = None,
    distance_threshold: float = DEFAULT_THRESHOLD,
    physics: PhysicsSettings | None = None,
    **physics_keywords: Any,
) -> control.Environment:
    """A `dm_control.rl.control.Environment` of the tool-use world.

    noise: stick-angle std (units of pi); seed: of the task's random state; time_limit: episode
    length in simulated seconds (default: 50 control steps, one movement); task: "play",
    "bring" or "bring_sparse" (see the module docstring); reward: optional `reward(physics) ->
    float` of the play task; object: the item to bring; goal: (dim,) a fixed goal (default:
    one drawn per episode); distance_threshold: the success distance (m); physics: a
    `PhysicsSettings`, or its fields as keywords, as `make_env`'s (the servo targets are
    stepped as given: the episodes have no speed limit).
    """
    if task not in TASKS:
        raise ValueError(f"unknown task {task!r}; valid tasks: {', '.join(TASKS)}")
    if reward is not None and task != "play":
        raise ValueError(f"reward= is the play task's; the {task!r} task has its own reward")
    scene = load_scene(scene) if isinstance(scene, str) else scene
    goals = None if task == "play" else goal_space(scene, object, distance_threshold)
    settings = physics_settings(physics, **physics_keywords)
    if settings.speed_limit is not None:
        raise ValueError(
            f"the dm_control episodes step the servo targets as given: no "
            f"speed_limit (got {settings.speed_limit!r})"
        )
    model, _ = compile_models(scene, settings)
    physics = Physics.from_model(core.MjModel(model))
    tool_use = ToolUse(
        scene,
        noise=noise,
        random=seed,
        reward=reward,
        goal_space=goals,
        reward_type=TASKS[task] or "dense",
        fixed_goal=goal,
    )
    if time_limit is None:
        time_limit = N_STEPS * settings.control_duration * (1 - 1e-9)
    return control.Environment(
        physics, tool_use, time_limit=time_limit, n_sub_steps=settings.substeps, legacy_step=False
    )
