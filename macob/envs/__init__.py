"""Environments: one interface (`macob.envs.base.Environment`), several backends."""

from __future__ import annotations

import importlib

from macob.envs.base import Environment, Trajectory

BACKENDS = {
    "reference": "macob.envs.reference:ReferenceEnv",
    "mujoco": "macob.envs.mujoco:MujocoEnv",
    "mujoco-3d": "macob.envs.mujoco:Mujoco3DEnv",
    "mujoco-contact": "macob.envs.contact:ContactEnv",
    "mujoco-3d-contact": "macob.envs.contact:Contact3DEnv",
}


def make_env(name: str = "reference", **kwargs) -> Environment:
    """Build an environment by name: "reference" (kinematic, exact, the 2-D scene), "mujoco"
    (physics, the 2-D scene by default), "mujoco-3d" (physics, the 3-D scene `tool_arm_3d`), or
    "mujoco-contact" / "mujoco-3d-contact" (contact physics: tools push, a magnet pulls,
    hook-and-loop sticks on contact; `macob.envs.contact`).

    Keyword arguments go to the backend: noise (stick-angle std, units of pi), seed, dmp
    ("A", "B" or "G"), scene (a shipped scene name, an MJCF path or a `Scene`:
    `make_env("mujoco", scene="tool_arm_3d")` is the "mujoco-3d" world), and for MuJoCo its
    physics settings.
    """
    if name not in BACKENDS:
        raise ValueError(f"unknown environment {name!r}; valid environments: "
                         f"{', '.join(BACKENDS)}")
    module, cls = BACKENDS[name].split(":")
    return getattr(importlib.import_module(module), cls)(**kwargs)


__all__ = ["BACKENDS", "Environment", "Trajectory", "make_env"]
