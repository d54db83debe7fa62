"""The forces of the contact worlds (`macob.envs.contact`): the magnet's pull and hook-and-loop
adhesion, on a contact scene's model and data.

Magnetic objects are pulled by the end of the scene's magnetic stick with
magnet_force * (1 - distance / magnet_range) N (`qfrc_applied`, the opposite force on the
stick at its end); a hook-and-loop object touching the hook-and-loop stick's tip geom is
connected to the stick at the contact point (`attach_<name>`, `mjData.eq_active`) until the
reset.
"""

from __future__ import annotations

import mujoco
import numpy as np

from macob.scene import Scene

BOND_TIMESTEPS = 2.0  # solref time constant of a hook-and-loop bond, in physics timesteps


def _numeric(model: mujoco.MjModel, name: str) -> float:
    i = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_NUMERIC, name)
    if i < 0:
        raise ValueError(f"the contact scene needs <numeric name={name!r}> in <custom>")
    return float(model.numeric_data[model.numeric_adr[i]])


class ContactRules:
    """Magnet forces and hook-and-loop adhesion of a contact scene, on a world's model / data.

    Magnetic objects are pulled by the end of the scene's magnetic stick (range m, force N from
    the scene's `magnet_range` and `magnet_force` numerics); hook-and-loop objects stick where
    they touch the hook-and-loop stick's `<stick>_tip` geom through their `attach_<name>`
    connect (body1 the stick, body2 the object).
    """

    def __init__(self, scene: Scene, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        obj = mujoco.mjtObj
        self.model, self.data = model, data
        self.range = _numeric(model, "magnet_range")
        self.force = _numeric(model, "magnet_force")
        if not (self.range > 0 and self.force >= 0):
            raise ValueError(
                f"magnet_range must be > 0 and magnet_force >= 0, got {self.range} and {self.force}"
            )
        self.range2 = self.range**2
        self._zero = np.zeros(3)
        magnet, hook = scene.stick_of_kind("magnetic"), scene.stick_of_kind("hookloop")
        self.magnet = mujoco.mj_name2id(model, obj.mjOBJ_BODY, magnet.name)
        self.magnet_end = mujoco.mj_name2id(model, obj.mjOBJ_SITE, f"{magnet.name}_end")
        self.magnetic = np.array(
            [
                mujoco.mj_name2id(model, obj.mjOBJ_BODY, o.name)
                for o in scene.objects
                if o.kind == "magnetic"
            ],
            dtype=int,
        )
        self.hook = mujoco.mj_name2id(model, obj.mjOBJ_BODY, hook.name)
        self.hook_tip = mujoco.mj_name2id(model, obj.mjOBJ_GEOM, f"{hook.name}_tip")
        if self.hook_tip < 0:
            raise ValueError(f"the contact scene needs a geom named {hook.name}_tip")
        loops = [o for o in scene.objects if o.kind == "hookloop"]
        self.loop_bodies = np.array(
            [mujoco.mj_name2id(model, obj.mjOBJ_BODY, o.name) for o in loops], dtype=int
        )
        self.loop_eq = np.array(
            [mujoco.mj_name2id(model, obj.mjOBJ_EQUALITY, f"attach_{o.name}") for o in loops],
            dtype=int,
        )
        if (self.loop_eq < 0).any():
            raise ValueError("every hook-and-loop object needs an `attach_<name>` connect")
        for eq, body in zip(self.loop_eq, self.loop_bodies, strict=True):
            if model.eq_type[eq] != mujoco.mjtEq.mjEQ_CONNECT or (
                model.eq_obj1id[eq],
                model.eq_obj2id[eq],
            ) != (self.hook, body):
                raise ValueError(
                    f"{model.equality(eq).name} must connect the hook-and-loop "
                    f"stick (body1) and its object (body2)"
                )
        self.loop_of_geom = {
            int(g): k
            for k, b in enumerate(self.loop_bodies)
            for g in range(model.body_geomadr[b], model.body_geomadr[b] + model.body_geomnum[b])
        }
        self._eq_data = model.eq_data[self.loop_eq].copy()
        # a hook-and-loop bond joins two light free bodies (5 g, armature 1e-3): near-rigid
        # (the grasp welds' h / 40) it blows up when the pair is struck; 2 h is stable
        model.eq_solref[self.loop_eq] = (BOND_TIMESTEPS * model.opt.timestep, 1.0)
        self.reset()

    def reset(self) -> None:
        """No force, nothing stuck (the connects' anchors back to the model's)."""
        self.model.eq_data[self.loop_eq] = self._eq_data
        self.data.eq_active[self.loop_eq] = 0
        self.data.qfrc_applied[:] = 0.0
        self.stuck = np.zeros(len(self.loop_eq), dtype=bool)
        self.pulling = False

    def pull(self) -> None:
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
