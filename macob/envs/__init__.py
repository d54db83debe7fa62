"""Environments: one interface (`macob.envs.base.Environment`), several backends."""

from __future__ import annotations

from macob.envs.base import Environment, Trajectory
from macob.envs.contact import Contact3DEnv, ContactEnv
from macob.envs.mujoco import Mujoco3DEnv, MujocoEnv
from macob.envs.reference import ReferenceEnv

BACKENDS: dict[str, type[Environment]] = {
    "reference": ReferenceEnv,
    "mujoco": MujocoEnv,
    "mujoco-3d": Mujoco3DEnv,
    "mujoco-contact": ContactEnv,
    "mujoco-3d-contact": Contact3DEnv,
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
    return BACKENDS[name](**kwargs)


__all__ = ["BACKENDS", "Environment", "Trajectory", "make_env"]
