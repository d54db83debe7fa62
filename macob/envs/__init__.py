"""Environments: one interface (`macob.envs.base.Environment`), several backends."""

from __future__ import annotations

import importlib

from macob.envs.base import Environment, Trajectory

BACKENDS = {
    "reference": "macob.envs.reference:ReferenceEnv",
    "mujoco": "macob.envs.mujoco:MujocoEnv",
}


def make_env(name: str = "reference", **kwargs) -> Environment:
    """Build an environment by name: "reference" (kinematic, exact) or "mujoco" (physics).

    Keyword arguments go to the backend: noise (stick-angle std, units of pi), seed, dmp
    ("A", "B" or "G"), and for MuJoCo its physics settings.
    """
    if name not in BACKENDS:
        raise ValueError(f"unknown environment {name!r}; valid environments: "
                         f"{', '.join(BACKENDS)}")
    module, cls = BACKENDS[name].split(":")
    return getattr(importlib.import_module(module), cls)(**kwargs)


__all__ = ["BACKENDS", "Environment", "Trajectory", "make_env"]
