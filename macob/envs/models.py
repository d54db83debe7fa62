"""The models a MuJoCo world simulates, compiled from its scene's MJCF.

The simulated models are the scene's MJCF with three edits: the gripper's fingers are frozen
(no joint, actuator or mass: the gripper is the command's binary state, the fingers only show
it), the arm's joints are unlimited (their servo targets are within [-pi, pi]), and the
integrator, timestep, servo gains and equality solref / solimp are the world's
`PhysicsSettings` (`macob.envs.physics`). `compile_models` gives the whole scene's model and its
arm-only copy, `compile_tool_model` the model of a movement that grasps (the arm, the sticks and
the objects a stick can catch). `compile_contact_models` gives the contact worlds' pair
(`macob.envs.contact`): the same edits (the frozen fingers' boxes collide with objects there,
as the scene's contype says), but MuJoCo's islands stay on (the 3-D contact scene puts its
resting bodies to sleep, which needs them). A world geom that an explicit `<pair>` makes collide
with the arm (the 3-D scenes' table top) stays in every model that keeps the arm.
"""

from __future__ import annotations

from collections.abc import Iterable

import mujoco
import numpy as np

from macob.envs.physics import PhysicsSettings, arm_actuators, name2id
from macob.scene import Scene


def apply_physics(model: mujoco.MjModel, joints: tuple[str, ...], physics: PhysicsSettings) -> None:
    """Write the physics settings into a compiled model (integrator, timestep, servo gains,
    solref / solimp)."""
    if not hasattr(mujoco.mjtIntegrator, "mjINT_DISCRETE"):
        raise RuntimeError(
            f"the MuJoCo backend needs MuJoCo >= 4.0 (the discrete integrator); "
            f"this is {mujoco.__version__}: pip install -U mujoco"
        )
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


def _one_island(model: mujoco.MjModel) -> None:
    """Islands off (the rule-based models' constraints all bind to the arm: one island), and
    with them sleeping (MuJoCo sleeps islands; a scene may enable it)."""
    model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_ISLAND)
    model.opt.enableflags &= ~int(mujoco.mjtEnableBit.mjENBL_SLEEP)


def _edited(scene: Scene, keep: Iterable[str] | None) -> mujoco.MjModel:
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
        paired = {
            model.body(model.geom_bodyid[g]).name
            for g in np.r_[model.pair_geom1, model.pair_geom2].astype(int)
        }
        keep = (set(keep) - (finger_bodies - paired)) | {model.body(0).name}
        for equality in list(spec.equalities):
            if equality.name1 not in keep or equality.name2 not in keep:
                spec.delete(equality)  # (equalities first: they refer to the bodies)
        paired = {name for pair in spec.pairs for name in (pair.geomname1, pair.geomname2)}
        for geom in list(spec.worldbody.geoms):
            if geom.name not in paired:
                spec.delete(geom)
        for body in list(spec.bodies):  # (the top body of each removed subtree)
            if body.name and body.name not in keep and body.parent.name in keep:
                spec.delete(body)
        kept = {g.name for g in spec.geoms}
        for pair in list(spec.pairs):
            if pair.geomname1 not in kept or pair.geomname2 not in kept:
                spec.delete(pair)
    return spec.compile()


def _arm_bodies(model: mujoco.MjModel, scene: Scene) -> set[str]:
    root = model.body_rootid[
        model.jnt_bodyid[name2id(model, mujoco.mjtObj.mjOBJ_JOINT, scene.arm.joints[0])]
    ]
    return {model.body(b).name for b in range(model.nbody) if model.body_rootid[b] == root}


def compile_models(scene: Scene, physics: PhysicsSettings) -> tuple[mujoco.MjModel, mujoco.MjModel]:
    """The scene's simulated model (every body; see `_edited`) and its arm-only copy (tools,
    animals, statics and the world body's scenery removed)."""
    full = _edited(scene, None)
    arm = _edited(scene, _arm_bodies(full, scene))
    for model in (full, arm):
        apply_physics(model, scene.arm.joints, physics)
        _one_island(model)
    if not arm.npair:  # (no constraint: no grasp, and no contact of the arm with the scenery)
        arm.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT)
    return full, arm


def compile_contact_models(
    scene: Scene, physics: PhysicsSettings
) -> tuple[mujoco.MjModel, mujoco.MjModel]:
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
