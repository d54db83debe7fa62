"""The physics of the MuJoCo backend: its settings and the models it simulates.

The simulated models are the scene's MJCF with three edits: the gripper's fingers are frozen
(no joint, actuator or mass: the gripper is the command's binary state, the fingers only show
it), the arm's joints are unlimited (their servo targets are within [-pi, pi]), and the
integrator, timestep, servo gains and equality solref / solimp are this module's settings.
`compile_models` gives the whole scene's model and its arm-only copy, `compile_tool_model` the
model of a movement that grasps (the arm, the sticks and the objects a stick can catch).
`compile_contact_models` gives the contact worlds' pair (`macob.envs.contact`): the same edits
(the frozen fingers' boxes collide with objects there, as the scene's contype says), but MuJoCo's
islands stay on (the 3-D contact scene puts its resting bodies to sleep, which needs them).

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

from dataclasses import dataclass

import mujoco
import numpy as np

from macob.scene import Scene

DEFAULT_TIMESTEP = 0.002
DEFAULT_SUBSTEPS = 5
SERVO_KP_STEPS = 900.0  # kp = SERVO_KP_STEPS * armature / timestep^2
SERVO_KV_STEPS = 60.0   # kv = SERVO_KV_STEPS * armature / timestep (critical: 2 sqrt(KP))
SOLREF_STEPS = 40.0     # solref timeconst = timestep / SOLREF_STEPS
DEFAULT_SOLIMP = (0.99, 0.999, 0.001, 0.5, 2.0)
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


def name2id(model, kind, name: str) -> int:
    i = mujoco.mj_name2id(model, kind, name)
    if i < 0:
        raise ValueError(f"the MuJoCo model has no {kind.name[6:].lower()} named {name!r}")
    return i


def arm_actuators(model, joints: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray]:
    """Actuator ids of the arm's servos (in joint order) and of the gripper's fingers."""
    joint_ids = [name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in joints]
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
    servo, _ = arm_actuators(model, joints)
    dofs = [model.jnt_dofadr[name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j)] for j in joints]
    kp, kv = physics.gains(model.dof_armature[dofs].copy())
    model.actuator_gainprm[servo, 0] = kp
    model.actuator_biasprm[servo, 1] = -kp
    model.actuator_biasprm[servo, 2] = -kv
    if model.neq:
        model.eq_solref[:] = physics.solref_resolved
        model.eq_solimp[:] = physics.solimp


def _one_island(model: mujoco.MjModel):
    """Islands off (the rule-based models' constraints all bind to the arm: one island), and
    with them sleeping (MuJoCo sleeps islands; a scene may enable it)."""
    model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_ISLAND)
    model.opt.enableflags &= ~int(mujoco.mjtEnableBit.mjENBL_SLEEP)


def _edited(scene: Scene, keep) -> mujoco.MjModel:
    """The scene's model as simulated: the fingers frozen (no joint, no actuator, no mass; fixed
    to the last link where the MJCF puts them) and the arm's joints unlimited (the servo targets
    are within [-pi, pi]). With `keep` (a set of body names), the bodies not in
    it and the frozen fingers are removed, with the equalities that refer to removed bodies and
    the world body's scenery."""
    spec = mujoco.MjSpec.from_file(str(scene.path))
    model = spec.compile()
    _, fingers = arm_actuators(model, scene.arm.joints)
    finger_joints = {int(model.actuator_trnid[a, 0]) for a in fingers}
    finger_bodies = {model.body(model.jnt_bodyid[j]).name for j in finger_joints}
    finger_joints = {model.joint(j).name for j in finger_joints}
    for actuator in [spec.actuators[a] for a in fingers]:
        spec.delete(actuator)
    for joint in list(spec.joints):
        if joint.name in finger_joints:
            for geom in joint.parent.geoms:
                geom.mass = 0.0
            spec.delete(joint)
        elif joint.name in scene.arm.joints:
            joint.limited = mujoco.mjtLimited.mjLIMITED_FALSE
    if keep is not None:
        keep = (set(keep) - finger_bodies) | {model.body(0).name}
        for equality in list(spec.equalities):
            if equality.name1 not in keep or equality.name2 not in keep:
                spec.delete(equality)   # (equalities first: they refer to the bodies)
        for geom in list(spec.worldbody.geoms):
            spec.delete(geom)
        for body in list(spec.bodies):   # (the top body of each removed subtree)
            if body.name and body.name not in keep and body.parent.name in keep:
                spec.delete(body)
    return spec.compile()


def _arm_bodies(model: mujoco.MjModel, scene: Scene) -> set[str]:
    root = model.body_rootid[model.jnt_bodyid[name2id(model, mujoco.mjtObj.mjOBJ_JOINT,
                                                      scene.arm.joints[0])]]
    return {model.body(b).name for b in range(model.nbody) if model.body_rootid[b] == root}


def compile_models(scene: Scene, physics: PhysicsSettings):
    """The scene's simulated model (every body; see `_edited`) and its arm-only copy (tools,
    animals, statics and the world body's scenery removed)."""
    full = _edited(scene, None)
    arm = _edited(scene, _arm_bodies(full, scene))
    for model in (full, arm):
        apply_physics(model, scene.arm.joints, physics)
        _one_island(model)
    arm.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT)   # (it has none)
    return full, arm


def compile_contact_models(scene: Scene, physics: PhysicsSettings):
    """A contact scene's simulated model and its arm-only copy: as `compile_models`, but islands
    stay on (a scene with `<flag sleep="enable"/>` needs them). The fingers are frozen there too:
    simulated on their slide joints (armature 0.1, limits 0 to 0.03 m), a link turning by up to
    pi in a control step flung them 0.3 m (median) to 1.9 m from their slots, into objects the
    hand never reached; frozen, their boxes stay on the last link and collide with objects."""
    full = _edited(scene, None)
    arm = _edited(scene, _arm_bodies(full, scene))
    for model in (full, arm):
        apply_physics(model, scene.arm.joints, physics)
    return full, arm


def compile_tool_model(scene: Scene, physics: PhysicsSettings) -> mujoco.MjModel:
    """The scene's simulated model without the bodies no rule can move (objects of tolerance 0,
    animals, statics) nor the world body's scenery: what a movement that grasps simulates."""
    full = _edited(scene, None)
    movable = {s.name for s in scene.sticks} | {o.name for o in scene.objects if o.tolerance > 0}
    model = _edited(scene, _arm_bodies(full, scene) | movable)
    apply_physics(model, scene.arm.joints, physics)
    _one_island(model)
    return model
