"""The speed-limited servo compiled: `macob.envs.physics.step_servo`'s loop, the table test and
the ramp length in numba, each bit-identical to its numpy form (tests/test_envs_ramp.py).

A control step under the speed limit runs one physics step per servo aim (hundreds per 3-D
movement), and `step_servo` spends about as long in Python per step as MuJoCo does in
`mj_step`. `Ramp.step` (one `Ramp` per world) runs the same loop, the same arithmetic in the
same order (the aims of `macob.envs.physics.servo_aims`; lead = aim - q; ahead = the sum over
joints, in order, of |lead_i| radii_i; lead scaled by reach / ahead when ahead > reach; ctrl =
q + lead), in a numba kernel that calls the `mj_step` of the libmujoco the `mujoco` package
loaded (the same library, resolved by name), on the model's and data's own memory
(`MjModel._address`, `MjData._address`), without Python per physics step. `near_verdict` and
`ramp_steps` decide `TableClearance.near` and `servo_steps` where rounding cannot matter (a
margin of 1e-9) and leave the rest to numpy, whose sums they need not reproduce.

MuJoCo's warnings (a blow-up) are counted in `mjData.warning` as before and raised by the
caller's `ToolWorld.check`; a MuJoCo *error* (a bug, not a state: e.g. an arena overflow)
inside the kernel ends the process instead of raising, since no Python frame is there to
receive it.
"""

from __future__ import annotations

from pathlib import Path

import llvmlite.binding as llvm
import mujoco
import numba
import numpy as np
from numba import types


def _load_libmujoco() -> bool:
    """Make the libmujoco shared library inside the installed `mujoco` package known to the
    compiled kernels; False when it is not there or does not load (then `LOADED` is False and
    the servo runs the readable `step_servo`: `macob.envs.servo`)."""
    here = Path(mujoco.__file__).parent
    found = sorted(here.glob("libmujoco.so*")) or sorted(here.glob("libmujoco*.dylib"))
    if not found or not hasattr(mujoco.MjModel, "_address"):
        return False
    try:
        llvm.load_library_permanently(str(found[0]))
    except RuntimeError:
        return False
    return True


LOADED = _load_libmujoco()
_mj_step = types.ExternalFunction("mj_step", types.void(types.uintp, types.uintp))


@numba.njit(cache=True)
def _ramp(
    model: int,
    data: int,
    start: np.ndarray,
    jump: np.ndarray,
    lag: np.ndarray,
    steps: int,
    first: int,
    last: int,
    timestep: float,
    qpos: np.ndarray,
    ctrl: np.ndarray,
    joints: np.ndarray,
    controls: np.ndarray,
    radii: np.ndarray,
    reach: float,
) -> None:  # pragma: no cover (compiled; its Python body is `step_servo`'s loop)
    """Physics steps [first, last) of a ramp of `steps` from `start` by `jump` (n_joints,) rad
    (servo lag (n_joints,) s): one `mj_step` each, the servo's ctrl set before it from its aim
    (`servo_aims`' arithmetic, in its order) and the joints' qpos (addresses `joints`,
    `controls`: (n_joints,) int64)."""
    n = joints.shape[0]
    feed = np.empty(n)
    for i in range(n):
        feed[i] = lag[i] * jump[i] / (steps * timestep)
    q = np.empty(n)
    lead = np.empty(n)
    for k in range(first + 1, last + 1):
        fraction = k / steps
        ahead = 0.0
        for i in range(n):
            q[i] = qpos[joints[i]]
            lead[i] = (start[i] + fraction * jump[i]) + feed[i] - q[i]
            ahead += abs(lead[i]) * radii[i]
        if ahead > reach:
            scale = reach / ahead
            for i in range(n):
                lead[i] *= scale
        for i in range(n):
            ctrl[controls[i]] = q[i] + lead[i]
        _mj_step(model, data)  # type: ignore[call-overload]


class Ramp:
    """The compiled speed-limited control steps of one world: its model, data, servo actuators
    and the qpos addresses of its arm joints (`ToolWorld.servo`, `ToolWorld.joint_qpos`), the
    servo's lag kv / kp (s) read from the model's gains once, here."""

    def __init__(
        self, model: mujoco.MjModel, data: mujoco.MjData, servo: np.ndarray, joint_qpos: np.ndarray
    ) -> None:
        self.model, self.data = model, data
        self.servo, self.joint_qpos = servo, joint_qpos
        self._lag = -model.actuator_biasprm[servo, 2] / model.actuator_gainprm[servo, 0]
        self._joints = np.asarray(joint_qpos, dtype=np.int64)
        self._controls = np.asarray(servo, dtype=np.int64)
        self._timestep = float(model.opt.timestep)

    def step(
        self, plan: tuple, radii: np.ndarray, reach: float, first: int = 0, last: int | None = None
    ) -> None:
        """`macob.envs.physics.step_servo` of this world (same plan, radii, reach, steps
        [first, last)), bit for bit."""
        start, target, steps = plan
        start = np.asarray(start, dtype=float)
        _ramp(
            self.model._address,
            self.data._address,
            start,
            np.asarray(target, dtype=float) - start,
            self._lag,
            int(steps),
            int(first),
            int(steps if last is None else last),
            self._timestep,
            self.data.qpos,
            self.data.ctrl,
            self._joints,
            self._controls,
            np.ascontiguousarray(radii, dtype=float),
            float(reach),
        )


# how close (relative) to an integer the compiled ramp length may come before numpy decides
STEPS_MARGIN = 1e-9


@numba.njit(cache=True)
def ramp_steps(
    jump: np.ndarray, radii: np.ndarray, speed_limit: float, timestep: float, substeps: int
) -> int:  # pragma: no cover (compiled; `macob.envs.physics.servo_steps` is its readable form)
    """`servo_steps` of one control step (jump (n_joints,) rad, radii (n_joints,) m) where
    rounding cannot matter: max(ceil(q), substeps) for q = sum_i |jump_i| radii_i /
    (speed_limit * timestep), or -1 (undecided: q within STEPS_MARGIN q of an integer, where
    the order of the sum could move the ceiling; numpy's `servo_steps` decides)."""
    bound = 0.0
    for i in range(jump.shape[0]):
        bound += abs(jump[i]) * radii[i]
    q = bound / (speed_limit * timestep)
    ceiling = np.ceil(q)
    tol = STEPS_MARGIN * max(q, 1.0)
    if ceiling - q < tol or q - (ceiling - 1.0) < tol:
        return -1
    return max(int(ceiling), substeps)


# |clearance - bound| (m) beyond which the compiled sums decide `TableClearance.near` for sure:
# both sides are sums of a few products of O(1) m and rad, whose rounding (any order) is < 1e-14
NEAR_MARGIN = 1e-9


@numba.njit(cache=True)
def near_verdict(
    xpos: np.ndarray,
    xmat: np.ndarray,
    bodies: np.ndarray,
    local: np.ndarray,
    margin: np.ndarray,
    top: float,
    radii: np.ndarray,
    jump: np.ndarray,
    scale: float,
    slack: float,
) -> int:  # pragma: no cover (compiled; `TableClearance.near` is its readable form)
    """`TableClearance.near` decided where rounding cannot matter: 1 when a point's clearance
    is below scale * (radii @ |jump|) + slack by more than NEAR_MARGIN, else 0 when every
    point's is above it by more than NEAR_MARGIN, else -1 (undecided: a clearance within
    NEAR_MARGIN of its bound, left to numpy's sums). xpos (nbody, 3), xmat (nbody, 9): the
    data's; bodies (n_points,) int64, local (n_points, 3) m, margin (n_points,) m, radii
    (n_points, n_joints) m / rad, jump (n_joints,) rad."""
    undecided = False
    for p in range(bodies.shape[0]):
        b = bodies[p]
        z = xpos[b, 2] + (
            xmat[b, 6] * local[p, 0] + xmat[b, 7] * local[p, 1] + xmat[b, 8] * local[p, 2]
        )
        lowered = 0.0
        for i in range(jump.shape[0]):
            lowered += radii[p, i] * abs(jump[i])
        gap = (z - margin[p] - top) - (scale * lowered + slack)
        if gap <= -NEAR_MARGIN:
            return 1
        if gap <= NEAR_MARGIN:
            undecided = True
    return -1 if undecided else 0
