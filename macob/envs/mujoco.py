"""The MuJoCo environment: the paper's world simulated in MuJoCo physics (`make_env("mujoco")`).

One backend for planar and spatial scenes: `models/tool_arm_2d.xml` by default, and
`models/tool_arm_3d.xml` (a yaw and 3 pitch joints; `make_env("mujoco-3d")`, or
`make_env("mujoco", scene="tool_arm_3d")`). Positions are the scene's `dim` world coordinates
(x, y or x, y, z); the arm chain, its joint axes and the grasp alignment come from the model.
Per control step (one of the 50 DMP samples):

1. the hinge servos (position actuators) get the clipped DMP joint targets (units of pi -> rad)
   and the two fingers are driven open (command >= 0) or closed; a held stick whose gripper
   changes state is released first (weld off, velocity zeroed): it keeps its previous pose;
2. `substeps` physics steps of `timestep` each (joint angles come out of the simulation);
3. `mj_kinematics`, then the paper's rules on the *simulated* hand, in the reference order
   (arm -> stick 1 -> stick 2 -> objects): a free stick is grasped when the gripper goes open ->
   closed (change == +1) with the hand strictly within tolerance of its handle (Euclidean
   distance over the scene's coordinates); it is then placed at the pose the rule dictates,
   from the full pose of the last link: handle at the hand, oriented as the grasp weld's
   relpose in the last link's frame (the stick along the last segment), turned by
   noise * pi * N(0, 1) rad about the last arm joint's axis when the noise is on (in 2-D that
   is the paper's angle noise; in 3-D the last pitch axis, so the stick turns in the arm's
   plane); it is given the hand's velocity and welded to the last link (`mjData.eq_active`).
   Under stick-angle noise a held stick (and what it carries) is re-placed at every held
   step, the weld's relative pose following. An object of tolerance > 0 is caught when the end
   of the stick of its kind comes strictly within tolerance: placed at the end and connected
   to it until the reset, even after the stick is dropped. Animals are mocap bodies
   random-walking in x and y from `env.rng` (std 0.01 per step; on the table in 3-D); statics
   are fixed; contacts are off; there is no gravity.

Sensory vectors are read from the simulation (sites and bodies after `mj_kinematics`) at the
scene's sample steps; an item that has not moved yet reports the scene's exact rest constants,
so unmoved items are bit-identical from call to call (and, in 2-D, equal to the reference
env's).

Speed. Before a movement, the hand is predicted from the DMP targets by the model's forward
kinematics (`mj_kinematics` of the arm-only model at the closing steps); when it
never closes the gripper within tolerance + `GRASP_MARGIN` of a stick's rest handle, no tool can
move, and the movement runs on an arm-only copy of the model (tools, animals and statics
removed: they are decoupled from the arm while nothing is grasped, so the arm moves the same,
to rounding: <= 1e-15). The simulated hand is still checked at every closing step; if it does
come within tolerance the movement is re-run on the full model. Each reset is one
`mj_setState`. `execute`, `execute_many` and `trajectory` take the same path for the same
command and consume `env.rng` in the same order (the animals' walk, then the stick noise step
by step): their results are bit-identical for the same seed.

Physics defaults (measured on the 2-core CPU machines with MuJoCo 4.0.1; figures in
`benchmarks/bench_mujoco.py`):
    integrator `discrete` (MuJoCo >= 4.0): the servo gains (h K, h^2 K) and the constraint rows
               are implicit in one solve, so a stiff servo and a near-rigid weld agree. Under
               `implicitfast` the constraint forces are computed in the metric M while the servo
               damping integrates in M + h D: with a servo fast enough for the DMP's targets
               (h kv >> armature) a freshly switched weld blows up within one substep; with the
               500 rad/s servo that stays stable it needs 20 substeps (3 ms / movement) for
               errors ~1e-3.
    timestep   2 ms.
    substeps   5 per control step: a control step lasts 10 ms of simulated time (a movement
               0.5 s; the DMP's own clock would say 2 s). The joints end every control step
               within ~1e-7 rad of the targets (the DMP's targets jump by up to pi per step);
               with 4 substeps the sensory vectors are off by up to ~1e-4, with 3 by ~1e-3.
    servo_kp   400 * armature / timestep^2 (1e8 N m / rad for the scene's armature 1 kg m^2),
    servo_kv   40 * armature / timestep (2e4 N m s / rad, critical damping of kp): with the
               implicit gains one substep shrinks the tracking error about tenfold.
    solref     (timestep / 40, 1): the discrete integrator takes any time constant for equality
               rows (timeconst -> 0 is the rigid limit); h / 40 keeps held sticks and carried
               objects within ~1e-7 of the rule's pose (h / 10: ~1e-5; 2 h: ~1e-3 and wrong
               outcomes, the soft weld lagging the hand across the 0.25 attach threshold).
    solimp     (0.99, 0.999, 0.001, 0.5, 2): near-rigid constraints.
A blow-up (a MuJoCo warning, a non-finite state) raises `SimulationError`; it is never returned.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace

import mujoco
import numpy as np

from macob.dmp import N_STEPS
from macob.envs.base import Environment, Trajectory
from macob.envs.render import RenderMixin
from macob.scene import Scene, load_scene

DEFAULT_TIMESTEP = 0.002
DEFAULT_SUBSTEPS = 5
SERVO_KP_STEPS = 400.0  # kp = SERVO_KP_STEPS * armature / timestep^2
SERVO_KV_STEPS = 40.0   # kv = SERVO_KV_STEPS * armature / timestep
SOLREF_STEPS = 40.0     # solref timeconst = timestep / SOLREF_STEPS
DEFAULT_SOLIMP = (0.99, 0.999, 0.001, 0.5, 2.0)
GRASP_MARGIN = 0.02     # m: the kinematic prediction's margin over the grasp tolerance
STATE = mujoco.mjtState.mjSTATE_INTEGRATION
WARNINGS = tuple(w for w in mujoco.mjtWarning.__members__ if w != "mjNWARNING")


class SimulationError(ValueError):
    """The simulation blew up (MuJoCo warning or non-finite state): no result is returned."""


@dataclass(frozen=True)
class PhysicsSettings:
    """The physics of the MuJoCo backend; `None` fields are derived (see the module docstring).

    timestep: s; substeps: physics steps per control step; servo_kp: N m / rad and servo_kv:
    N m s / rad of the arm's position servos; solref: (timeconst s, dampratio) and solimp:
    MuJoCo's 5 impedance numbers, of the grasp welds and attach constraints.
    """

    timestep: float = DEFAULT_TIMESTEP
    substeps: int = DEFAULT_SUBSTEPS
    servo_kp: float | None = None
    servo_kv: float | None = None
    solref: tuple[float, float] | None = None
    solimp: tuple[float, ...] = DEFAULT_SOLIMP

    def __post_init__(self):
        if not (np.isfinite(self.timestep) and self.timestep > 0):
            raise ValueError(f"timestep must be a positive number of seconds, got "
                             f"{self.timestep!r}")
        if int(self.substeps) != self.substeps or self.substeps < 1:
            raise ValueError(f"substeps must be an integer >= 1, got {self.substeps!r}")
        for name in ("servo_kp", "servo_kv"):
            value = getattr(self, name)
            if value is not None and not (np.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive number, got {value!r}")
        if self.solref is not None and (len(self.solref) != 2 or
                                        not np.all(np.isfinite(self.solref))):
            raise ValueError(f"solref must be (timeconst, dampratio), got {self.solref!r}")
        if len(self.solimp) != 5 or not np.all(np.isfinite(self.solimp)):
            raise ValueError(f"solimp must hold 5 numbers, got {self.solimp!r}")
        object.__setattr__(self, "substeps", int(self.substeps))
        object.__setattr__(self, "solimp", tuple(float(v) for v in self.solimp))
        if self.solref is not None:
            object.__setattr__(self, "solref", tuple(float(v) for v in self.solref))

    def gains(self, armature: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Servo kp and kv per arm joint, (n_joints,) each."""
        h = self.timestep
        kp = SERVO_KP_STEPS * armature / h ** 2 if self.servo_kp is None else \
            np.full_like(armature, self.servo_kp)
        kv = SERVO_KV_STEPS * armature / h if self.servo_kv is None else \
            np.full_like(armature, self.servo_kv)
        return kp, kv

    @property
    def solref_resolved(self) -> tuple[float, float]:
        return (self.timestep / SOLREF_STEPS, 1.0) if self.solref is None else self.solref

    @property
    def control_duration(self) -> float:
        """Simulated seconds per control step."""
        return self.timestep * self.substeps


def _name2id(model, kind, name: str) -> int:
    i = mujoco.mj_name2id(model, kind, name)
    if i < 0:
        raise ValueError(f"the MuJoCo model has no {kind.name[6:].lower()} named {name!r}")
    return i


def _arm_actuators(model, joints: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray]:
    """Actuator ids of the arm's servos (in joint order) and of the gripper's fingers."""
    joint_ids = [_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in joints]
    servo, fingers = [], []
    for joint in joint_ids:
        found = [a for a in range(model.nu) if model.actuator_trnid[a, 0] == joint and
                 model.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT]
        if len(found) != 1:
            raise ValueError(f"joint {model.joint(joint).name!r} needs exactly one actuator")
        servo.append(found[0])
    fingers = [a for a in range(model.nu) if a not in servo]
    return np.array(servo), np.array(fingers, dtype=int)


def apply_physics(model: mujoco.MjModel, joints: tuple[str, ...], physics: PhysicsSettings):
    """Write the physics settings into a compiled model (integrator, timestep, servo gains,
    solref / solimp)."""
    if not hasattr(mujoco.mjtIntegrator, "mjINT_DISCRETE"):
        raise RuntimeError(f"the MuJoCo backend needs MuJoCo >= 4.0 (the discrete integrator); "
                           f"this is {mujoco.__version__}: pip install -U mujoco")
    model.opt.integrator = mujoco.mjtIntegrator.mjINT_DISCRETE
    model.opt.timestep = physics.timestep
    servo, _ = _arm_actuators(model, joints)
    dofs = [model.jnt_dofadr[_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j)] for j in joints]
    kp, kv = physics.gains(model.dof_armature[dofs].copy())
    model.actuator_gainprm[servo, 0] = kp
    model.actuator_biasprm[servo, 1] = -kp
    model.actuator_biasprm[servo, 2] = -kv
    if model.neq:
        model.eq_solref[:] = physics.solref_resolved
        model.eq_solimp[:] = physics.solimp


def compile_models(scene: Scene, physics: PhysicsSettings):
    """The full model of a scene and its arm-only copy (tools, animals, statics and the world
    body's scenery removed)."""
    full = mujoco.MjModel.from_xml_path(str(scene.path))
    spec = mujoco.MjSpec.from_file(str(scene.path))
    root = full.body_rootid[full.jnt_bodyid[_name2id(full, mujoco.mjtObj.mjOBJ_JOINT,
                                                      scene.arm.joints[0])]]
    arm_bodies = {full.body(b).name for b in range(full.nbody) if full.body_rootid[b] == root}
    arm_bodies.add(full.body(0).name)
    for element in list(spec.equalities) + list(spec.worldbody.geoms):
        spec.delete(element)   # (equalities first: they refer to the bodies)
    for body in list(spec.bodies):
        if body.name and body.name not in arm_bodies:
            spec.delete(body)
    arm = spec.compile()
    for model in (full, arm):
        apply_physics(model, scene.arm.joints, physics)
    return full, arm


def _quat_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    out = np.empty(4)
    mujoco.mju_mulQuat(out, a, b)
    return out


def _quat_conjugate(q: np.ndarray) -> np.ndarray:
    return np.array([q[0], -q[1], -q[2], -q[3]])


def _quat_matrix(q: np.ndarray) -> np.ndarray:
    out = np.empty(9)
    mujoco.mju_quat2Mat(out, q)
    return out.reshape(3, 3)


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b of two (3,) vectors (np.cross costs ~10 us per call)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


def _axis_turn(axis: np.ndarray, angle: float) -> np.ndarray:
    """The quaternion of a turn by `angle` (rad) about a unit `axis` (3,)."""
    out = np.empty(4)
    mujoco.mju_axisAngle2Quat(out, axis, angle)
    return out


def _turn_between(a: np.ndarray, b: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """The shortest turn taking unit vector a (3,) onto unit vector b; for b = -a, half a turn
    about `normal` (a unit vector perpendicular to a)."""
    axis = _cross(a, b)
    sine = np.linalg.norm(axis)
    if sine < 1e-12:
        return np.array([1.0, 0.0, 0.0, 0.0]) if a @ b > 0 else _axis_turn(normal, np.pi)
    return _axis_turn(axis / sine, float(np.arctan2(sine, a @ b)))


def _padded(vector, dim: int) -> np.ndarray:
    """A (dim,) world vector as (3,), zero beyond dim."""
    out = np.zeros(3)
    out[:dim] = vector
    return out


@dataclass
class _Body:
    """A body of the world that moves through one slide per world coordinate (x, y[, z]) and,
    for a stick, turns through a hinge (2-D: about z) or a ball joint (3-D).

    The slides come first in the body, so their axes do not turn with it; the body hangs from
    the world body, so its world orientation is its rest orientation times the joint's turn.
    """

    body: int
    qpos: np.ndarray       # slide qpos addresses, (dim,)
    qvel: np.ndarray       # slide dof addresses, (dim,)
    rest: np.ndarray       # (dim,) rest position of the body origin
    rest_quat: np.ndarray  # (4,) rest orientation in the world
    inverse: np.ndarray    # (dim, dim): world displacement -> slide values
    turn: str | None       # None, "hinge" or "ball"
    turn_qpos: int = -1
    turn_qvel: int = -1
    axis: np.ndarray | None = None   # (3,) world axis of the hinge

    @classmethod
    def of(cls, model, data, name: str, dim: int) -> _Body:
        body = _name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
        joints = list(range(model.body_jntadr[body],
                            model.body_jntadr[body] + model.body_jntnum[body]))
        kinds = mujoco.mjtJoint
        slides = [j for j in joints if model.jnt_type[j] == kinds.mjJNT_SLIDE]
        turns = [j for j in joints if model.jnt_type[j] == kinds.mjJNT_HINGE
                 or model.jnt_type[j] == kinds.mjJNT_BALL]
        if (len(slides) != dim or len(turns) > 1 or len(slides) + len(turns) != len(joints)
                or (turns and turns[0] < max(slides)) or model.body_parentid[body] != 0):
            names = [model.joint(j).name for j in joints]
            raise ValueError(f"body {name!r} must hang from the world body and move through "
                             f"{dim} slide joints, then at most one hinge or ball joint; it has "
                             f"{len(slides)} slides and the joints {names}")
        turn = None
        if turns:
            turn = "hinge" if model.jnt_type[turns[0]] == kinds.mjJNT_HINGE else "ball"
        return cls(body=body,
                   qpos=np.array([model.jnt_qposadr[j] for j in slides]),
                   qvel=np.array([model.jnt_dofadr[j] for j in slides]),
                   rest=data.xpos[body, :dim].copy(),
                   rest_quat=data.xquat[body].copy(),
                   inverse=np.linalg.inv(data.xaxis[slides, :dim].T),
                   turn=turn,
                   turn_qpos=int(model.jnt_qposadr[turns[0]]) if turns else -1,
                   turn_qvel=int(model.jnt_dofadr[turns[0]]) if turns else -1,
                   axis=data.xaxis[turns[0]].copy() if turn == "hinge" else None)

    def place(self, data, position, quat=None, velocity=None, omega=None):
        """Put the body origin at `position` (dim,), oriented as `quat` (4,, world; turning
        bodies only), moving at `velocity` (dim,) and turning at `omega` (3,, world, rad/s)."""
        data.qpos[self.qpos] = self.inverse @ (np.asarray(position) - self.rest)
        data.qvel[self.qvel] = 0.0 if velocity is None else self.inverse @ np.asarray(velocity)
        omega = np.zeros(3) if omega is None else np.asarray(omega)
        if self.turn == "hinge":
            turn = _quat_multiply(quat, _quat_conjugate(self.rest_quat))
            angle = 2.0 * np.arctan2(turn[1:] @ self.axis, turn[0])
            data.qpos[self.turn_qpos] = np.mod(angle + np.pi, 2.0 * np.pi) - np.pi
            data.qvel[self.turn_qvel] = omega @ self.axis
        elif self.turn == "ball":
            q, v = self.turn_qpos, self.turn_qvel
            data.qpos[q:q + 4] = _quat_multiply(_quat_conjugate(self.rest_quat), quat)
            data.qvel[v:v + 3] = _quat_matrix(quat).T @ omega   # (a ball's is in its frame)

    def stop(self, data):
        data.qvel[self.qvel] = 0.0
        if self.turn is not None:
            v = self.turn_qvel
            data.qvel[v:v + (1 if self.turn == "hinge" else 3)] = 0.0


class ToolWorld:
    """A MuJoCo model of a tool scene with the paper's grasp, release and attach rules.

    Used per control step: `control(target)` (servo targets, releases), then the caller steps
    the physics, then `apply_rules()` (kinematics, grasps, noisy re-placement, attachments).
    Shared by `MujocoEnv` and the dm_control task (`macob.envs.control`). `rng` needs
    `standard_normal()` (a numpy Generator or RandomState); `noise` is the stick-angle std in
    units of pi. Positions are the scene's `dim` world coordinates (x, y[, z]).
    """

    def __init__(self, scene: Scene, model: mujoco.MjModel, data: mujoco.MjData,
                 noise: float = 0.0, rng=None):
        self.scene, self.model, self.data = scene, model, data
        self.dim = dim = scene.dim
        self.noise = float(noise)
        self.rng = rng
        obj = mujoco.mjtObj
        mujoco.mj_resetData(model, data)
        self.servo, self.fingers = _arm_actuators(model, scene.arm.joints)
        self.finger_open = model.actuator_ctrlrange[self.fingers, 1].copy()
        self.finger_closed = model.actuator_ctrlrange[self.fingers, 0].copy()
        joint_ids = [_name2id(model, obj.mjOBJ_JOINT, j) for j in scene.arm.joints]
        self.joint_qpos = np.array([model.jnt_qposadr[j] for j in joint_ids])
        self.noise_joint = joint_ids[-1]   # stick-angle noise turns about the last joint's axis
        self.finger_qpos = np.array([model.jnt_qposadr[model.actuator_trnid[a, 0]]
                                     for a in self.fingers], dtype=int)
        data.qpos[self.finger_qpos] = self.finger_open
        data.ctrl[self.fingers] = self.finger_open
        mujoco.mj_kinematics(model, data)
        self.hand = _name2id(model, obj.mjOBJ_SITE, "hand")
        self.link = model.site_bodyid[self.hand]
        self.sticks = [_Body.of(model, data, s.name, dim) for s in scene.sticks]
        self.stick_ends = [_name2id(model, obj.mjOBJ_SITE, f"{s.name}_end") for s in scene.sticks]
        self.stick_handles = [_name2id(model, obj.mjOBJ_SITE, f"{s.name}_handle")
                              for s in scene.sticks]
        for k, stick in enumerate(scene.sticks):
            if model.site_bodyid[self.stick_ends[k]] != self.sticks[k].body or \
                    model.site_bodyid[self.stick_handles[k]] != self.sticks[k].body:
                raise ValueError(f"the sites {stick.name}_handle and {stick.name}_end must be "
                                 f"on the body {stick.name!r}")
        self.handle_offset = [model.site_pos[h].copy() for h in self.stick_handles]
        self.end_offset = [model.site_pos[e].copy() for e in self.stick_ends]
        self.tol2 = np.array([s.tolerance ** 2 for s in scene.sticks])
        self.grasp_eq = np.array([_name2id(model, obj.mjOBJ_EQUALITY, f"grasp_{s.name}")
                                  for s in scene.sticks], dtype=int)
        # the stick's orientation in the last link's frame when held: the weld's relpose, the
        # model's statement of "along the last segment"
        self.grasp_quat = [model.eq_data[eq, 6:10].copy() for eq in self.grasp_eq]
        for k, eq in enumerate(self.grasp_eq):
            # handle site (stick frame) on the hand site (link frame); relquat set per grasp
            model.eq_data[eq, 0:3] = model.site_pos[self.stick_handles[k]]
            model.eq_data[eq, 3:6] = model.site_pos[self.hand]
            model.eq_data[eq, 11] = 0.0
        kinds = {s.kind: k for k, s in enumerate(scene.sticks)}
        self.objects = [o for o in scene.objects if o.tolerance > 0]
        self.object_bodies = [_Body.of(model, data, o.name, dim) for o in self.objects]
        self.object_stick = np.array([kinds[o.kind] for o in self.objects], dtype=int)
        self.object_tol2 = np.array([o.tolerance ** 2 for o in self.objects])
        self.attach_eq = np.array([_name2id(model, obj.mjOBJ_EQUALITY, f"attach_{o.name}")
                                   for o in self.objects], dtype=int)
        for k, eq in enumerate(self.attach_eq):
            model.eq_data[eq, 0:3] = model.site_pos[self.stick_ends[self.object_stick[k]]]
            model.eq_data[eq, 3:6] = 0.0
        self.animals = np.array([model.body_mocapid[_name2id(model, obj.mjOBJ_BODY, a.name)]
                                 for a in scene.animals], dtype=int)
        if (self.animals < 0).any():
            raise ValueError("animals must be mocap bodies")
        ends = data.site_xpos[np.array(self.stick_ends, dtype=int)[self.object_stick], :dim]
        rest = np.array([o.rest for o in self.object_bodies]).reshape(-1, dim)
        self._catch_at_rest = ((ends - rest) ** 2).sum(axis=1) < self.object_tol2
        self.fresh = True
        self._eq_data = model.eq_data.copy()
        self._state = np.empty(mujoco.mj_stateSize(model, STATE))
        mujoco.mj_getState(model, data, self._state, STATE)
        self._jacp = np.zeros((3, model.nv))
        self._jacr = np.zeros((3, model.nv))
        self.reset()

    # -- per movement -----------------------------------------------------------------------
    def reset(self):
        """Everything at rest, no grasp, no attachment, gripper state 0, warnings cleared."""
        m, d = self.model, self.data
        mujoco.mj_setState(m, d, self._state, STATE)
        d.warning.number[:] = 0
        m.eq_data[self.grasp_eq] = self._eq_data[self.grasp_eq]   # model fields survive resets
        self.held = np.zeros(len(self.sticks), dtype=bool)
        self.grasped = np.zeros(len(self.sticks), dtype=bool)
        self.caught = np.zeros(len(self.objects), dtype=bool)
        self.gripper = 0.0
        self.change = 0.0
        mujoco.mj_kinematics(m, d)
        self.fresh = True
        self._update()

    def control(self, target: np.ndarray):
        """Servo targets of one control step: target (n_joints + 1,) in [-1, 1] (units of pi).

        Updates the gripper state (+1 open for command >= 0, else -1) and its change
        (previous - new) / 2, and releases a held stick when the gripper changes: the stick
        stays where it was at the previous step.
        """
        d = self.data
        state = 1.0 if target[-1] >= 0.0 else -1.0
        self.change = (self.gripper - state) / 2.0
        self.gripper = state
        d.ctrl[self.servo] = np.pi * target[:-1]
        d.ctrl[self.fingers] = self.finger_open if state > 0 else self.finger_closed
        if self.change != 0.0 and self.held.any():
            for k in np.flatnonzero(self.held):
                d.eq_active[self.grasp_eq[k]] = 0
                self.sticks[k].stop(d)
                for j in np.flatnonzero(self.caught & (self.object_stick == k)):
                    self.object_bodies[j].stop(d)
                self.held[k] = False
            self._update()

    def hand_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """Simulated hand position (dim,) and world orientation (4,) of the last link."""
        d = self.data
        return d.site_xpos[self.hand, :self.dim].copy(), d.xquat[self.link].copy()

    def apply_rules(self) -> bool:
        """The paper's stick and object rules on the simulated state (call it right after the
        physics steps of a control step); True if anything was placed.

        Positions are brought up to date only when a rule can fire (a closing gripper, a held
        stick under noise, an object its stick could reach); call `kinematics()` before
        reading them. Distances are Euclidean over the scene's `dim` coordinates.
        """
        m, d = self.model, self.data
        self.fresh = False
        if not (self.change == 1.0 or self._active):
            return False
        mujoco.mj_kinematics(m, d)
        self.fresh = True
        placed = False
        dim = self.dim
        for k in range(len(self.sticks)):
            if self.held[k]:
                if self.noise and self.change == 0.0:
                    self._hold(k)
                    placed = True
            elif self.change == 1.0:
                gap = d.site_xpos[self.hand, :dim] - d.site_xpos[self.stick_handles[k], :dim]
                if (gap * gap).sum() < self.tol2[k]:
                    self._hold(k)
                    d.eq_active[self.grasp_eq[k]] = 1
                    self.held[k] = self.grasped[k] = True
                    placed = True
        if placed:
            mujoco.mj_kinematics(m, d)
        caught = False
        for j in np.flatnonzero(self._watch()):
            gap = d.site_xpos[self.stick_ends[self.object_stick[j]], :dim] - \
                self.object_bodies[j].rest
            if (gap * gap).sum() < self.object_tol2[j]:
                self._carry(j)
                d.eq_active[self.attach_eq[j]] = 1
                self.caught[j] = caught = True
        if caught:
            mujoco.mj_kinematics(m, d)
        if placed or caught:
            self._update()
        return placed or caught

    def _watch(self) -> np.ndarray:
        """Objects that could be caught now: free, and their stick has moved (or is in reach)."""
        return ~self.caught & (self.grasped[self.object_stick] | self._catch_at_rest)

    def _update(self):
        """Whether the rules must look at the state at steps without a closing gripper."""
        self._active = bool((self.noise and self.held.any()) or self._watch().any())

    def kinematics(self):
        """Bring site and body positions up to date (after `apply_rules`)."""
        if not self.fresh:
            mujoco.mj_kinematics(self.model, self.data)
            self.fresh = True

    def _hold(self, k: int):
        """Place stick k as the grasp rule dictates, moving with the hand: its handle at the hand,
        oriented along the last segment (the weld's relpose in the last link's frame), turned
        by noise * pi * N(0, 1) rad about the last arm joint's axis when the noise is on (in 2-D
        that is the paper's angle noise; in 3-D it turns the stick in the arm's plane)."""
        m, d, dim = self.model, self.data, self.dim
        link = d.xquat[self.link].copy()
        quat = _quat_multiply(link, self.grasp_quat[k])
        if self.noise:
            angle = np.pi * self.noise * self.rng.standard_normal()
            quat = _quat_multiply(_axis_turn(d.xaxis[self.noise_joint], angle), quat)
        mujoco.mj_jacSite(m, d, self._jacp, self._jacr, self.hand)
        velocity = self._jacp @ d.qvel
        omega = self._jacr @ d.qvel
        rotation = _quat_matrix(quat)
        hand = d.site_xpos[self.hand]
        origin = hand - rotation @ self.handle_offset[k]
        origin_velocity = velocity + _cross(omega, origin - hand)
        self.sticks[k].place(d, origin[:dim], quat, origin_velocity[:dim], omega)
        m.eq_data[self.grasp_eq[k], 6:10] = _quat_multiply(_quat_conjugate(link), quat)
        carried = np.flatnonzero(self.caught & (self.object_stick == k))
        if carried.size:
            end = origin + rotation @ self.end_offset[k]
            end_velocity = velocity + _cross(omega, end - hand)
            for j in carried:
                self.object_bodies[j].place(d, end[:dim], velocity=end_velocity[:dim])

    def _carry(self, j: int):
        """Place object j at the end of its stick, moving with it."""
        m, d = self.model, self.data
        end_site = self.stick_ends[self.object_stick[j]]
        mujoco.mj_jacSite(m, d, self._jacp, self._jacr, end_site)
        self.object_bodies[j].place(d, d.site_xpos[end_site, :self.dim].copy(),
                                    velocity=(self._jacp @ d.qvel)[:self.dim])

    def check(self, what: str = "the movement"):
        """Raise `SimulationError` if MuJoCo warned or the state is not finite."""
        d = self.data
        counts = d.warning.number
        if counts.any() or not (np.isfinite(d.qpos).all() and np.isfinite(d.qvel).all()):
            raised = [WARNINGS[i] for i in np.flatnonzero(counts[:len(WARNINGS)])]
            raise SimulationError(
                f"the MuJoCo simulation blew up during {what} (warnings: "
                f"{', '.join(raised) or 'none'}; non-finite state: "
                f"{not np.isfinite(d.qpos).all()}); no result is returned. Try a smaller "
                f"timestep or a softer solref.")

    # -- kinematic poses (rendering) --------------------------------------------------------
    def set_pose(self, joints, gripper: float, handles, ends, objects, animals):
        """Pose the model kinematically (no physics): arm joints (n,) units of pi, gripper state,
        stick handles / ends {name: (dim,)}, objects {name: (dim,)}, animals {name: (dim,)}.

        A stick is turned from its rest orientation by the shortest turn onto its handle -> end
        direction (its roll about its own axis, invisible, is not recorded)."""
        m, d, dim = self.model, self.data, self.dim
        d.qpos[self.joint_qpos] = np.pi * np.asarray(joints)
        d.qpos[self.finger_qpos] = self.finger_open if gripper >= 0 else self.finger_closed
        for k, (stick, body) in enumerate(zip(self.scene.sticks, self.sticks, strict=True)):
            rest = _quat_matrix(body.rest_quat)
            along = rest @ (self.end_offset[k] - self.handle_offset[k])
            along /= np.linalg.norm(along)
            direction = _padded(np.asarray(ends[stick.name]) - np.asarray(handles[stick.name]),
                                dim)
            direction /= np.linalg.norm(direction)
            quat = _quat_multiply(_turn_between(along, direction, rest[:, 2]), body.rest_quat)
            origin = _padded(handles[stick.name], dim) - \
                _quat_matrix(quat) @ self.handle_offset[k]
            body.place(d, origin[:dim], quat)
        for item, body in zip(self.objects, self.object_bodies, strict=True):
            body.place(d, objects[item.name])
        for animal, mocap in zip(self.scene.animals, self.animals, strict=True):
            d.mocap_pos[mocap, :dim] = animals[animal.name]
        mujoco.mj_kinematics(m, d)


class MujocoEnv(RenderMixin, Environment):
    """`make_env("mujoco")`: the paper's world in MuJoCo physics, same interface as "reference".

    noise: stick-angle std (units of pi); seed: of `env.rng` (animals, noise); dmp: "A", "B" or
    "G"; scene: a shipped scene name ("tool_arm_2d", "tool_arm_3d"), an MJCF path or a `Scene`;
    physics settings: timestep (s), substeps (per control step), servo_kp, servo_kv, solref,
    solimp (see the module docstring for the defaults and why).
    """

    name = "mujoco"
    default_scene = "tool_arm_2d"

    def __init__(self, noise: float = 0.0, seed=None, dmp: str = "G",
                 scene: Scene | str | None = None, *, timestep: float = DEFAULT_TIMESTEP,
                 substeps: int = DEFAULT_SUBSTEPS, servo_kp: float | None = None,
                 servo_kv: float | None = None, solref: tuple[float, float] | None = None,
                 solimp: tuple[float, ...] = DEFAULT_SOLIMP):
        scene = self.default_scene if scene is None else scene
        scene = scene if isinstance(scene, Scene) else load_scene(scene)
        super().__init__(scene, noise=noise, seed=seed, dmp=dmp)
        self.physics = PhysicsSettings(timestep=timestep, substeps=substeps, servo_kp=servo_kp,
                                       servo_kv=servo_kv, solref=solref, solimp=solimp)
        self.model, self.arm_model = compile_models(scene, self.physics)
        self.data = mujoco.MjData(self.model)
        self.world = ToolWorld(scene, self.model, self.data, noise=self.noise, rng=self.rng)
        self._arm = ToolWorld(self._arm_scene(scene), self.arm_model,
                              mujoco.MjData(self.arm_model))
        self._pose_data = mujoco.MjData(self.arm_model)   # forward kinematics of targets
        self.steps_per_movement = N_STEPS * self.physics.substeps
        self._dim = dim = scene.dim
        self._handles = np.array([s.handle for s in scene.sticks]).reshape(-1, dim)
        self._tol2 = np.array([s.tolerance for s in scene.sticks]) ** 2
        self._margin2 = (np.array([s.tolerance for s in scene.sticks]) + GRASP_MARGIN) ** 2
        self._animal_start = np.array([a.position for a in scene.animals]).reshape(-1, dim)
        self._index = {sub.name: np.arange(sub.start, sub.start + dim * sub.n_samples)
                       .reshape(dim, -1) for sub in self.layout.subspaces}
        hand = self.layout["hand"]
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
        self.fast_movements = 0   # movements run on the arm-only model (for the benchmark)

    @staticmethod
    def _arm_scene(scene: Scene) -> Scene:
        """The scene without tools, animals and statics (for the arm-only model)."""
        return replace(scene, sticks=(), items=())

    def config(self) -> dict:
        physics = asdict(self.physics)
        physics["solref"] = list(self.physics.solref_resolved)
        physics["solimp"] = list(self.physics.solimp)
        servo = self.world.servo
        physics["servo_kp"] = self.model.actuator_gainprm[servo, 0].tolist()
        physics["servo_kv"] = (-self.model.actuator_biasprm[servo, 2]).tolist()
        return super().config() | {"physics": physics}

    # -- targets ----------------------------------------------------------------------------
    def _kinematic_hand(self, targets: np.ndarray) -> np.ndarray:
        """Hand positions (k, dim) of joint targets (k, n_dofs), by the model's forward
        kinematics (the arm-only model, whatever its chain)."""
        m, d = self.arm_model, self._pose_data
        qpos = self._arm.joint_qpos
        hand = np.empty((len(targets), self._dim))
        for i, target in enumerate(targets):
            d.qpos[qpos] = np.pi * target[:-1]
            mujoco.mj_kinematics(m, d)
            hand[i] = d.site_xpos[self._arm.hand, :self._dim]
        return hand

    def _may_grasp(self, targets: np.ndarray) -> np.ndarray:
        """(n,) bool: commands whose kinematic hand closes the gripper near a rest handle."""
        is_open = targets[..., -1] >= 0.0
        rows, steps = np.nonzero(is_open[:, :-1] & ~is_open[:, 1:])
        near = np.zeros(len(targets), dtype=bool)
        if rows.size:
            hand = self._kinematic_hand(targets[rows, steps + 1])
            d2 = ((hand[:, None, :] - self._handles[None]) ** 2).sum(axis=-1)
            near[rows[(d2 < self._margin2).any(axis=1)]] = True
        return near

    def _controls(self, targets: np.ndarray) -> np.ndarray:
        """Actuator controls per control step, (T, nu), of one movement's targets (T, dofs)."""
        world = self.world
        ctrl = np.empty((len(targets), self.model.nu))
        ctrl[:, world.servo] = np.pi * targets[:, :-1]
        ctrl[:, world.fingers] = np.where(targets[:, -1:] >= 0.0, world.finger_open,
                                          world.finger_closed)
        return ctrl

    # -- the two paths ----------------------------------------------------------------------
    def _run_arm(self, targets: np.ndarray, record: bool = False):
        """Arm-only movement: the hand (n, dim) and joints (n, n_joints) at the sample steps (or
        every step with `record`), or None if the simulated hand closes the gripper within
        tolerance of a stick's rest handle (a grasp: the full model must run)."""
        world = self._arm
        m, d = world.model, world.data
        world.reset()
        ctrl = self._controls(targets)
        is_open = targets[:, -1] >= 0.0
        closing = np.zeros(N_STEPS, dtype=bool)
        closing[1:] = is_open[:-1] & ~is_open[1:]
        keep = np.ones(N_STEPS, dtype=bool) if record else self._sample_step
        look = closing | keep
        dim = self._dim
        hand = np.empty((keep.sum(), dim))
        joints = np.empty((keep.sum(), len(world.joint_qpos)))
        site, k, j = world.hand, self.physics.substeps, 0
        for t in range(N_STEPS):
            d.ctrl[:] = ctrl[t]
            mujoco.mj_step(m, d, k)
            if look[t]:
                mujoco.mj_kinematics(m, d)
                position = d.site_xpos[site, :dim]
                if closing[t] and (((position - self._handles) ** 2).sum(axis=1)
                                   < self._tol2).any():
                    return None
                if keep[t]:
                    hand[j] = position
                    joints[j] = d.qpos[world.joint_qpos]
                    j += 1
        world.check("a movement")
        return hand, joints / np.pi

    def _run_full(self, targets: np.ndarray, walk: np.ndarray, record: bool = False):
        """Full-model movement with the rules: samples {name: (n_samples, dim)} (or every step
        with `record`) of the items that moved, the hand and the joints (T, n_joints)."""
        world = self.world
        world.rng, world.noise = self.rng, self.noise   # (a trial may swap env.rng)
        m, d = self.model, self.data
        world.reset()
        k, dim = self.physics.substeps, self._dim
        steps = np.arange(N_STEPS) if record else self._steps
        n = len(steps)
        hand = np.empty((n, dim))
        ends = {s.name: np.empty((n, dim)) for s in self.scene.sticks}
        handles = {s.name: np.empty((n, dim)) for s in self.scene.sticks}
        objects = {o.name: np.empty((n, dim)) for o in world.objects}
        joints = np.empty((n, len(self.scene.arm.joints)))
        moved_at = {}   # item -> first recorded row where it has moved
        j = 0
        for t in range(N_STEPS):
            world.control(targets[t])
            d.mocap_pos[world.animals, :dim] = walk[t]
            mujoco.mj_step(m, d, k)
            world.apply_rules()
            if record or self._sample_step[t]:
                world.kinematics()
                hand[j] = d.site_xpos[world.hand, :dim]
                joints[j] = d.qpos[world.joint_qpos] / np.pi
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
        return hand, moved, handles, joints

    def _walk(self) -> np.ndarray:
        """The animals' random walks over one movement, (T, n_animals, dim): steps of
        N(0, std^2) in x and y (on the table in 3-D, where z stays at the start)."""
        steps = self.rng.normal(0.0, self.scene.animal_step_std,
                                (N_STEPS, len(self._animal_start), 2))
        if self._dim > 2:
            steps = np.concatenate([steps, np.zeros(steps.shape[:2] + (self._dim - 2,))],
                                   axis=-1)
        return self._animal_start + np.cumsum(steps, axis=0)

    def _simulate(self, targets: np.ndarray, may_grasp: bool, walk: np.ndarray,
                  record: bool = False):
        """One movement on the arm-only model when no grasp can happen, else on the full one:
        hand, {moved item: track}, stick handles, joints (at the samples, or every step)."""
        if not may_grasp:
            arm = self._run_arm(targets, record)
            if arm is not None:
                self.fast_movements += 1
                handles = {name: np.broadcast_to(h, (len(arm[0]), self._dim))
                           for name, h in self._rest_handles.items()}
                return arm[0], {}, handles, arm[1]
        return self._run_full(targets, walk, record)

    def _movement(self, targets: np.ndarray, may_grasp: bool) -> np.ndarray:
        walk = self._walk()
        hand, moved, _, _ = self._simulate(targets, may_grasp, walk)
        s = self._rest.copy()
        for name, track in moved.items():
            s[self._index[name]] = track.T
        s[self._index["hand"]] = hand.T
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
                s[i] = self._movement(targets[0], self._may_grasp(targets)[0])
            except SimulationError as error:
                raise SimulationError(f"{error} Motor command: {motor[i].tolist()}") from None
        return s

    def _trajectory(self, m: np.ndarray) -> Trajectory:
        targets = self.targets(m[None])
        may_grasp = self._may_grasp(targets)[0]
        targets = targets[0]
        walk = self._walk()
        try:
            hand, moved, handles, joints = self._simulate(targets, may_grasp, walk, record=True)
        except SimulationError as error:
            raise SimulationError(f"{error} Motor command: {m.tolist()}") from None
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

    def __init__(self, noise: float = 0.0, seed=None, dmp: str = "G",
                 scene: Scene | str | None = None, **physics):
        scene = self.default_scene if scene is None else scene
        scene = scene if isinstance(scene, Scene) else load_scene(scene)
        if scene.dim != 3:
            raise ValueError(f"the mujoco-3d environment needs a spatial scene (space_dim 3); "
                             f"{scene.path.name} is {scene.dim}-D: use make_env('mujoco', "
                             f"scene=...)")
        super().__init__(noise=noise, seed=seed, dmp=dmp, scene=scene, **physics)
