"""The tool world in MuJoCo: bodies that the paper's rules place, and the rules themselves.

`ToolWorld` binds a scene to a compiled model and its data: per control step `control(target)`
(servo targets, releases), the caller's physics steps, then `apply_rules()`, in the reference
order (arm -> stick 1 -> stick 2 -> objects): a free stick is grasped when the gripper goes
open -> closed (change == +1) with the hand strictly within tolerance of its handle (Euclidean
distance over the scene's coordinates); it is then placed at the pose the rule dictates, from
the full pose of the last link: handle at the hand, oriented as the grasp weld's relpose in the
last link's frame (the stick along the last segment), turned by noise * pi * N(0, 1) rad about
the last arm joint's axis when the noise is on (in 2-D that is the paper's angle noise; in 3-D
the last pitch axis, so the stick turns in the arm's plane); it is given the hand's velocity and
welded to the last link (`mjData.eq_active`). Under stick-angle noise a held stick (and what it
carries) is re-placed at every held step, the weld's relative pose following. A held stick
whose gripper changes state is released (weld off, velocity zeroed): it keeps its previous
pose. An object of tolerance > 0 is caught when the end of the stick of its kind comes strictly
within tolerance: placed at the end and connected to it until the reset, even after the stick
is dropped. Positions are the scene's `dim` world coordinates (x, y or x, y, z).
"""

from __future__ import annotations

from typing import Any

import mujoco
import numpy as np

from macob.envs.bodies import (
    Body,
    axis_turn,
    cross,
    padded,
    quat_conjugate,
    quat_matrix,
    quat_multiply,
    turn_between,
)
from macob.envs.physics import STATE, WARNINGS, SimulationError, arm_actuators, name2id
from macob.scene import Scene


class ToolWorld:
    """A MuJoCo model of a tool scene with the paper's grasp, release and attach rules.

    Used per control step: `control(target)` (servo targets, releases), then the caller steps
    the physics, then `apply_rules()` (kinematics, grasps, noisy re-placement, attachments).
    Shared by `MujocoEnv` and the dm_control task (`macob.envs.control`). `rng` needs
    `standard_normal()` (a numpy Generator or RandomState); `noise` is the stick-angle std in
    units of pi. Positions are the scene's `dim` world coordinates (x, y[, z]).
    """

    def __init__(
        self,
        scene: Scene,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        noise: float = 0.0,
        rng: Any = None,
    ) -> None:
        self.scene, self.model, self.data = scene, model, data
        self.dim = dim = scene.dim
        self.noise = float(noise)
        self.rng = rng
        obj = mujoco.mjtObj
        mujoco.mj_resetData(model, data)
        self.servo, self.fingers = arm_actuators(model, scene.arm.joints)
        self.finger_open = model.actuator_ctrlrange[self.fingers, 1].copy()
        self.finger_closed = model.actuator_ctrlrange[self.fingers, 0].copy()
        joint_ids = [name2id(model, obj.mjOBJ_JOINT, j) for j in scene.arm.joints]
        self.joint_qpos = np.array([model.jnt_qposadr[j] for j in joint_ids])
        self.noise_joint = joint_ids[-1]  # stick-angle noise turns about the last joint's axis
        self.finger_qpos = np.array(
            [model.jnt_qposadr[model.actuator_trnid[a, 0]] for a in self.fingers], dtype=int
        )
        data.qpos[self.finger_qpos] = self.finger_open
        data.ctrl[self.fingers] = self.finger_open
        mujoco.mj_kinematics(model, data)
        self.hand = name2id(model, obj.mjOBJ_SITE, "hand")
        self.link = model.site_bodyid[self.hand]
        self.sticks = [Body.of(model, data, s.name, dim) for s in scene.sticks]
        self.stick_ends = [name2id(model, obj.mjOBJ_SITE, f"{s.name}_end") for s in scene.sticks]
        self.stick_handles = [
            name2id(model, obj.mjOBJ_SITE, f"{s.name}_handle") for s in scene.sticks
        ]
        for k, stick in enumerate(scene.sticks):
            if (
                model.site_bodyid[self.stick_ends[k]] != self.sticks[k].body
                or model.site_bodyid[self.stick_handles[k]] != self.sticks[k].body
            ):
                raise ValueError(
                    f"the sites {stick.name}_handle and {stick.name}_end must be "
                    f"on the body {stick.name!r}"
                )
        self.handle_offset = [model.site_pos[h].copy() for h in self.stick_handles]
        self.end_offset = [model.site_pos[e].copy() for e in self.stick_ends]
        self.tol2 = np.array([s.tolerance**2 for s in scene.sticks])
        self.grasp_eq = np.array(
            [name2id(model, obj.mjOBJ_EQUALITY, f"grasp_{s.name}") for s in scene.sticks], dtype=int
        )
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
        self.object_bodies = [Body.of(model, data, o.name, dim) for o in self.objects]
        self.object_stick = np.array([kinds[str(o.kind)] for o in self.objects], dtype=int)
        self.object_tol2 = np.array([o.tolerance**2 for o in self.objects])
        self.attach_eq = np.array(
            [name2id(model, obj.mjOBJ_EQUALITY, f"attach_{o.name}") for o in self.objects],
            dtype=int,
        )
        for k, eq in enumerate(self.attach_eq):
            model.eq_data[eq, 0:3] = model.site_pos[self.stick_ends[self.object_stick[k]]]
            model.eq_data[eq, 3:6] = 0.0
        self.animals = np.array(
            [model.body_mocapid[name2id(model, obj.mjOBJ_BODY, a.name)] for a in scene.animals],
            dtype=int,
        )
        if (self.animals < 0).any():
            raise ValueError("animals must be mocap bodies")
        end_sites = np.array(self.stick_ends, dtype=int)[self.object_stick]
        ends = data.site_xpos[end_sites, :dim]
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
    def reset(self) -> None:
        """Everything at rest, no grasp, no attachment, gripper state 0, warnings cleared."""
        m, d = self.model, self.data
        mujoco.mj_setState(m, d, self._state, STATE)
        d.warning.number[:] = 0
        m.eq_data[self.grasp_eq] = self._eq_data[self.grasp_eq]  # model fields survive resets
        self.held = np.zeros(len(self.sticks), dtype=bool)
        self.grasped = np.zeros(len(self.sticks), dtype=bool)
        self.caught = np.zeros(len(self.objects), dtype=bool)
        self.gripper = 0.0
        self.change = 0.0
        mujoco.mj_kinematics(m, d)
        self.fresh = True
        self._update()

    def rewind(self) -> None:
        """The physics state back at rest and the warnings cleared, nothing else: the reset of a
        world without tools, stepped without `control` and the rules."""
        mujoco.mj_setState(self.model, self.data, self._state, STATE)
        self.data.warning.number[:] = 0

    def control(self, target: np.ndarray) -> None:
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
        placed = grasped = False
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
                    placed = grasped = True
        if placed:
            mujoco.mj_kinematics(m, d)
        if grasped:
            self._update()  # (the objects of a stick grasped now can be caught now)
        caught = False
        for j in self._watching:
            gap = (
                d.site_xpos[self.stick_ends[self.object_stick[j]], :dim]
                - self.object_bodies[j].rest
            )
            if (gap * gap).sum() < self.object_tol2[j]:
                self._carry(j)
                d.eq_active[self.attach_eq[j]] = 1
                self.caught[j] = caught = True
        if caught:
            mujoco.mj_kinematics(m, d)
            self._update()
        return placed or caught

    def _watch(self) -> np.ndarray:
        """Objects that could be caught now: free, and their stick has moved (or is in reach)."""
        return ~self.caught & (self.grasped[self.object_stick] | self._catch_at_rest)

    def _update(self) -> None:
        """The objects to watch, and whether the rules must look at the state at steps without
        a closing gripper."""
        self._watching = np.flatnonzero(self._watch()).tolist()
        self._active = bool((self.noise and self.held.any()) or self._watching)

    @property
    def quiet(self) -> bool:
        """Whether the rules can fire only at a closing gripper (nothing held under noise, no
        object a stick could catch): then a step without a closing gripper changes nothing."""
        return not self._active

    def kinematics(self) -> None:
        """Bring site and body positions up to date (after `apply_rules`)."""
        if not self.fresh:
            mujoco.mj_kinematics(self.model, self.data)
            self.fresh = True

    def _hold(self, k: int) -> None:
        """Place stick k as the grasp rule dictates, moving with the hand: its handle at the hand,
        oriented along the last segment (the weld's relpose in the last link's frame), turned
        by noise * pi * N(0, 1) rad about the last arm joint's axis when the noise is on (in 2-D
        that is the paper's angle noise; in 3-D it turns the stick in the arm's plane)."""
        m, d, dim = self.model, self.data, self.dim
        link = d.xquat[self.link].copy()
        quat = quat_multiply(link, self.grasp_quat[k])
        if self.noise:
            angle = np.pi * self.noise * self.rng.standard_normal()
            quat = quat_multiply(axis_turn(d.xaxis[self.noise_joint], angle), quat)
        mujoco.mj_jacSite(m, d, self._jacp, self._jacr, self.hand)
        velocity = self._jacp @ d.qvel
        omega = self._jacr @ d.qvel
        rotation = quat_matrix(quat)
        hand = d.site_xpos[self.hand]
        origin = hand - rotation @ self.handle_offset[k]
        origin_velocity = velocity + cross(omega, origin - hand)
        self.sticks[k].place(d, origin[:dim], quat, origin_velocity[:dim], omega)
        m.eq_data[self.grasp_eq[k], 6:10] = quat_multiply(quat_conjugate(link), quat)
        carried = np.flatnonzero(self.caught & (self.object_stick == k))
        if carried.size:
            end = origin + rotation @ self.end_offset[k]
            end_velocity = velocity + cross(omega, end - hand)
            for j in carried:
                self.object_bodies[j].place(d, end[:dim], velocity=end_velocity[:dim])

    def _carry(self, j: int) -> None:
        """Place object j at the end of its stick, moving with it."""
        m, d = self.model, self.data
        end_site = self.stick_ends[self.object_stick[j]]
        mujoco.mj_jacSite(m, d, self._jacp, self._jacr, end_site)
        self.object_bodies[j].place(
            d, d.site_xpos[end_site, : self.dim].copy(), velocity=(self._jacp @ d.qvel)[: self.dim]
        )

    def check(self, what: str = "the movement") -> None:
        """Raise `SimulationError` if MuJoCo warned or the state is not finite."""
        d = self.data
        counts = d.warning.number
        if counts.any() or not (np.isfinite(d.qpos).all() and np.isfinite(d.qvel).all()):
            raised = [WARNINGS[i] for i in np.flatnonzero(counts[: len(WARNINGS)])]
            raise SimulationError(
                f"the MuJoCo simulation blew up during {what} (warnings: "
                f"{', '.join(raised) or 'none'}; non-finite state: "
                f"{not np.isfinite(d.qpos).all()}); no result is returned. Try a smaller "
                f"timestep or a softer solref."
            )

    # -- kinematic poses (rendering) --------------------------------------------------------
    def set_pose(
        self,
        joints: Any,
        gripper: float,
        handles: dict[str, Any],
        ends: dict[str, Any],
        objects: dict[str, Any],
        animals: dict[str, Any],
    ) -> None:
        """Pose the model kinematically (no physics): arm joints (n,) units of pi, gripper state,
        stick handles / ends {name: (dim,)}, objects {name: (dim,)}, animals {name: (dim,)}.

        A stick is turned from its rest orientation by the shortest turn onto its handle -> end
        direction (its roll about its own axis, invisible, is not recorded)."""
        m, d, dim = self.model, self.data, self.dim
        d.qpos[self.joint_qpos] = np.pi * np.asarray(joints)
        d.qpos[self.finger_qpos] = self.finger_open if gripper >= 0 else self.finger_closed
        for k, (stick, body) in enumerate(zip(self.scene.sticks, self.sticks, strict=True)):
            rest = quat_matrix(body.rest_quat)
            along = rest @ (self.end_offset[k] - self.handle_offset[k])
            along /= np.linalg.norm(along)
            direction = padded(np.asarray(ends[stick.name]) - np.asarray(handles[stick.name]), dim)
            direction /= np.linalg.norm(direction)
            quat = quat_multiply(turn_between(along, direction, rest[:, 2]), body.rest_quat)
            origin = padded(handles[stick.name], dim) - quat_matrix(quat) @ self.handle_offset[k]
            body.place(d, origin[:dim], quat)
        for item, body in zip(self.objects, self.object_bodies, strict=True):
            body.place(d, objects[item.name])
        for animal, mocap in zip(self.scene.animals, self.animals, strict=True):
            d.mocap_pos[mocap, :dim] = animals[animal.name]
        mujoco.mj_kinematics(m, d)
