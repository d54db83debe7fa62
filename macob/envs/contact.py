"""The contact-physics variant of the MuJoCo world: tools act through contacts and forces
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
model as in "mujoco" (`MujocoEnv._run`); one whose simulated hand closes the gripper near a
stick's rest handle is run again from its start on the whole contact model (`_run_tools`), so
every outcome is that model's simulation of the whole movement (to rounding: the arm moves the
same in both models until it grasps). The models come from `compile_contact_models`: as in the
rule-based worlds the fingers are frozen on the last link (their boxes collide with objects), but
MuJoCo's islands stay on (the 3-D scene's resting sticks and objects sleep until something wakes
them). A blow-up raises `SimulationError`.
"""

from __future__ import annotations

from pathlib import Path

import imageio.v2 as imageio
import mujoco
import numpy as np

from macob.atomic import write_with
from macob.dmp import DEFAULT_VARIANT, N_STEPS
from macob.envs.mujoco import MujocoEnv, SimulationError
from macob.envs.physics import compile_contact_models, hand_reach
from macob.envs.render import VIDEO_SUFFIXES, Offscreen, write_video
from macob.envs.world import ToolWorld
from macob.scene import Scene, load_scene

BOND_TIMESTEPS = 2.0   # solref time constant of a hook-and-loop bond, in physics timesteps
REST_ATOL = 1e-5   # joint displacement (m or rad) below which an item reports its rest position


def _numeric(model: mujoco.MjModel, name: str) -> float:
    i = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_NUMERIC, name)
    if i < 0:
        raise ValueError(f"the contact scene needs <numeric name={name!r}> in <custom>")
    return float(model.numeric_data[model.numeric_adr[i]])


def _body_dofs(model: mujoco.MjModel, body: int) -> tuple[np.ndarray, np.ndarray]:
    """qpos and qvel addresses of a body's joints."""
    qpos, qvel = [], []
    sizes = {mujoco.mjtJoint.mjJNT_FREE: (7, 6), mujoco.mjtJoint.mjJNT_BALL: (4, 3)}
    for j in range(model.body_jntadr[body], model.body_jntadr[body] + model.body_jntnum[body]):
        nq, nv = sizes.get(model.jnt_type[j], (1, 1))
        qpos.extend(range(model.jnt_qposadr[j], model.jnt_qposadr[j] + nq))
        qvel.extend(range(model.jnt_dofadr[j], model.jnt_dofadr[j] + nv))
    return np.array(qpos, dtype=int), np.array(qvel, dtype=int)


class ContactRules:
    """Magnet forces and hook-and-loop adhesion of a contact scene, on a world's model / data.

    Magnetic objects are pulled by the end of the scene's magnetic stick (range m, force N from
    the scene's `magnet_range` and `magnet_force` numerics); hook-and-loop objects stick where
    they touch the hook-and-loop stick's `<stick>_tip` geom through their `attach_<name>`
    connect (body1 the stick, body2 the object).
    """

    def __init__(self, scene: Scene, model: mujoco.MjModel, data: mujoco.MjData):
        obj = mujoco.mjtObj
        self.model, self.data = model, data
        self.range = _numeric(model, "magnet_range")
        self.force = _numeric(model, "magnet_force")
        if not (self.range > 0 and self.force >= 0):
            raise ValueError(f"magnet_range must be > 0 and magnet_force >= 0, got "
                             f"{self.range} and {self.force}")
        self.range2 = self.range ** 2
        self._zero = np.zeros(3)
        magnet, hook = scene.stick_of_kind("magnetic"), scene.stick_of_kind("hookloop")
        self.magnet = mujoco.mj_name2id(model, obj.mjOBJ_BODY, magnet.name)
        self.magnet_end = mujoco.mj_name2id(model, obj.mjOBJ_SITE, f"{magnet.name}_end")
        self.magnetic = np.array([mujoco.mj_name2id(model, obj.mjOBJ_BODY, o.name)
                                  for o in scene.objects if o.kind == "magnetic"], dtype=int)
        self.hook = mujoco.mj_name2id(model, obj.mjOBJ_BODY, hook.name)
        self.hook_tip = mujoco.mj_name2id(model, obj.mjOBJ_GEOM, f"{hook.name}_tip")
        if self.hook_tip < 0:
            raise ValueError(f"the contact scene needs a geom named {hook.name}_tip")
        loops = [o for o in scene.objects if o.kind == "hookloop"]
        self.loop_bodies = np.array([mujoco.mj_name2id(model, obj.mjOBJ_BODY, o.name)
                                     for o in loops], dtype=int)
        self.loop_eq = np.array([mujoco.mj_name2id(model, obj.mjOBJ_EQUALITY, f"attach_{o.name}")
                                 for o in loops], dtype=int)
        if (self.loop_eq < 0).any():
            raise ValueError("every hook-and-loop object needs an `attach_<name>` connect")
        for eq, body in zip(self.loop_eq, self.loop_bodies, strict=True):
            if model.eq_type[eq] != mujoco.mjtEq.mjEQ_CONNECT or \
                    (model.eq_obj1id[eq], model.eq_obj2id[eq]) != (self.hook, body):
                raise ValueError(f"{model.equality(eq).name} must connect the hook-and-loop "
                                 f"stick (body1) and its object (body2)")
        self.loop_of_geom = {int(g): k for k, b in enumerate(self.loop_bodies)
                             for g in range(model.body_geomadr[b],
                                            model.body_geomadr[b] + model.body_geomnum[b])}
        self._eq_data = model.eq_data[self.loop_eq].copy()
        # a hook-and-loop bond joins two light free bodies (5 g, armature 1e-3): near-rigid
        # (the grasp welds' h / 40) it blows up when the pair is struck; 2 h is stable
        model.eq_solref[self.loop_eq] = (BOND_TIMESTEPS * model.opt.timestep, 1.0)
        self.reset()

    def reset(self):
        """No force, nothing stuck (the connects' anchors back to the model's)."""
        self.model.eq_data[self.loop_eq] = self._eq_data
        self.data.eq_active[self.loop_eq] = 0
        self.data.qfrc_applied[:] = 0.0
        self.stuck = np.zeros(len(self.loop_eq), dtype=bool)
        self.pulling = False

    def pull(self):
        """Set the magnet's forces for the coming physics steps (positions must be current)."""
        m, d = self.model, self.data
        if self.pulling:
            d.qfrc_applied[:] = 0.0
            self.pulling = False
        end = d.site_xpos[self.magnet_end]
        gap = end - d.xpos[self.magnetic]
        distance2 = (gap * gap).sum(axis=1)
        if not (distance2 < self.range2).any():
            return
        for k in np.flatnonzero((distance2 < self.range2) & (distance2 > 0.0)):
            distance = np.sqrt(distance2[k])
            force = self.force * (1.0 - distance / self.range) * gap[k] / distance
            body = int(self.magnetic[k])
            mujoco.mj_applyFT(m, d, force, self._zero, d.xpos[body], body, d.qfrc_applied)
            mujoco.mj_applyFT(m, d, -force, self._zero, end, self.magnet, d.qfrc_applied)
            self.pulling = True

    def stick(self) -> bool:
        """Connect every free hook-and-loop object touching the hook tip (at the contact point,
        from the last physics step's contacts); True if one was connected."""
        m, d = self.model, self.data
        stuck = False
        for c in range(d.ncon):
            contact = d.contact[c]
            geoms = int(contact.geom[0]), int(contact.geom[1])
            if self.hook_tip not in geoms:
                continue
            k = self.loop_of_geom.get(geoms[1] if geoms[0] == self.hook_tip else geoms[0])
            if k is None or self.stuck[k]:
                continue
            point = contact.pos
            eq, body = self.loop_eq[k], self.loop_bodies[k]
            m.eq_data[eq, 0:3] = d.xmat[self.hook].reshape(3, 3).T @ (point - d.xpos[self.hook])
            m.eq_data[eq, 3:6] = d.xmat[body].reshape(3, 3).T @ (point - d.xpos[body])
            d.eq_active[eq] = 1
            self.stuck[k] = stuck = True
        return stuck


class ContactEnv(MujocoEnv):
    """`make_env("mujoco-contact")`: the 2-D world with contact physics (pushing, magnets as a
    force law, hook-and-loop sticking on contact); the same interface, motor space (12) and
    sensory layout (93) as "mujoco".

    noise, seed, dmp and the physics settings as in `MujocoEnv`; scene: a contact scene (one
    with `magnet_range` and `magnet_force` numerics and a `<stick>_tip` geom on the
    hook-and-loop stick), default `tool_arm_2d_contact`.
    """

    name = "mujoco-contact"
    default_scene = "tool_arm_2d_contact"
    space_dims = (2,)
    tools_touch = True

    def __init__(self, noise: float = 0.0, seed=None, dmp: str = DEFAULT_VARIANT,
                 scene: Scene | str | None = None, **physics):
        scene = self.default_scene if scene is None else scene
        scene = scene if isinstance(scene, Scene) else load_scene(scene)
        super().__init__(noise=noise, seed=seed, dmp=dmp, scene=scene, **physics)
        self.rules = ContactRules(scene, self.model, self.data)
        m = self.model
        bodies = {item: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, item)
                  for item in [s.name for s in scene.sticks] + [o.name for o in scene.objects]}
        self._items = [(name, body, *_body_dofs(m, body)) for name, body in bodies.items()]
        self._reset_qpos = self.data.qpos.copy()
        self._end_site = {s.name: self.world.stick_ends[k] for k, s in enumerate(scene.sticks)}
        self._rest_at = {s.name: s.end for s in scene.sticks} | \
            {o.name: o.position for o in scene.objects}
        self._check_quiet_rest()

    def _check_quiet_rest(self):
        """Refuse a scene where something but the arm could move without a grasp."""
        m, d, scene = self.model, self.data, self.scene
        self.reset_physics()
        mujoco.mj_forward(m, d)
        fixed = m.body_weldid[m.geom_bodyid] == 0   # geoms of the world (table, statics)
        pairs = [(m.geom(c.geom[0]).name, m.geom(c.geom[1]).name) for c in d.contact[:d.ncon]
                 if not fixed[c.geom].any()]
        if pairs:
            raise ValueError(f"{scene.path.name}: movable items touch at rest: {pairs}")
        self.rules.pull()
        if self.rules.pulling:
            raise ValueError(f"{scene.path.name}: a magnetic object is within magnet_range of "
                             f"the magnetic stick's rest end")
        base = _padded3(scene.arm.base)
        reach = sum(scene.arm.lengths) + hand_reach(m, d, self.world.hand)
        for o in scene.objects:
            body = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, o.name)
            near = min(_box_distance(m, d, g, base) for g in
                       range(m.body_geomadr[body], m.body_geomadr[body] + m.body_geomnum[body]))
            if near <= reach:
                raise ValueError(f"{scene.path.name}: {o.name} at rest is within the hand's "
                                 f"reach ({near:.3f} <= {reach:.3f} m)")
        self.reset_physics()

    def _compile_models(self, scene: Scene) -> tuple[mujoco.MjModel, mujoco.MjModel]:
        return compile_contact_models(scene, self.physics)

    def _tool_world(self, scene: Scene) -> ToolWorld:
        """The whole contact model's world: a movement that grasps runs there (`_run_tools`)."""
        return self.world

    def config(self) -> dict:
        return super().config() | {"magnet_range": self.rules.range,
                                   "magnet_force": self.rules.force}

    def reset_physics(self):
        """The full model at rest: no grasp, nothing stuck, no magnet force."""
        # mj_resetData first: neither the solver's warm start nor the bodies' sleep state is
        # part of the state `ToolWorld.reset` restores, and a movement must not depend on the
        # ones before it
        mujoco.mj_resetData(self.model, self.data)
        self.world.reset()
        self.rules.reset()
        self._last_target = np.zeros(len(self.scene.arm.joints) + 1)   # (the rest pose)

    def control_step(self, target: np.ndarray):
        """One control step on the full model: target (n_joints + 1,) in [-1, 1] (units of pi,
        the gripper last); servo targets and releases, the magnet's forces, the physics
        substeps, the grasp rule, hook-and-loop sticking. Under the speed limit (from the
        start in 3-D, from the first grasp in 2-D) the servo targets ramp from the previous
        step's over `servo_steps` physics steps, the magnet's forces are set and hook-and-loop
        contacts read every `substeps` of them."""
        world, m, d = self.world, self.model, self.data
        world.control(target)
        world.kinematics()
        last, self._last_target = self._last_target, np.asarray(target, dtype=float)
        held = bool(world.held.any())
        if not self._limited(world, self._last_target, held):
            self.rules.pull()
            mujoco.mj_step(m, d, self.physics.substeps)
            world.apply_rules()
            self.rules.stick()
            return
        plan = self._servo_plan(np.vstack([last, target]), 1, held)
        k = self.physics.substeps
        for first in range(0, plan[2], k):
            if first:
                mujoco.mj_kinematics(m, d)
            self.rules.pull()
            self._step_limited(world, plan, held, first, min(first + k, plan[2]))
            self.rules.stick()
        world.apply_rules()

    def _run_tools(self, targets: np.ndarray, keep: list, hand, joints, start, j, state):
        """A movement that grasps a stick: run again from its start on the contact model (the
        arm-only prefix only found the grasp)."""
        return self._run_contact(targets, keep)

    def _run_contact(self, targets: np.ndarray, keep: list, walk: np.ndarray | None = None,
                     log: list | None = None):
        """Whole movement on the contact model with contacts, the magnet and the grasp rule:
        hand (n, dim), {moved item: (n, dim)}, {stick: handle (n, dim)}, joints (n, n_joints)
        at the control steps marked in `keep` (N_STEPS bools); `walk` (N_STEPS, n_animals,
        dim) places the animals (they collide with nothing: only frames show them), `log`
        collects (qpos, mocap_pos) per step."""
        world, d = self.world, self.data
        self.reset_physics()
        dim = self._dim
        n = sum(keep)
        hand = np.empty((n, dim))
        joints = np.empty((n, len(self.scene.arm.joints)))
        tracks = {name: np.empty((n, dim)) for name, *_ in self._items}
        handles = {s.name: np.empty((n, dim)) for s in self.scene.sticks}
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
                if name not in moved_at and \
                        np.abs(d.qpos[qpos] - self._reset_qpos[qpos]).max() > REST_ATOL:
                    moved_at[name] = j
                if name in ends:
                    tracks[name][j] = d.site_xpos[ends[name], :dim]
                else:
                    tracks[name][j] = d.xpos[body, :dim]
            for s, stick in enumerate(self.scene.sticks):
                handles[stick.name][j] = d.site_xpos[world.stick_handles[s], :dim]
            j += 1
        world.check("a movement")
        moved = {}
        for name, first in moved_at.items():
            tracks[name][:first] = self._rest_at[name]
            moved[name] = tracks[name]
        for name, track in handles.items():
            track[:moved_at.get(name, n)] = self._rest_handles[name]
        return hand, moved, handles, joints

    # -- frames of the simulated state ------------------------------------------------------
    def render_frames(self, m, size=(480, 480), camera: str | None = None) -> np.ndarray:
        """Frames (50, height, width, 3) uint8 of one movement's simulated state (the full
        model, contacts and all); size is (width, height); camera: default the scene's."""
        m = self.check_motor(m, batch=False)
        targets = self.targets(m[None])[0]
        log: list = []
        try:
            self._run_contact(targets, [True] * N_STEPS, self._walk(), log)
        except SimulationError as error:
            raise SimulationError(f"{error} Motor command: {m.tolist()}") from None
        data = mujoco.MjData(self.model)
        renderer = Offscreen(self.model, tuple(int(v) for v in size),
                             camera=self.scene.camera if camera is None else camera)
        frames = []
        for qpos, mocap in log:
            data.qpos[:], data.mocap_pos[:] = qpos, mocap
            mujoco.mj_kinematics(self.model, data)
            mujoco.mj_camlight(self.model, data)
            frames.append(renderer.render(data))
        renderer.close()
        return np.stack(frames)

    def render_video(self, m, path, fps: float = 25, size=(480, 480), camera=None):
        """Write an .mp4 or .gif of one movement's simulated state, 50 frames."""
        if str(path).lower().endswith(VIDEO_SUFFIXES):
            return write_video(self.render_frames(m, size, camera), path, fps)
        raise ValueError(f"video path must end in {' or '.join(VIDEO_SUFFIXES)}, got {path!r}")

    def render_png(self, m, path, step: int = -1, size=(480, 480), camera=None) -> Path:
        """Write a PNG of one movement's simulated state at control step `step` (default the
        last), atomically."""
        path = Path(path)
        if path.suffix.lower() != ".png":
            raise ValueError(f"snapshot path must end in .png, got {path.name!r}")
        if not -N_STEPS <= step < N_STEPS:
            raise ValueError(f"step must be in [-{N_STEPS}, {N_STEPS - 1}], got {step}")
        frame = self.render_frames(m, size, camera)[step]
        return write_with(path, lambda tmp: imageio.imwrite(tmp, frame, format="PNG"))


class Contact3DEnv(ContactEnv):
    """`make_env("mujoco-3d-contact")`: the spatial world with contact physics (free objects
    on a table under gravity); motor space 15, the sensory layout of "mujoco-3d"."""

    name = "mujoco-3d-contact"
    default_scene = "tool_arm_3d_contact"
    space_dims = (3,)


def _box_distance(m: mujoco.MjModel, d: mujoco.MjData, geom: int, point: np.ndarray) -> float:
    """Distance (m) from a point (3,) to a geom: exact for a box, else to its bounding sphere."""
    if m.geom_type[geom] != mujoco.mjtGeom.mjGEOM_BOX:
        return float(np.linalg.norm(point - d.geom_xpos[geom]) - m.geom_rbound[geom])
    local = d.geom_xmat[geom].reshape(3, 3).T @ (point - d.geom_xpos[geom])
    return float(np.linalg.norm(local - np.clip(local, -m.geom_size[geom], m.geom_size[geom])))


def _padded3(vector) -> np.ndarray:
    out = np.zeros(3)
    out[:len(vector)] = vector
    return out
