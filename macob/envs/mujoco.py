"""The MuJoCo environment: the paper's world simulated in MuJoCo physics (`make_env("mujoco")`).

One backend for planar and spatial scenes: `models/tool_arm_2d.xml` by default, and
`models/tool_arm_3d.xml` (a yaw and 3 pitch joints; `make_env("mujoco-3d")`, or
`make_env("mujoco", scene="tool_arm_3d")`). Positions are the scene's `dim` world coordinates
(x, y or x, y, z); the arm chain, its joint axes and the grasp alignment come from the model.
Per control step (one of the 50 DMP samples):

1. the hinge servos (position actuators) get the clipped DMP joint targets (units of pi -> rad);
   a held stick whose gripper changes state is released (`macob.envs.world`);
2. `substeps` physics steps of `timestep` each (`macob.envs.physics`; joint angles come out of
   the simulation);
3. `mj_kinematics`, then the paper's grasp and attach rules on the *simulated* hand
   (`ToolWorld.apply_rules`). Animals random-walk in x and y from `env.rng` (std 0.01 per
   step; on the table in 3-D); statics are fixed; there is no gravity; contacts are off but for
   the 3-D arm's links and finger boxes, which the scene's explicit pairs make collide with the
   table top.

A scene's `speed_limit` numeric (m/s; the 3-D and contact scenes) limits how fast the arm moves
where it may touch something (near the table; in the contact worlds, from a movement's first
grasp on): such a control step ramps the servo targets over as many physics steps as keep every
arm point under the limit (`macob.envs.physics.servo_steps`, `step_servo`); the other steps run
as above.

Sensory vectors are read from the simulation (sites and bodies after `mj_kinematics`) at the
scene's sample steps; an item that has not moved yet reports the scene's exact rest constants,
so unmoved items are bit-identical from call to call (and, in 2-D, equal to the reference
env's). Animals are the random walk itself (nothing in the physics depends on them).

Two models. A movement runs on the arm-only model (`compile_models`: tools, animals and statics
removed; they are decoupled from the arm while nothing is grasped, so the arm moves the same, to
rounding) until the simulated hand closes the gripper within tolerance of a stick's rest handle;
from that control step on, it runs on the tool model (`compile_tool_model`: the arm, the sticks
and the objects a stick can catch) with the rules, the arm's state handed over (from the start
if an object is within a stick's reach at rest). Each reset is one `mj_setState`. `execute`,
`execute_many` and `trajectory` take the same path for the same command and consume `env.rng`
in the same order (the animals' walk, then the stick noise step by step): their results are
bit-identical for the same seed.
"""

from __future__ import annotations

from dataclasses import asdict, replace

import mujoco
import numpy as np

from macob.dmp import DEFAULT_VARIANT, N_STEPS
from macob.envs.base import Environment, Trajectory
from macob.envs.physics import (
    DEFAULT_SOLIMP,
    DEFAULT_SUBSTEPS,
    DEFAULT_TIMESTEP,
    LEAD_STEPS,
    PhysicsSettings,
    SimulationError,
    TableClearance,
    chain_lengths,
    compile_models,
    compile_tool_model,
    hand_reach,
    scene_numeric,
    servo_steps,
    step_servo,
)
from macob.envs.render import RenderMixin
from macob.envs.world import ToolWorld
from macob.scene import Scene, load_scene

# near the table: a point's clearance <= NEAR_TABLE[0] * (how far the step can lower it)
# + NEAR_TABLE[1] m (the servo's joint path is close to straight, not exactly)
NEAR_TABLE = (1.25, 0.005)

__all__ = ["Mujoco3DEnv", "MujocoEnv", "PhysicsSettings", "SimulationError",
           "ToolWorld"]


def _hinge_dofs(model: mujoco.MjModel, joints: tuple[str, ...]) -> np.ndarray:
    """The dof addresses (n,) of the arm's joints, which must be hinges or slides."""
    ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in joints]
    kinds = (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE))
    if any(model.jnt_type[i] not in kinds for i in ids):
        raise ValueError(f"the arm's joints {joints} must be hinges or slides")
    return model.jnt_dofadr[ids].copy()


class MujocoEnv(RenderMixin, Environment):
    """`make_env("mujoco")`: the paper's world in MuJoCo physics, same interface as "reference".

    noise: stick-angle std (units of pi); seed: of `env.rng` (animals, noise); dmp: "A", "B" or
    "G"; scene: a shipped scene name ("tool_arm_2d", "tool_arm_3d"), an MJCF path or a `Scene`;
    physics settings: timestep (s), substeps (per control step), servo_kp, servo_kv, solref,
    solimp (see `macob.envs.physics` for the defaults and why).

    `model` / `data` / `world` are the whole scene's simulated model (what a dm_control episode
    of `macob.envs.control` steps); movements run on `arm_model` or `tool_model`, which move
    the arm and the tools the same, to rounding. `fast_movements` counts the movements that ran
    on `arm_model` alone (no grasp), for tests and benchmarks of that path.
    """

    name = "mujoco"
    default_scene = "tool_arm_2d"
    tools_touch = False   # (the rule-based worlds: a held stick passes through everything)

    def __init__(self, noise: float = 0.0, seed=None, dmp: str = DEFAULT_VARIANT,
                 scene: Scene | str | None = None, *, timestep: float = DEFAULT_TIMESTEP,
                 substeps: int = DEFAULT_SUBSTEPS, servo_kp: float | None = None,
                 servo_kv: float | None = None, solref: tuple[float, float] | None = None,
                 solimp: tuple[float, ...] = DEFAULT_SOLIMP, speed_limit: float | None = None):
        scene = self.default_scene if scene is None else scene
        scene = scene if isinstance(scene, Scene) else load_scene(scene)
        super().__init__(scene, noise=noise, seed=seed, dmp=dmp)
        self.physics = PhysicsSettings(timestep=timestep, substeps=substeps, servo_kp=servo_kp,
                                       servo_kv=servo_kv, solref=solref, solimp=solimp,
                                       speed_limit=speed_limit)
        self.model, self.arm_model = self._compile_models(scene)
        if speed_limit is None:   # (the scene's, if it declares one)
            self.physics = replace(self.physics,
                                   speed_limit=scene_numeric(self.model, "speed_limit"))
        self.physics_version = scene_numeric(self.model, "physics_version")
        self.data = mujoco.MjData(self.model)
        self.world = ToolWorld(scene, self.model, self.data, noise=self.noise, rng=self.rng)
        mujoco.mj_forward(self.model, self.data)   # the rest state, cameras and lights included
        self._tools = self._tool_world(scene)
        self.tool_model = self._tools.model
        self._arm = ToolWorld(self._arm_scene(scene), self.arm_model,
                              mujoco.MjData(self.arm_model))
        self.steps_per_movement = N_STEPS * self.physics.substeps
        self._dim = dim = scene.dim
        self._handles = np.array([s.handle for s in scene.sticks]).reshape(-1, dim)
        self._tol2 = np.array([s.tolerance for s in scene.sticks]) ** 2
        self._arm_dofs = _hinge_dofs(self.arm_model, scene.arm.joints)
        self._tool_dofs = _hinge_dofs(self.tool_model, scene.arm.joints)
        self._arm_first = self._tools.quiet   # (at rest: no object within a stick's reach)
        self._animal_start = np.array([a.position for a in scene.animals]).reshape(-1, dim)
        self._index = {sub.name: np.arange(sub.start, sub.start + dim * sub.n_samples)
                       .reshape(dim, -1) for sub in self.layout.subspaces}
        hand = self.layout["hand"]
        self._hand_index = self._index["hand"]
        self._gripper_index = np.arange(hand.start + dim * hand.n_samples, hand.stop)
        self._animal_index = np.array([self._index[a.name] for a in scene.animals])
        self._sample_step = np.zeros(N_STEPS, dtype=bool)
        self._sample_step[self._steps] = True
        rest = {s.name: s.end for s in scene.sticks} | {i.name: i.position for i in scene.items}
        self._rest_positions = rest
        self._rest = np.zeros(self.sensory_dim)
        for name, position in rest.items():
            self._rest[self._index[name]] = np.asarray(position)[:, None]
        self._rest_handles = {s.name: s.handle for s in scene.sticks}
        self.fast_movements = 0
        # the speed limit binds where the arm may touch something: near the table (the planes
        # of its explicit pairs: the 3-D scenes' table top) and, in the contact worlds, from
        # the first grasp on; per joint, a bound on the distance to the farthest point it moves
        self._table = {w: TableClearance(w.model, scene.arm.joints)
                       for w in (self._arm, self._tools, self.world)}
        chain = chain_lengths(self.model, scene.arm.joints)
        reach = hand_reach(self.model, self.data, self.world.hand)
        self._radii = chain + reach
        self._radii_held = chain + max([s.length for s in scene.sticks] + [reach])

    def reset_rng(self, seed=None) -> None:
        super().reset_rng(seed)
        self.world.rng = self._tools.rng = self.rng   # the worlds draw the stick noise from it

    def _compile_models(self, scene: Scene) -> tuple[mujoco.MjModel, mujoco.MjModel]:
        """The whole scene's simulated model and its arm-only copy (`compile_models`; the
        contact worlds override it)."""
        return compile_models(scene, self.physics)

    def _tool_world(self, scene: Scene) -> ToolWorld:
        """The world a movement that grasps runs on: the tool model (`compile_tool_model`) with
        its own data (the contact worlds override it: they run those on the whole model)."""
        model = compile_tool_model(scene, self.physics)
        return ToolWorld(self._tool_scene(scene), model, mujoco.MjData(model), noise=self.noise,
                         rng=self.rng)

    @staticmethod
    def _arm_scene(scene: Scene) -> Scene:
        """The scene without tools, animals and statics (for the arm-only model)."""
        return replace(scene, sticks=(), items=())

    @staticmethod
    def _tool_scene(scene: Scene) -> Scene:
        """The scene's sticks and the objects a stick can catch (for the tool model)."""
        return replace(scene, items=tuple(o for o in scene.objects if o.tolerance > 0))

    def config(self) -> dict:
        physics = asdict(self.physics)
        physics["solref"] = list(self.physics.solref_resolved)
        physics["solimp"] = list(self.physics.solimp)
        servo = self.world.servo
        physics["servo_kp"] = self.model.actuator_gainprm[servo, 0].tolist()
        physics["servo_kv"] = (-self.model.actuator_biasprm[servo, 2]).tolist()
        if self.physics.speed_limit is None:
            del physics["speed_limit"]   # (the rule-based 2-D world's records stay as they were)
        version = {} if self.physics_version is None else \
            {"physics_version": int(self.physics_version)}
        return super().config() | version | {"physics": physics}

    # -- speed-limited control steps --------------------------------------------------------
    def _limited(self, world: ToolWorld, target: np.ndarray, held: bool) -> bool:
        """Whether the coming control step of `world` (DMP target (n_joints + 1,), units of pi)
        runs under the speed limit: in a contact world once a stick has been grasped; near the
        table when a colliding point of the arm is within NEAR_TABLE of the table top, given
        how far the move to the target can lower it (positions made current here). A held
        stick's reach is not the table's concern: the rule-based sticks pass through it."""
        if self.physics.speed_limit is None:
            return False
        if self.tools_touch and world.grasped.any():
            return True
        table = self._table[world]
        if not table.has_table:
            return False
        d = world.data
        mujoco.mj_kinematics(world.model, d)
        return table.near(d, np.pi * target[:-1] - d.qpos[world.joint_qpos], *NEAR_TABLE)

    def _servo_plan(self, targets: np.ndarray, t: int, held: bool) -> tuple:
        """(start, goal (n_joints,) rad, physics steps) of control step t under the speed
        limit: the ramp from the previous step's DMP target (the rest pose's at t = 0) to this
        one's; `held`: a stick is held (it reaches farther than the hand)."""
        start = np.pi * targets[t - 1, :-1] if t else np.zeros(targets.shape[1] - 1)
        goal = np.pi * targets[t, :-1]
        steps = servo_steps(goal - start, self._radii_held if held else self._radii,
                            self.physics)
        return start, goal, int(steps)

    def _step_limited(self, world: ToolWorld, plan: tuple, held: bool, first: int = 0,
                      last: int | None = None):
        """Physics steps [first, last) of a speed-limited control step of `world` (`plan` from
        `_servo_plan`)."""
        step_servo(world.model, world.data, world.servo, world.joint_qpos, plan,
                   self._radii_held if held else self._radii,
                   LEAD_STEPS * self.physics.speed_limit * self.physics.timestep, first, last)

    # -- one movement -----------------------------------------------------------------------
    def _run_arm(self, targets: np.ndarray, keep: list, hand: np.ndarray, joints: np.ndarray):
        """Run the movement on the arm-only model, writing the hand and joints (rad) of the
        steps marked in `keep` into `hand` and `joints`, until the simulated hand closes the
        gripper within tolerance of a stick's rest handle. Returns (t, j, state): that step
        (N_STEPS if none), the rows written and (qpos, qvel, qacc_warmstart, time) just before
        its physics steps."""
        world = self._arm
        m, d = world.model, world.data
        world.rewind()
        ctrl = np.zeros((N_STEPS, m.nu))
        ctrl[:, world.servo] = np.pi * targets[:, :-1]
        is_open = targets[:, -1] >= 0.0
        ctrl[:, world.fingers] = np.where(is_open[:, None], world.finger_open,
                                          world.finger_closed)   # (none if frozen)
        closing = np.zeros(N_STEPS, dtype=bool)
        closing[1:] = is_open[:-1] & ~is_open[1:]
        closing = closing.tolist()
        dim, site, k, j = self._dim, world.hand, self.physics.substeps, 0
        step, kinematics = mujoco.mj_step, mujoco.mj_kinematics
        position = d.site_xpos[site, :dim]   # (a view, up to date after kinematics)
        qpos, joint_qpos = d.qpos, world.joint_qpos
        speed_limit = self.physics.speed_limit is not None
        for t in range(N_STEPS):
            d.ctrl = ctrl[t]
            if closing[t]:
                state = (qpos.copy(), d.qvel.copy(), d.qacc_warmstart.copy(), d.time)
            if speed_limit and self._limited(world, targets[t], held=False):
                self._step_limited(world, self._servo_plan(targets, t, held=False), held=False)
            else:
                step(m, d, k)
            if closing[t]:
                kinematics(m, d)
                if (((position - self._handles) ** 2).sum(axis=1) < self._tol2).any():
                    world.check("a movement")
                    return t, j, state
            elif keep[t]:
                kinematics(m, d)
            if keep[t]:
                hand[j] = position
                joints[j] = qpos[joint_qpos]
                j += 1
        world.check("a movement")
        return N_STEPS, j, None

    def _hand_over(self, targets: np.ndarray, t: int, state):
        """Put the tool world at control step t, the arm in the arm-only world's `state` (the
        tools at rest: nothing has moved them yet)."""
        world = self._tools
        d = world.data
        world.control(targets[t - 1])   # (the gripper state before step t)
        qpos, qvel, warmstart, time = state
        d.qpos[world.joint_qpos] = qpos[self._arm.joint_qpos]
        d.qvel[self._tool_dofs] = qvel[self._arm_dofs]
        d.qacc_warmstart[self._tool_dofs] = warmstart[self._arm_dofs]
        d.time = time

    def _run(self, targets: np.ndarray, record: bool = False):
        """One movement: the hand (n, dim), {moved item: track (n, dim)}, the stick handles
        {name: (n, dim)} (None: all at rest) and the joints (n, n_joints), at the samples (or
        every step with `record`). It runs on the arm-only model until the simulated hand
        closes the gripper near a stick's handle, then on with `_run_tools`."""
        keep = np.ones(N_STEPS, dtype=bool) if record else self._sample_step
        keep = keep.tolist()
        n = sum(keep)
        hand = np.empty((n, self._dim))
        joints = np.empty((n, len(self.scene.arm.joints)))
        start, j, state = 0, 0, None
        if self._arm_first:
            start, j, state = self._run_arm(targets, keep, hand, joints)
            if start == N_STEPS:
                self.fast_movements += 1
                return hand, {}, None, joints / np.pi
        return self._run_tools(targets, keep, hand, joints, start, j, state)

    def _run_tools(self, targets: np.ndarray, keep: list, hand: np.ndarray,
                   joints: np.ndarray, start: int, j: int, state):
        """The rest of a movement that may grasp, from control step `start` on, on the tool
        model with the rules (the arm handed over in `state` from `_run_arm`, which wrote rows
        [0, j) of `hand` and `joints`): returns what `_run` does. The hook the contact worlds
        override."""
        n, dim = len(hand), self._dim
        world = self._tools
        world.reset()
        if start:
            self._hand_over(targets, start, state)
        m, d = world.model, world.data
        k = self.physics.substeps
        speed_limit = self.physics.speed_limit is not None
        ends = {s.name: np.empty((n, dim)) for s in self.scene.sticks}
        handles = {s.name: np.empty((n, dim)) for s in self.scene.sticks}
        objects = {o.name: np.empty((n, dim)) for o in world.objects}
        moved_at = {}   # item -> first recorded row where it has moved
        for t in range(start, N_STEPS):
            world.control(targets[t])
            held = bool(world.held.any())
            if speed_limit and self._limited(world, targets[t], held):
                self._step_limited(world, self._servo_plan(targets, t, held), held)
            else:
                mujoco.mj_step(m, d, k)
            world.apply_rules()
            if keep[t]:
                world.kinematics()
                hand[j] = d.site_xpos[world.hand, :dim]
                joints[j] = d.qpos[world.joint_qpos]
                for s, stick in enumerate(self.scene.sticks):
                    if world.grasped[s]:
                        moved_at.setdefault(stick.name, j)
                        ends[stick.name][j] = d.site_xpos[world.stick_ends[s], :dim]
                        handles[stick.name][j] = d.site_xpos[world.stick_handles[s], :dim]
                for o, item in enumerate(world.objects):
                    if world.caught[o]:
                        moved_at.setdefault(item.name, j)
                        objects[item.name][j] = d.xpos[world.object_bodies[o].body, :dim]
                j += 1
        world.check("a movement")
        moved = {}
        for name, track in (ends | objects).items():
            if name in moved_at:
                track[:moved_at[name]] = self._rest_positions[name]
                moved[name] = track
        for name, track in handles.items():
            if name in moved_at:
                track[:moved_at[name]] = self._rest_handles[name]
            else:
                track[:] = self._rest_handles[name]
        return hand, moved, handles, joints / np.pi

    def _walk(self) -> np.ndarray:
        """The animals' random walks over one movement, (T, n_animals, dim): steps of
        N(0, std^2) in x and y (on the table in 3-D, where z stays at the start)."""
        steps = self.rng.normal(0.0, self.scene.animal_step_std,
                                (N_STEPS, len(self._animal_start), 2))
        if self._dim > 2:
            steps = np.concatenate([steps, np.zeros(steps.shape[:2] + (self._dim - 2,))],
                                   axis=-1)
        return self._animal_start + np.cumsum(steps, axis=0)

    def _movement(self, targets: np.ndarray) -> np.ndarray:
        walk = self._walk()
        hand, moved, _, _ = self._run(targets)
        s = self._rest.copy()
        for name, track in moved.items():
            s[self._index[name]] = track.T
        s[self._hand_index] = hand.T
        s[self._gripper_index] = np.where(targets[self._steps, -1] >= 0.0, 1.0, -1.0)
        s[self._animal_index] = walk[self._steps].transpose(1, 2, 0)
        return np.clip(s, -self.layout.bound, self.layout.bound, out=s)

    def _execute(self, motor: np.ndarray) -> np.ndarray:
        # one command at a time, DMP rollout included: bit-identical to repeated `execute`,
        # random stream included (a batched rollout can differ in the last bit)
        s = np.empty((len(motor), self.sensory_dim))
        for i in range(len(motor)):
            targets = self.targets(motor[i:i + 1])
            try:
                s[i] = self._movement(targets[0])
            except SimulationError as error:
                raise SimulationError(f"{error} Motor command: {motor[i].tolist()}") from None
        return s

    def _trajectory(self, m: np.ndarray) -> Trajectory:
        targets = self.targets(m[None])[0]
        walk = self._walk()
        try:
            hand, moved, handles, joints = self._run(targets, record=True)
        except SimulationError as error:
            raise SimulationError(f"{error} Motor command: {m.tolist()}") from None
        if handles is None:
            handles = {name: np.broadcast_to(h, (N_STEPS, self._dim))
                       for name, h in self._rest_handles.items()}
        positions = {name: np.broadcast_to(pos, (N_STEPS, self._dim))
                     for name, pos in self._rest_positions.items()}
        positions |= moved | {"hand": hand}
        positions |= {a.name: walk[:, k] for k, a in enumerate(self.scene.animals)}
        positions = {name: positions[name] for name in self.layout.names}
        gripper = np.where(targets[:, -1] >= 0.0, 1.0, -1.0)
        sensory = self.sample({k: v[None] for k, v in positions.items()}, gripper[None])[0]
        return Trajectory(joints=joints, gripper=gripper, positions=positions, handles=handles,
                          sensory=sensory)


class Mujoco3DEnv(MujocoEnv):
    """`make_env("mujoco-3d")`: the MuJoCo backend on the spatial scene `tool_arm_3d` (a yaw
    and 3 pitch joints: 15 motor parameters; hand 12-D, every other item 9-D).

    The same class as "mujoco" with another default scene, so that trial records name the
    backend that made them; `make_env("mujoco", scene="tool_arm_3d")` is the same world.
    A `scene` must be spatial (space_dim 3).
    """

    name = "mujoco-3d"
    default_scene = "tool_arm_3d"

    def __init__(self, noise: float = 0.0, seed=None, dmp: str = DEFAULT_VARIANT,
                 scene: Scene | str | None = None, **physics):
        scene = self.default_scene if scene is None else scene
        scene = scene if isinstance(scene, Scene) else load_scene(scene)
        if scene.dim != 3:
            raise ValueError(f"the mujoco-3d environment needs a spatial scene (space_dim 3); "
                             f"{scene.path.name} is {scene.dim}-D: use make_env('mujoco', "
                             f"scene=...)")
        super().__init__(noise=noise, seed=seed, dmp=dmp, scene=scene, **physics)
