"""The physics of the MuJoCo backend: its settings and the models it simulates.

The simulated models are the scene's MJCF with three edits: the gripper's fingers are frozen
(no joint, actuator or mass: the gripper is the command's binary state, the fingers only show
it), the arm's joints are unlimited (their servo targets are within [-pi, pi]), and the
integrator, timestep, servo gains and equality solref / solimp are this module's settings.
`macob.envs.models` compiles them.

Speed limit (`speed_limit`, m/s; the scenes that declare a `speed_limit` numeric: the contact and
3-D scenes): a control step whose DMP target is dq (n_joints,) rad away from the joints'
simulated angles lasts n = max(substeps, ceil(sum_i |dq_i| r_i / (speed_limit * timestep)))
physics steps, r_i bounding the distance from joint i to the farthest point it moves
(`servo_steps`), and the servo targets move linearly from those angles to the DMP target over
the n steps (`step_servo`): no point of the arm (or of a held stick) moves faster than
speed_limit on the straight joint path, and a free arm still ends each control step at the DMP
target (to the servo's ramp lag, about kv / kp * joint speed); an arm the table stops starts the
next step's ramp from where it stopped. Without it the stiff servo covers a jump of up to pi in
one 2 ms physics step.

Physics defaults (why these: docs/design.md):
    integrator `discrete` (MuJoCo >= 4.0): servo gains and constraint rows implicit in one solve
    timestep   2 ms of simulated time
    substeps   5 per control step (a control step lasts 10 ms, a movement 0.5 s)
    servo_kp   900 * armature / timestep^2 N m / rad (2.25e8 for the scene's armature 1 kg m^2)
    servo_kv   60 * armature / timestep N m s / rad (3e4: critical damping of kp)
    solref     (timestep / 40 s, damping ratio 1) for the equality (weld) rows: near-rigid
    solimp     (0.99, 0.999, 0.001, 0.5, 2)
    islands    off (the contact models: on)
A blow-up (a MuJoCo warning, a non-finite state) raises `SimulationError`; it is never returned.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, fields
from typing import Any

import mujoco
import numpy as np

from macob.envs.ramp import near_verdict

DEFAULT_TIMESTEP = 0.002
DEFAULT_SUBSTEPS = 5
SERVO_KP_STEPS = 900.0  # kp = SERVO_KP_STEPS * armature / timestep^2
SERVO_KV_STEPS = 60.0  # kv = SERVO_KV_STEPS * armature / timestep (critical: 2 sqrt(KP))
SOLREF_STEPS = 40.0  # solref timeconst = timestep / SOLREF_STEPS
DEFAULT_SOLIMP = (0.99, 0.999, 0.001, 0.5, 2.0)
STATE = mujoco.mjtState.mjSTATE_INTEGRATION
# the speed-limited servo's target may lead the joints by this many physics steps of motion at
# the limit: a free arm's lead on a ramp is 1 + kv / (kp h) = 1.07 steps (`step_servo`)
LEAD_STEPS = 1.15
WARNINGS = tuple(w for w in mujoco.mjtWarning.__members__ if w != "mjNWARNING")


class SimulationError(ValueError):
    """The simulation blew up (MuJoCo warning or non-finite state): no result is returned."""


def _counted_only(message: str) -> None:
    """MuJoCo's warning handler inside `warnings_counted`: the warning is in mjData.warning."""


@contextmanager
def warnings_counted() -> Iterator[None]:
    """MuJoCo's own warning output off for the duration (its default prints to stderr and
    appends to a MUJOCO_LOG.TXT in the working directory): a movement's warnings are counted
    in mjData.warning, which `ToolWorld.check` turns into `SimulationError` and the MuJoCo
    environment into a finer simulation. The handler before (MuJoCo's default, or a user's)
    is set back after. MuJoCo's handler is one per process: threads share it."""
    before = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(_counted_only)
    try:
        yield
    finally:
        mujoco.set_mju_user_warning(before)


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
    speed_limit: float | None = None

    def __post_init__(self) -> None:
        if not (np.isfinite(self.timestep) and self.timestep > 0):
            raise ValueError(
                f"timestep must be a positive number of seconds, got {self.timestep!r}"
            )
        if int(self.substeps) != self.substeps or self.substeps < 1:
            raise ValueError(f"substeps must be an integer >= 1, got {self.substeps!r}")
        for name in ("servo_kp", "servo_kv", "speed_limit"):
            value = getattr(self, name)
            if value is not None and not (np.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive number, got {value!r}")
        if self.solref is not None and (
            len(self.solref) != 2 or not np.all(np.isfinite(self.solref))
        ):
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
        kp = (
            SERVO_KP_STEPS * armature / h**2
            if self.servo_kp is None
            else np.full_like(armature, self.servo_kp)
        )
        kv = (
            SERVO_KV_STEPS * armature / h
            if self.servo_kv is None
            else np.full_like(armature, self.servo_kv)
        )
        return kp, kv

    @property
    def solref_resolved(self) -> tuple[float, float]:
        return (self.timestep / SOLREF_STEPS, 1.0) if self.solref is None else self.solref

    @property
    def control_duration(self) -> float:
        """Simulated seconds per control step (without a speed limit)."""
        return self.timestep * self.substeps


PHYSICS_KEYWORDS = tuple(f.name for f in fields(PhysicsSettings))


def physics_settings(physics: PhysicsSettings | None = None, **keywords: Any) -> PhysicsSettings:
    """The physics of a MuJoCo world, made in this one place: `physics` as given, or a
    `PhysicsSettings` of the keywords (the convenience of `make_env` and
    `macob.envs.control.load`: timestep, substeps, servo_kp, servo_kv, solref, solimp,
    speed_limit); both, or an unknown keyword, is a ValueError."""
    unknown = sorted(set(keywords) - set(PHYSICS_KEYWORDS))
    if unknown:
        raise ValueError(
            f"unknown physics setting {unknown[0]!r}; valid settings: {', '.join(PHYSICS_KEYWORDS)}"
        )
    if physics is None:
        return PhysicsSettings(**keywords)
    if keywords:
        raise ValueError(
            f"give the physics as physics=PhysicsSettings(...) or as keywords, "
            f"not both (got physics= and {', '.join(sorted(keywords))})"
        )
    if not isinstance(physics, PhysicsSettings):
        raise ValueError(f"physics must be a PhysicsSettings, got {type(physics).__name__}")
    return physics


def servo_steps(jumps: np.ndarray, radii: np.ndarray, physics: PhysicsSettings) -> np.ndarray:
    """Physics steps of control steps whose servo targets jump by `jumps` (T, n_joints) rad, so
    that no arm point moves faster than `physics.speed_limit` (m/s) on the straight joint path:
    (T,) ints >= substeps. radii: (n_joints,) or (T, n_joints), a bound (m) on the distance from
    each joint's axis to the farthest point it moves."""
    bound = (np.abs(jumps) * radii).sum(axis=-1)
    if physics.speed_limit is None:
        raise ValueError("servo_steps needs physics settings with a speed_limit")
    steps = np.ceil(bound / (physics.speed_limit * physics.timestep))
    return np.maximum(steps, physics.substeps).astype(int)


class TableClearance:
    """How high (m) the arm's colliding points are above the table: the geoms of the arm that
    explicit `<pair>`s make collide with upward-facing world planes (capsules by their end caps,
    boxes by their corners), above the highest of those planes. `model.npair == 0`: no table
    (`has_table` False).

    `radii` (n_points, n_joints) bounds how far (m) each point can move per radian of each arm
    joint (the chain from the joint's body to the point; 0 for a first joint turning about the
    vertical, which moves nothing up or down), so that `near(data, jump)` tells whether the
    joints' moving by `jump` (n_joints,) rad may bring a point to the table.
    """

    def __init__(self, model: mujoco.MjModel, joints: tuple[str, ...]):
        planes, arm = [], set()
        for g1, g2 in zip(model.pair_geom1, model.pair_geom2, strict=True):
            world, other = (g1, g2) if model.geom_bodyid[g1] == 0 else (g2, g1)
            if model.geom_type[world] != mujoco.mjtGeom.mjGEOM_PLANE or not np.allclose(
                model.geom_quat[world], [1, 0, 0, 0]
            ):
                raise ValueError(
                    f"the arm collides with {model.geom(world).name!r}: the arm's "
                    f"pairs must be with upward-facing world planes"
                )
            planes.append(float(model.geom_pos[world, 2]))
            arm.add(int(other))
        self.has_table = bool(planes)
        self.top = max(planes) if planes else -np.inf
        bodies, local, margin = [], [], []
        signs = np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1])).reshape(3, -1).T
        for g in sorted(arm):
            flat = np.empty(9)
            mujoco.mju_quat2Mat(flat, model.geom_quat[g])
            turn = flat.reshape(3, 3)
            size = model.geom_size[g]
            if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_CAPSULE:
                points, radius = np.outer([-1, 1], turn[:, 2] * size[1]), size[0]
            elif model.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX:
                points, radius = (signs * size) @ turn.T, 0.0
            else:
                raise ValueError("the arm's geoms paired with the table must be capsules or boxes")
            for point in model.geom_pos[g] + points:
                bodies.append(int(model.geom_bodyid[g]))
                local.append(point)
                margin.append(radius)
        self._bodies = np.array(bodies, dtype=int)
        self._local = np.array(local).reshape(-1, 3)
        self._margin = np.array(margin)
        self.radii = np.zeros((len(bodies), len(joints)))
        for i, joint in enumerate(joints):
            j = name2id(model, mujoco.mjtObj.mjOBJ_JOINT, joint)
            top = model.jnt_bodyid[j]
            if (
                i == 0
                and model.body_parentid[top] == 0
                and abs(model.jnt_axis[j] @ [0.0, 0.0, 1.0]) == 1.0
                and np.allclose(model.body_quat[top], [1, 0, 0, 0])
            ):
                continue  # (a turn about the vertical moves nothing up or down)
            for p, (body, point) in enumerate(zip(self._bodies, self._local, strict=True)):
                length = float(np.linalg.norm(point))
                while body != top and body != 0:
                    length += float(np.linalg.norm(model.body_pos[body]))
                    body = model.body_parentid[body]
                if body == top:
                    self.radii[p, i] = length

    def heights(self, data: mujoco.MjData) -> np.ndarray:
        """Each point's clearance (n_points,) m, positions current in `data`."""
        z = data.xpos[self._bodies, 2] + np.einsum(
            "pk,pk->p", data.xmat[self._bodies, 6:9], self._local
        )
        return z - self._margin - self.top

    def __call__(self, data: mujoco.MjData) -> float:
        """The arm's clearance above the table top (m, negative: below it)."""
        return float(self.heights(data).min(initial=np.inf))

    def near(self, data: mujoco.MjData, jump: np.ndarray, scale: float, slack: float) -> bool:
        """Whether a point's clearance is within scale * (how far the joints' moving by `jump`
        (n_joints,) rad can lower it) + slack (m)."""
        return bool((self.heights(data) <= scale * (self.radii @ np.abs(jump)) + slack).any())

    def near_fast(self, data: mujoco.MjData, jump: np.ndarray, scale: float, slack: float) -> bool:
        """`near` (the same answer), compiled: numpy's sums only when a point's clearance is
        within `macob.envs.ramp.NEAR_MARGIN` of its bound (`near_verdict`)."""
        verdict = near_verdict(
            data.xpos,
            data.xmat,
            self._bodies,
            self._local,
            self._margin,
            self.top,
            self.radii,
            np.asarray(jump, dtype=float),
            float(scale),
            float(slack),
        )
        return self.near(data, jump, scale, slack) if verdict < 0 else bool(verdict)


def servo_aims(
    model: mujoco.MjModel, servo: np.ndarray, plan: tuple, first: int = 0, last: int | None = None
) -> np.ndarray:
    """The servo aims (last - first, n_joints) rad of physics steps [first, last) (default all)
    of a speed-limited control step (`step_servo`): step i (0-based) aims at start + (i + 1) /
    steps * (target - start) plus the ramp's velocity times kv / kp."""
    start, target, steps = plan
    last = steps if last is None else last
    jump = target - start
    aims = start + np.outer(np.arange(first + 1, last + 1) / steps, jump)
    lag = -model.actuator_biasprm[servo, 2] / model.actuator_gainprm[servo, 0]  # kv / kp, s
    aims += lag * jump / (steps * model.opt.timestep)
    return aims


def step_servo(
    model: mujoco.MjModel,
    data: mujoco.MjData,
    servo: np.ndarray,
    joint_qpos: np.ndarray,
    plan: tuple,
    radii: np.ndarray,
    reach: float,
    first: int = 0,
    last: int | None = None,
) -> None:
    """Physics steps [first, last) (default all) of a speed-limited control step.

    plan: (start, target (n_joints,) rad, steps) from `servo_steps`; step i (0-based) aims at
    start + (i + 1) / steps * (target - start), plus the ramp's velocity times kv / kp (the
    position servo's lag on a ramp, fed forward: a free arm follows the ramp and ends it at the
    target, moving on at the ramp's velocity); the servo's target never leads the joints'
    simulated angles by more than `reach` (m: LEAD_STEPS * speed_limit * timestep) of arm
    motion (sum_i |lead_i| radii_i), so an arm the table stops presses with a bounded force
    and, freed, moves on at about the speed limit.
    """
    aims = servo_aims(model, servo, plan, first, last)
    joints, controls = _view(joint_qpos), _view(servo)
    qpos, ctrl, step = data.qpos, data.ctrl, mujoco.mj_step
    lead = np.empty(aims.shape[1])
    for aim in aims:
        q = qpos[joints]
        np.subtract(aim, q, out=lead)
        ahead = float(np.abs(lead) @ radii)
        if ahead > reach:
            lead *= reach / ahead
        ctrl[controls] = q + lead
        step(model, data)


def _view(index: np.ndarray) -> slice | np.ndarray:
    """A slice for contiguous indices (a view, cheaper than fancy indexing), else the indices."""
    index = np.asarray(index)
    if len(index) and (np.diff(index) == 1).all():
        return slice(int(index[0]), int(index[-1]) + 1)
    return index


def name2id(model: mujoco.MjModel, kind: mujoco.mjtObj, name: str) -> int:
    i = mujoco.mj_name2id(model, kind, name)
    if i < 0:
        raise ValueError(f"the MuJoCo model has no {kind.name[6:].lower()} named {name!r}")
    return i


def scene_numeric(model: mujoco.MjModel, name: str) -> float | None:
    """The first value of the model's `<numeric name=...>`, None when it has none."""
    i = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_NUMERIC, name)
    return None if i < 0 else float(model.numeric_data[model.numeric_adr[i]])


def chain_lengths(model: mujoco.MjModel, joints: tuple[str, ...]) -> np.ndarray:
    """Per arm joint, the length (m) of the chain from its body's origin to the `hand` site, (n,):
    a bound on the distance from the joint's axis to the hand in any pose."""
    hand = name2id(model, mujoco.mjtObj.mjOBJ_SITE, "hand")
    out = []
    for joint in joints:
        top = model.jnt_bodyid[name2id(model, mujoco.mjtObj.mjOBJ_JOINT, joint)]
        body, length = model.site_bodyid[hand], float(np.linalg.norm(model.site_pos[hand]))
        while body != top:
            length += float(np.linalg.norm(model.body_pos[body]))
            body = model.body_parentid[body]
        out.append(length)
    return np.array(out)


def hand_reach(model: mujoco.MjModel, data: mujoco.MjData, hand: int) -> float:
    """How far (m) the arm's colliding geoms (contype, conaffinity or an explicit pair) reach
    beyond the hand site, positions current in `data`: the farthest box corner, capsule cap or
    bounding sphere that lies past the hand along the last segment."""
    root = model.body_rootid[model.site_bodyid[hand]]
    paired = {int(g) for g in model.pair_geom1} | {int(g) for g in model.pair_geom2}
    point = data.site_xpos[hand]
    along = point - data.xpos[model.site_bodyid[hand]]
    along /= np.linalg.norm(along)
    signs = np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1])).reshape(3, -1).T
    out = 0.0
    for g in range(model.ngeom):
        if model.body_rootid[model.geom_bodyid[g]] != root or not (
            model.geom_contype[g] or model.geom_conaffinity[g] or g in paired
        ):
            continue
        if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX:
            points = (
                data.geom_xpos[g] + (signs * model.geom_size[g]) @ data.geom_xmat[g].reshape(3, 3).T
            )
            margin = 0.0
        elif model.geom_type[g] == mujoco.mjtGeom.mjGEOM_CAPSULE:
            axis = data.geom_xmat[g].reshape(3, 3)[:, 2] * model.geom_size[g, 1]
            points, margin = data.geom_xpos[g] + np.outer([-1, 1], axis), model.geom_size[g, 0]
        else:
            points, margin = data.geom_xpos[g][None], model.geom_rbound[g]
        past = (points - point) @ along >= 0.0
        if past.any():
            out = max(out, float(np.linalg.norm(points[past] - point, axis=1).max() + margin))
    return out


def arm_actuators(model: mujoco.MjModel, joints: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray]:
    """Actuator ids of the arm's servos (in joint order) and of the gripper's fingers."""
    joint_ids = [name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in joints]
    servo, fingers = [], []
    for joint in joint_ids:
        found = [
            a
            for a in range(model.nu)
            if model.actuator_trnid[a, 0] == joint
            and model.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT
        ]
        if len(found) != 1:
            raise ValueError(f"joint {model.joint(joint).name!r} needs exactly one actuator")
        servo.append(found[0])
    fingers = [a for a in range(model.nu) if a not in servo]
    return np.array(servo), np.array(fingers, dtype=int)
