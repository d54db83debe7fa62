"""The contact simulation of the MuJoCo world: tools act through contacts and forces
(`make_env("mujoco-contact")`, `make_env("mujoco-3d-contact")`).

Same motor space, sensory layout and explorers as "mujoco"; the scenes are
`models/tool_arm_2d_contact.xml` and `models/tool_arm_3d_contact.xml` (their headers say what
collides with what). Per control step (one of the 50 DMP samples):

1. `ToolWorld.control`: servo targets, gripper, release of a held stick on a gripper change;
2. `ContactRules.pull`: each magnetic object within `magnet_range` of the magnetic stick's end
   is pulled towards it with magnet_force * (1 - distance / magnet_range) N (`qfrc_applied`,
   the opposite force on the stick at its end), for the whole control step;
3. `substeps` physics steps: contacts push sticks and objects, which slide with friction;
   under the speed limit (from the movement's first grasp on; in 3-D also near the table) the
   servo targets ramp over `servo_steps` physics steps instead (no arm point, nor a held
   stick's end, faster than `speed_limit`), steps 2 and 5 repeated every `substeps` of them;
4. `ToolWorld.apply_rules`: the grasp weld (the gripper closing within tolerance of a stick's
   handle, wherever it is now); no object rule fires (the scenes' object tolerances are 0);
5. `ContactRules.stick`: a hook-and-loop object touching the hook-and-loop stick's tip geom is
   connected to the stick at the contact point (`attach_<name>`, `mjData.eq_active`) until the
   reset.

An item reports its scene rest position until its joints have moved by more than `REST_ATOL`
from the reset state (the 3-D bodies resting on the table move by less), then its simulated
position. When no stick can be grasped nothing but the arm moves (the objects lie beyond the
hand's reach, no magnetic object is within range of the magnetic stick's rest end, nothing
touches at rest: checked when the environment is built), so a movement starts on the arm-only
model (`MujocoEnv.run_arm`); one whose simulated hand closes the gripper near a stick's rest
handle is run again from its start on the whole contact model (`run_contact`), so every outcome
is that model's simulation of the whole movement (to rounding: the arm moves the same in both
models until it grasps). The models come from `compile_contact_models`: as in the rule-based
worlds the fingers are frozen on the last link (their boxes collide with objects), but MuJoCo's
islands stay on (the 3-D scene's resting sticks and objects sleep until something wakes them).
A blow-up raises `SimulationError`. Frames show the simulated state, contacts and all.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import mujoco
import numpy as np

from macob.dmp import N_STEPS
from macob.envs.base import Backend
from macob.envs.contact_rules import ContactRules
from macob.envs.models import compile_contact_models
from macob.envs.mujoco import MujocoEnv, SimulationError
from macob.envs.physics import PhysicsSettings, hand_reach
from macob.envs.prefix import Outcome
from macob.envs.render import Offscreen
from macob.scene import Scene

if TYPE_CHECKING:  # (a world's simulation is built by its environment)
    from macob.envs.world import ToolWorld

REST_ATOL = 1e-5  # joint displacement (m or rad) below which an item reports its rest position


def _body_dofs(model: mujoco.MjModel, body: int) -> tuple[np.ndarray, np.ndarray]:
    """qpos and qvel addresses of a body's joints."""
    qpos: list[int] = []
    qvel: list[int] = []
    sizes = {mujoco.mjtJoint.mjJNT_FREE: (7, 6), mujoco.mjtJoint.mjJNT_BALL: (4, 3)}
    for j in range(model.body_jntadr[body], model.body_jntadr[body] + model.body_jntnum[body]):
        nq, nv = sizes.get(model.jnt_type[j], (1, 1))
        qpos.extend(range(model.jnt_qposadr[j], model.jnt_qposadr[j] + nq))
        qvel.extend(range(model.jnt_dofadr[j], model.jnt_dofadr[j] + nv))
    return np.array(qpos, dtype=int), np.array(qvel, dtype=int)


class ContactSimulation:
    """The contact run of a contact MuJoCo world (see the module docstring), on the
    environment's whole model (`env.model`, `env.data`, `env.world`).

    env: the `MujocoEnv` it simulates for; its scene must be a contact scene (one with
    `magnet_range` and `magnet_force` numerics and a `<stick>_tip` geom on the hook-and-loop
    stick). `rules` are its magnet and hook-and-loop forces; `worlds` is empty (it runs on the
    environment's own world).
    """

    tools_touch = True  # (the speed limit binds from a movement's first grasp on)

    @staticmethod
    def compile(scene: Scene, physics: PhysicsSettings) -> tuple[mujoco.MjModel, mujoco.MjModel]:
        """The contact scene's simulated model and its arm-only copy (islands on)."""
        return compile_contact_models(scene, physics)

    def __init__(self, env: MujocoEnv) -> None:
        self.env = env
        scene, m = env.scene, env.model
        self.worlds: tuple[ToolWorld, ...] = ()
        self.rules = ContactRules(scene, m, env.data)
        bodies = {
            item: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, item)
            for item in [s.name for s in scene.sticks] + [o.name for o in scene.objects]
        }
        self._items = [(name, body, *_body_dofs(m, body)) for name, body in bodies.items()]
        self._reset_qpos = env.data.qpos.copy()
        self._end_site = {s.name: env.world.stick_ends[k] for k, s in enumerate(scene.sticks)}
        self._rest_at = {s.name: s.end for s in scene.sticks} | {
            o.name: o.position for o in scene.objects
        }
        self._check_quiet_rest()

    def _check_quiet_rest(self) -> None:
        """Refuse a scene where something but the arm could move without a grasp."""
        env = self.env
        m, d, scene = env.model, env.data, env.scene
        self.reset_physics()
        mujoco.mj_forward(m, d)
        fixed = m.body_weldid[m.geom_bodyid] == 0  # geoms of the world (table, statics)
        pairs = [
            (m.geom(c.geom[0]).name, m.geom(c.geom[1]).name)
            for c in d.contact[: d.ncon]
            if not fixed[c.geom].any()
        ]
        if pairs:
            raise ValueError(f"{scene.path.name}: movable items touch at rest: {pairs}")
        self.rules.pull()
        if self.rules.pulling:
            raise ValueError(
                f"{scene.path.name}: a magnetic object is within magnet_range of "
                f"the magnetic stick's rest end"
            )
        base = _padded3(scene.arm.base)
        reach = sum(scene.arm.lengths) + hand_reach(m, d, env.world.hand)
        for o in scene.objects:
            body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, o.name)
            near = min(
                _box_distance(m, d, g, base)
                for g in range(m.body_geomadr[body], m.body_geomadr[body] + m.body_geomnum[body])
            )
            if near <= reach:
                raise ValueError(
                    f"{scene.path.name}: {o.name} at rest is within the hand's "
                    f"reach ({near:.3f} <= {reach:.3f} m)"
                )
        self.reset_physics()

    def config(self) -> dict[str, Any]:
        """What the strategy adds to the environment's record: the magnet's range (m) and
        force (N)."""
        return {"magnet_range": self.rules.range, "magnet_force": self.rules.force}

    def reset_physics(self) -> None:
        """The full model at rest: no grasp, nothing stuck, no magnet force."""
        # mj_resetData first: neither the solver's warm start nor the bodies' sleep state is
        # part of the state `ToolWorld.reset` restores, and a movement must not depend on the
        # ones before it
        env = self.env
        mujoco.mj_resetData(env.model, env.data)
        env.world.reset()
        self.rules.reset()
        self._last_target = np.zeros(len(env.scene.arm.joints) + 1)  # (the rest pose)

    def control_step(self, target: np.ndarray) -> None:
        """One control step on the full model: target (n_joints + 1,) in [-1, 1] (units of pi,
        the gripper last); servo targets and releases, the magnet's forces, the physics
        substeps, the grasp rule, hook-and-loop sticking. Under the speed limit (from the
        start in 3-D, from the first grasp in 2-D) the servo targets ramp from the previous
        step's over `servo_steps` physics steps, the magnet's forces are set and hook-and-loop
        contacts read every `substeps` of them."""
        env = self.env
        world, m, d, servo = env.world, env.model, env.data, env.servo
        world.control(target)
        world.kinematics()
        last, self._last_target = self._last_target, np.asarray(target, dtype=float)
        held = bool(world.held.any())
        if not servo.limited(world, self._last_target):
            self.rules.pull()
            mujoco.mj_step(m, d, env.physics.substeps)
            world.apply_rules()
            self.rules.stick()
            return
        plan = servo.plan(np.vstack([last, target]), 1, held)
        k = env.physics.substeps
        for first in range(0, plan[2], k):
            if first:
                mujoco.mj_kinematics(m, d)
            self.rules.pull()
            servo.step(world, plan, held, first, min(first + k, plan[2]))
            self.rules.stick()
        world.apply_rules()

    def run(self, targets: np.ndarray, keep: list[bool]) -> Outcome:
        """One movement (targets (N_STEPS, n_joints + 1)) recorded at the steps marked in
        `keep`: on the arm-only model, or, when it grasps a stick, on the contact model from
        its start (the arm-only prefix only found the grasp)."""
        prefix = self.env.run_arm(targets, keep)
        return prefix.outcome() if prefix.done else self.run_contact(targets, keep)

    def run_contact(
        self,
        targets: np.ndarray,
        keep: list[bool],
        walk: np.ndarray | None = None,
        log: list | None = None,
    ) -> Outcome:
        """Whole movement on the contact model with contacts, the magnet and the grasp rule:
        hand (n, dim), {moved item: (n, dim)}, {stick: handle (n, dim)}, joints (n, n_joints)
        at the control steps marked in `keep` (N_STEPS bools); `walk` (N_STEPS, n_animals,
        dim) places the animals (they collide with nothing: only frames show them), `log`
        collects (qpos, mocap_pos) per step."""
        env = self.env
        world, d = env.world, env.data
        self.reset_physics()
        dim = env.scene.dim
        n = sum(keep)
        hand = np.empty((n, dim))
        joints = np.empty((n, len(env.scene.arm.joints)))
        tracks = {name: np.empty((n, dim)) for name, *_ in self._items}
        handles = {s.name: np.empty((n, dim)) for s in env.scene.sticks}
        moved_at: dict[str, int] = {}
        ends = self._end_site
        j = 0
        for t in range(N_STEPS):
            if walk is not None:
                d.mocap_pos[world.animals, :dim] = walk[t]
            self.control_step(targets[t])
            if log is not None:
                log.append((d.qpos.copy(), d.mocap_pos.copy()))
            if not keep[t]:
                continue
            world.kinematics()
            hand[j] = d.site_xpos[world.hand, :dim]
            joints[j] = d.qpos[world.joint_qpos] / np.pi
            for name, body, qpos, _ in self._items:
                if (
                    name not in moved_at
                    and np.abs(d.qpos[qpos] - self._reset_qpos[qpos]).max() > REST_ATOL
                ):
                    moved_at[name] = j
                if name in ends:
                    tracks[name][j] = d.site_xpos[ends[name], :dim]
                else:
                    tracks[name][j] = d.xpos[body, :dim]
            for s, stick in enumerate(env.scene.sticks):
                handles[stick.name][j] = d.site_xpos[world.stick_handles[s], :dim]
            j += 1
        world.check("a movement")
        moved = {}
        for name, first in moved_at.items():
            tracks[name][:first] = self._rest_at[name]
            moved[name] = tracks[name]
        for name, track in handles.items():
            track[: moved_at.get(name, n)] = env.rest_handles[name]
        return hand, moved, handles, joints

    def frames(
        self, m: np.ndarray, size: tuple[int, int], camera: str | None, steps: Sequence[int] | None
    ) -> np.ndarray:
        """Frames (n, height, width, 3) uint8 of one clipped command's simulated state (the
        full model, contacts and all) at the control steps `steps` (None: all)."""
        env = self.env
        targets = env.targets(m[None])[0]
        log: list = []
        try:
            self.run_contact(targets, [True] * N_STEPS, env.walk(), log)
        except SimulationError as error:
            raise SimulationError(f"{error} Motor command: {m.tolist()}") from None
        data = mujoco.MjData(env.model)
        renderer = Offscreen(
            env.model,
            tuple(int(v) for v in size),
            camera=env.scene.camera if camera is None else camera,
        )
        frames = []
        for t in range(N_STEPS) if steps is None else steps:
            data.qpos[:], data.mocap_pos[:] = log[t]
            mujoco.mj_kinematics(env.model, data)
            mujoco.mj_camlight(env.model, data)
            frames.append(renderer.render(data))
        renderer.close()
        return np.stack(frames)


def _box_distance(m: mujoco.MjModel, d: mujoco.MjData, geom: int, point: np.ndarray) -> float:
    """Distance (m) from a point (3,) to a geom: exact for a box, else to its bounding sphere."""
    if m.geom_type[geom] != mujoco.mjtGeom.mjGEOM_BOX:
        return float(np.linalg.norm(point - d.geom_xpos[geom]) - m.geom_rbound[geom])
    local = d.geom_xmat[geom].reshape(3, 3).T @ (point - d.geom_xpos[geom])
    return float(np.linalg.norm(local - np.clip(local, -m.geom_size[geom], m.geom_size[geom])))


def _padded3(vector: Any) -> np.ndarray:
    out = np.zeros(3)
    out[: len(vector)] = vector
    return out


CONTACT = Backend(
    name="mujoco-contact",
    scene="tool_arm_2d_contact",
    environment=MujocoEnv,
    simulation=ContactSimulation,
    semantics={2: 2},
)
CONTACT_3D = Backend(
    name="mujoco-3d-contact",
    scene="tool_arm_3d_contact",
    environment=MujocoEnv,
    simulation=ContactSimulation,
    semantics={3: 2},
)
# (the names of the worlds' classes before the registry: each builds its world)
ContactEnv, Contact3DEnv = CONTACT, CONTACT_3D
