"""Environments: one interface (`macob.envs.base.Environment`), several backends.

The backend registry `BACKENDS` maps a name to its entry (`macob.envs.base.Backend`: default
scene, environment class, simulation strategy, semantics version):

    reference           the paper's kinematic semantics in numpy (`macob.envs.reference`)
    mujoco              MuJoCo physics, the paper's rules (`macob.envs.rulebased`), 2-D scene
    mujoco-3d           the same on the 3-D scene `tool_arm_3d`
    mujoco-contact      contact physics: tools push, a magnet pulls, hook-and-loop sticks on
                        contact (`macob.envs.contact`), 2-D scene
    mujoco-3d-contact   the same on the 3-D scene `tool_arm_3d_contact`
"""

from __future__ import annotations

from typing import Any

from macob.envs.base import Backend, Environment, Trajectory
from macob.envs.contact import CONTACT, CONTACT_3D
from macob.envs.mujoco import MUJOCO, MUJOCO_3D
from macob.envs.reference import REFERENCE

BACKENDS: dict[str, Backend] = {
    b.name: b for b in (REFERENCE, MUJOCO, MUJOCO_3D, CONTACT, CONTACT_3D)
}

# the semantics version of the trials recorded before config.json's "semantics": the 3-D and
# contact worlds' records since the table and the speed limit say it as "physics_version"
FIRST_SEMANTICS = 1


def make_env(name: str = "reference", **kwargs: Any) -> Environment:
    """Build an environment by name: "reference" (kinematic, exact, the 2-D scene), "mujoco"
    (physics, the 2-D scene by default), "mujoco-3d" (physics, the 3-D scene `tool_arm_3d`), or
    "mujoco-contact" / "mujoco-3d-contact" (contact physics: tools push, a magnet pulls,
    hook-and-loop sticks on contact; `macob.envs.contact`).

    Keyword arguments go to the backend: noise (stick-angle std, units of pi), seed, dmp
    ("A", "B" or "G"), scene (a shipped scene name, an MJCF path or a `Scene`:
    `make_env("mujoco", scene="tool_arm_3d")` is the "mujoco-3d" world), and for MuJoCo its
    physics, `physics=PhysicsSettings(...)` or the settings' fields as keywords.
    """
    if name not in BACKENDS:
        raise ValueError(f"unknown environment {name!r}; valid environments: {', '.join(BACKENDS)}")
    return BACKENDS[name](**kwargs)


def upgrade_config(env: dict[str, Any]) -> dict[str, Any]:
    """An environment's record in config.json (`Environment.config()`) as today's code writes
    it: a record without "semantics" (written before the version) reads as the version its
    trial was made with, its "physics_version" (the 3-D and contact worlds since the table
    and the speed limit) or else FIRST_SEMANTICS; "physics_version" is folded into it."""
    if "semantics" in env and "physics_version" not in env:
        return env
    version = env.get("semantics", env.get("physics_version", FIRST_SEMANTICS))
    return {k: v for k, v in env.items() if k != "physics_version"} | {"semantics": version}


__all__ = ["BACKENDS", "Environment", "Trajectory", "make_env", "upgrade_config"]
