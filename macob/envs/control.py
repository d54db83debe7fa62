"""A dm_control environment of the tool-use world, for RL code and `dm_control.viewer`.

One environment step is one control step of `macob.envs.mujoco` (`substeps` physics steps):

    action       (joints + 1,) in [-1, 1]: the joints' servo targets (units of pi, relative to
                 the parent link, like the DMP outputs) and the gripper command (>= 0 open,
                 < 0 closed); 4 numbers in the 2-D scene, 5 in the 3-D one
    observation  {item: (dim,) position} for the hand, the stick ends, the objects, the animals
                 and the statics (the sensory layout's names; dim is the scene's space_dim, 2 or
                 3), plus "gripper" (1,): the gripper state (+1 open, -1 closed, 0 before the
                 first step)
    reward       `reward(physics) -> float` when given, else 0 (the paper's world has none)

The grasp, release and attach rules are the MuJoCo env's (`ToolWorld`), applied to the simulated
hand after every step; animals random-walk (std 0.01 per step) from the task's random state.
An episode lasts 50 steps by default (one movement), or `time_limit` seconds.

    from macob.envs.control import load
    env = load(seed=0)                        # or load(scene="tool_arm_3d")
    timestep = env.reset()
    timestep = env.step([0.1, -0.2, 0.3, -1.0])
    from dm_control import viewer; viewer.launch(env)   # with a display
"""

from __future__ import annotations

import collections

import mujoco
import numpy as np

from macob.envs import render  # noqa: F401  (sets MUJOCO_GL before dm_control picks a backend)

# isort: split
from dm_control import mujoco as dm_mujoco
from dm_control.mujoco.wrapper import core
from dm_control.rl import control
from dm_control.suite import base
from dm_env import specs

from macob.dmp import N_STEPS
from macob.envs.mujoco import (
    DEFAULT_SOLIMP,
    DEFAULT_SUBSTEPS,
    DEFAULT_TIMESTEP,
    PhysicsSettings,
    ToolWorld,
    compile_models,
)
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
        return self.named.data.site_xpos["hand", :self.space_dim()].copy()


class ToolUse(base.Task):
    """The paper's world as a dm_control task: servo targets in, item positions out."""

    def __init__(self, scene: Scene, noise: float = 0.0, random=None, reward=None):
        super().__init__(random=random)
        self.scene = scene
        self.noise = float(noise)
        self.reward = reward
        self._world: ToolWorld | None = None
        self._rest = {s.name: np.array(s.end) for s in scene.sticks}
        self._rest |= {i.name: np.array(i.position) for i in scene.items}

    def world(self, physics) -> ToolWorld:
        """The rules bound to this physics (built on first use)."""
        model = physics.model.ptr
        if self._world is None or self._world.model is not model:
            self._world = ToolWorld(self.scene, model, physics.data.ptr, noise=self.noise,
                                    rng=self.random)
        return self._world

    def initialize_episode(self, physics):
        self.world(physics).reset()

    def action_spec(self, physics):
        joints = self.scene.arm.joints
        return specs.BoundedArray(shape=(len(joints) + 1,), dtype=np.float64, minimum=-1.0,
                                  maximum=1.0, name="\t".join(joints + ("gripper",)))

    def before_step(self, action, physics):
        world = self.world(physics)
        action = np.clip(np.asarray(action, dtype=float), -1.0, 1.0)
        if action.shape != (len(self.scene.arm.joints) + 1,) or not np.isfinite(action).all():
            raise ValueError(f"action must be {len(self.scene.arm.joints) + 1} finite numbers in "
                             f"[-1, 1], got {action!r}")
        world.control(action)
        if len(world.animals):
            dim = self.scene.dim
            step = self.random.normal(0.0, self.scene.animal_step_std, (len(world.animals), dim))
            physics.data.mocap_pos[world.animals, :dim] += step
        if physics.legacy_step:   # mj_step2 would reuse constraints computed before a release
            mujoco.mj_step1(physics.model.ptr, physics.data.ptr)

    def after_step(self, physics):
        world = self.world(physics)
        world.apply_rules()
        world.kinematics()
        world.check("a control step")

    def get_observation(self, physics):
        world = self.world(physics)
        d, dim = physics.data.ptr, self.scene.dim
        moved = {s.name: world.grasped[k] for k, s in enumerate(self.scene.sticks)}
        moved |= {o.name: world.caught[k] for k, o in enumerate(world.objects)}
        ends = {s.name: d.site_xpos[world.stick_ends[k], :dim] for k, s in
                enumerate(self.scene.sticks)}
        bodies = {o.name: d.xpos[world.object_bodies[k].body, :dim] for k, o in
                  enumerate(world.objects)}
        animals = {a.name: d.mocap_pos[world.animals[k], :dim] for k, a in
                   enumerate(self.scene.animals)}
        obs = collections.OrderedDict()
        for name in self.scene.order:
            if name == "hand":
                obs[name] = d.site_xpos[world.hand, :dim].copy()
            elif name in animals:
                obs[name] = animals[name].copy()
            elif moved.get(name):
                obs[name] = (ends | bodies)[name].copy()
            else:
                obs[name] = self._rest[name].copy()
        obs["gripper"] = np.array([world.gripper])
        return obs

    def get_reward(self, physics):
        return 0.0 if self.reward is None else float(self.reward(physics))


def load(noise: float = 0.0, seed=None, scene: Scene | str = "tool_arm_2d",
         time_limit: float | None = None, reward=None, *, timestep: float = DEFAULT_TIMESTEP,
         substeps: int = DEFAULT_SUBSTEPS, servo_kp: float | None = None,
         servo_kv: float | None = None, solref=None, solimp=DEFAULT_SOLIMP
         ) -> control.Environment:
    """A `dm_control.rl.control.Environment` of the tool-use world.

    noise: stick-angle std (units of pi); seed: of the task's random state; time_limit: episode
    length in simulated seconds (default: 50 control steps, one movement); reward: optional
    `reward(physics) -> float`; the physics settings are `MujocoEnv`'s.
    """
    scene = load_scene(scene) if isinstance(scene, str) else scene
    settings = PhysicsSettings(timestep=timestep, substeps=substeps, servo_kp=servo_kp,
                               servo_kv=servo_kv, solref=solref, solimp=solimp)
    model, _ = compile_models(scene, settings)
    physics = Physics.from_model(core.MjModel(model))
    task = ToolUse(scene, noise=noise, random=seed, reward=reward)
    if time_limit is None:
        time_limit = N_STEPS * settings.control_duration * (1 - 1e-9)
    return control.Environment(physics, task, time_limit=time_limit,
                               n_sub_steps=settings.substeps, legacy_step=False)
