"""Probing the tool rules of an environment: which items a movement moved, and commands that
move them (for testing and benchmarking a backend against the kinematic reference).

Random commands rarely use a tool (about 1% grasp a stick), so `tool_commands` finds some by
random babbling through the exact reference environment, which is cheap.
"""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np

from macob.dmp import DEFAULT_VARIANT
from macob.envs import make_env
from macob.envs.base import Environment


def tool_items(env: Environment) -> tuple[str, ...]:
    """The sticks then the objects of the environment's scene, in scene order."""
    scene = env.scene
    return tuple(s.name for s in scene.sticks) + tuple(o.name for o in scene.objects)


def moved(
    env: Environment, sensory: np.ndarray, names: Iterable[str] | None = None, atol: float = 0.0
) -> np.ndarray:
    """Which items moved in each outcome: (n, len(names)) bool.

    An item moved where one of its sensory values differs by more than `atol` from its value
    after the rest command (all zeros: the arm does not reach anything), which this function
    executes once on `env` (advancing its random stream). names: default `tool_items(env)`.
    """
    names = tool_items(env) if names is None else tuple(names)
    rest = env.execute(np.zeros(env.motor_dim))
    sensory = np.atleast_2d(sensory)
    return np.stack(
        [
            (np.abs(sensory[:, env.layout.slice(n)] - rest[env.layout.slice(n)]) > atol).any(axis=1)
            for n in names
        ],
        axis=1,
    ).reshape(len(sensory), len(names))


def tool_commands(
    n_random: int, n_tool: int, seed: int, dmp: str = DEFAULT_VARIANT
) -> tuple[np.ndarray, np.ndarray]:
    """(random (n_random, 12), tool (<= n_tool, 12)) motor commands for the 2-D scene.

    The tool commands move something: up to a third of them an object (through a stick), the
    rest a stick only; found among 200 * n_tool random commands executed by the reference env.
    """
    rng = np.random.default_rng(seed)
    ref = make_env("reference", dmp=dmp, seed=seed)
    pool = rng.uniform(-1, 1, (200 * n_tool, ref.motor_dim))
    events = moved(ref, ref.execute_many(pool))
    n_sticks = len(ref.scene.sticks)
    objects = np.flatnonzero(events[:, n_sticks:].any(axis=1))
    sticks = np.setdiff1d(np.flatnonzero(events.any(axis=1)), objects)
    chosen = np.r_[objects[: n_tool // 3], sticks[: n_tool - min(len(objects), n_tool // 3)]]
    return rng.uniform(-1, 1, (n_random, ref.motor_dim)), pool[chosen]
