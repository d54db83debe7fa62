"""Speed of the Gymnasium movement environment: a step against the `env.execute` under it.

For each backend, the same random commands (float32, as `action_space.sample()` gives them) run
through `env.execute`, through the unwrapped `ToolArmMovementEnv.step` and through the
`gymnasium.make` stack (order enforcing and passive checker wrappers), in interleaved rounds so
that the load is shared alike; CPU time per movement (time.process_time) and the load average
beside it. Also the control-step env `macob/ToolArm-v0` against its dm_control environment.

Run: python benchmarks/bench_gym.py   (prints figures, asserts nothing)
"""

from __future__ import annotations

import os
import time

import gymnasium as gym
import numpy as np

import macob.gym  # noqa: F401  (registers the ids)
from macob import make_env

ROUNDS = 5


def cpu_per_call(function, inputs) -> float:
    """CPU seconds per call of function over inputs."""
    start = time.process_time()
    for x in inputs:
        function(x)
    return (time.process_time() - start) / len(inputs)


def movement_step(env):
    """step() with a reset at the end of each episode (its cost included)."""

    def step(action):
        if env.step(action)[3]:
            env.reset()

    return step


def bench_movements(backend: str, n: int):
    rng = np.random.default_rng(0)
    motor = rng.uniform(-1, 1, (n, 12)).astype(np.float32)
    plain = make_env(backend, seed=0)
    unwrapped = gym.make("macob/ToolArmMovement-v0", backend=backend).unwrapped
    made = gym.make("macob/ToolArmMovement-v0", backend=backend)
    for env in (unwrapped, made):
        env.reset(seed=0)
    calls = {
        "env.execute": plain.execute,
        "step (unwrapped)": movement_step(unwrapped),
        "step (gymnasium.make)": movement_step(made),
    }
    times = {name: [] for name in calls}
    for _ in range(ROUNDS):
        for name, function in calls.items():
            times[name].append(cpu_per_call(function, motor))
    base = np.median(times["env.execute"])
    print(f"{backend}: {n} movements x {ROUNDS} rounds, load {os.getloadavg()[0]:.2f}")
    for name, values in times.items():
        median = np.median(values)
        extra = "" if name == "env.execute" else f"  (+{(median - base) * 1e6:.1f} us)"
        print(f"  {name:>22}: {median * 1e6:8.1f} us CPU per movement{extra}")


def bench_control_steps(n: int):
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (n, 4)).astype(np.float32)
    env = gym.make("macob/ToolArm-v0", max_steps=n).unwrapped
    dm = env.dm_env  # the same dm_control environment (no time limit), stepped directly
    times = {"dm_control step": [], "ToolArm-v0 step": []}
    for _ in range(ROUNDS):
        dm.reset()
        times["dm_control step"].append(cpu_per_call(dm.step, actions))
        env.reset(seed=0)
        times["ToolArm-v0 step"].append(cpu_per_call(env.step, actions))
    print(f"control steps, load {os.getloadavg()[0]:.2f}")
    for name, values in times.items():
        print(f"  {name:>22}: {np.median(values) * 1e6:8.1f} us CPU per control step")


def main():
    bench_movements("reference", 4000)
    bench_movements("mujoco", 1000)
    bench_control_steps(200)


if __name__ == "__main__":
    main()
