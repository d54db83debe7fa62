"""The bodies of a MuJoCo tool world that the paper's rules place (sticks, objects), and the
quaternion arithmetic of placing them (MuJoCo's w, x, y, z convention)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from macob.envs.physics import name2id


def quat_multiply(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    out = np.empty(4)
    mujoco.mju_mulQuat(out, a, b)
    return out


def quat_conjugate(q: np.ndarray) -> np.ndarray:
    return np.array([q[0], -q[1], -q[2], -q[3]])


def quat_matrix(q: np.ndarray) -> np.ndarray:
    out = np.empty(9)
    mujoco.mju_quat2Mat(out, q)
    return out.reshape(3, 3)


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b of two (3,) vectors (cheaper than np.cross on single vectors)."""
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


def axis_turn(axis: np.ndarray, angle: float) -> np.ndarray:
    """The quaternion of a turn by `angle` (rad) about a unit `axis` (3,)."""
    out = np.empty(4)
    mujoco.mju_axisAngle2Quat(out, axis, angle)
    return out


def turn_between(a: np.ndarray, b: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """The shortest turn taking unit vector a (3,) onto unit vector b; for b = -a, half a turn
    about `normal` (a unit vector perpendicular to a)."""
    axis = cross(a, b)
    sine = np.linalg.norm(axis)
    if sine < 1e-12:
        return np.array([1.0, 0.0, 0.0, 0.0]) if a @ b > 0 else axis_turn(normal, np.pi)
    return axis_turn(axis / sine, float(np.arctan2(sine, a @ b)))


def padded(vector: Any, dim: int) -> np.ndarray:
    """A (dim,) world vector as (3,), zero beyond dim."""
    out = np.zeros(3)
    out[:dim] = vector
    return out


@dataclass
class Body:
    """A body of the world that moves through one slide per world coordinate (x, y[, z]) and,
    for a stick, turns through a hinge (2-D: about z) or a ball joint (3-D).

    The slides come first in the body, so their axes do not turn with it; the body hangs from
    the world body, so its world orientation is its rest orientation times the joint's turn.
    """

    body: int
    qpos: np.ndarray  # slide qpos addresses, (dim,)
    qvel: np.ndarray  # slide dof addresses, (dim,)
    rest: np.ndarray  # (dim,) rest position of the body origin
    rest_quat: np.ndarray  # (4,) rest orientation in the world
    inverse: np.ndarray  # (dim, dim): world displacement -> slide values
    turn: str | None  # None, "hinge" or "ball"
    turn_qpos: int = -1
    turn_qvel: int = -1
    axis: np.ndarray | None = None  # (3,) world axis of the hinge

    @classmethod
    def of(cls, model: mujoco.MjModel, data: mujoco.MjData, name: str, dim: int) -> Body:
        body = name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
        joints = list(
            range(model.body_jntadr[body], model.body_jntadr[body] + model.body_jntnum[body])
        )
        kinds = mujoco.mjtJoint
        slides = [j for j in joints if model.jnt_type[j] == kinds.mjJNT_SLIDE]
        turns = [
            j
            for j in joints
            if model.jnt_type[j] == kinds.mjJNT_HINGE or model.jnt_type[j] == kinds.mjJNT_BALL
        ]
        if (
            len(slides) != dim
            or len(turns) > 1
            or len(slides) + len(turns) != len(joints)
            or (turns and turns[0] < max(slides))
            or model.body_parentid[body] != 0
        ):
            names = [model.joint(j).name for j in joints]
            raise ValueError(
                f"body {name!r} must hang from the world body and move through "
                f"{dim} slide joints, then at most one hinge or ball joint; it has "
                f"{len(slides)} slides and the joints {names}"
            )
        turn = None
        if turns:
            turn = "hinge" if model.jnt_type[turns[0]] == kinds.mjJNT_HINGE else "ball"
        return cls(
            body=body,
            qpos=np.array([model.jnt_qposadr[j] for j in slides]),
            qvel=np.array([model.jnt_dofadr[j] for j in slides]),
            rest=data.xpos[body, :dim].copy(),
            rest_quat=data.xquat[body].copy(),
            inverse=np.linalg.inv(data.xaxis[slides, :dim].T),
            turn=turn,
            turn_qpos=int(model.jnt_qposadr[turns[0]]) if turns else -1,
            turn_qvel=int(model.jnt_dofadr[turns[0]]) if turns else -1,
            axis=data.xaxis[turns[0]].copy() if turn == "hinge" else None,
        )

    def place(
        self,
        data: mujoco.MjData,
        position: Any,
        quat: np.ndarray | None = None,
        velocity: Any = None,
        omega: Any = None,
    ) -> None:
        """Put the body origin at `position` (dim,), oriented as `quat` (4,, world; turning
        bodies only), moving at `velocity` (dim,) and turning at `omega` (3,, world, rad/s)."""
        data.qpos[self.qpos] = self.inverse @ (np.asarray(position) - self.rest)
        data.qvel[self.qvel] = 0.0 if velocity is None else self.inverse @ np.asarray(velocity)
        omega = np.zeros(3) if omega is None else np.asarray(omega)
        if self.turn == "hinge":
            assert quat is not None, "a turning body is placed with its orientation"
            turn = quat_multiply(quat, quat_conjugate(self.rest_quat))
            angle = 2.0 * np.arctan2(turn[1:] @ self.axis, turn[0])
            data.qpos[self.turn_qpos] = np.mod(angle + np.pi, 2.0 * np.pi) - np.pi
            data.qvel[self.turn_qvel] = omega @ self.axis
        elif self.turn == "ball":
            assert quat is not None, "a turning body is placed with its orientation"
            q, v = self.turn_qpos, self.turn_qvel
            data.qpos[q : q + 4] = quat_multiply(quat_conjugate(self.rest_quat), quat)
            data.qvel[v : v + 3] = quat_matrix(quat).T @ omega  # (a ball's is in its frame)

    def stop(self, data: mujoco.MjData) -> None:
        data.qvel[self.qvel] = 0.0
        if self.turn is not None:
            v = self.turn_qvel
            data.qvel[v : v + (1 if self.turn == "hinge" else 3)] = 0.0
