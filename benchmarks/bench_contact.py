"""Speed and event figures of the contact-physics worlds ("mujoco-contact", "mujoco-3d-contact").

    python benchmarks/bench_contact.py [--commands 1000] [--tool 150] [--repeats 3]

Prints, beside the load average (the machines are shared):
  * `execute` median and p90 of the CPU time per call (ms, `time.process_time`) on random and on
    tool-using commands (2-D: `probe.tool_commands`, found through the reference env; 3-D: the
    random commands that moved a stick or an object), medians over repeats, against the 3 ms
    (random) and 5 ms (tool-using) limits; the same for "mujoco" on the same commands;
  * how often each tool item moves under random and tool-using commands, in the contact world
    and in the rule-based one.
"""

from __future__ import annotations

import argparse
import os

import numpy as np
from bench_mujoco import per_call_ms  # this folder is on sys.path when run as a script

from macob import make_env
from macob.envs.probe import moved, tool_commands, tool_items

LIMITS_MS = {"random": 3.0, "tool": 5.0}


def speed(name: str, motor: dict[str, np.ndarray], repeats: int):
    env = make_env(name, seed=0)
    env.execute_many(motor["random"][:20])  # warm up
    for kind, commands in motor.items():
        runs = [per_call_ms(env, commands) for _ in range(repeats)]
        median = np.median([np.median(r) for r in runs])
        p90 = np.median([np.percentile(r, 90) for r in runs])
        print(
            f"  {name:18s} {kind:6s} n={len(commands):5d}  median {median:6.3f} ms  "
            f"p90 {p90:6.3f} ms  (limit {LIMITS_MS[kind]} ms)  load {os.getloadavg()[0]:.2f}"
        )


def events(name: str, motor: dict[str, np.ndarray]):
    env = make_env(name, seed=0)
    items = tool_items(env)
    for kind, commands in motor.items():
        counts = moved(env, env.execute_many(commands)).sum(axis=0)
        text = "  ".join(f"{item} {c}" for item, c in zip(items, counts, strict=True))
        print(f"  {name:18s} {kind:6s} n={len(commands):5d}  {text}")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--commands", type=int, default=1000)
    parser.add_argument("--tool", type=int, default=150)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    print(f"load average at start: {os.getloadavg()}")

    random, tool = tool_commands(args.commands, args.tool, seed=0)
    motor2d = {"random": random, "tool": tool}
    rng = np.random.default_rng(1)
    babble = rng.uniform(-1, 1, (30 * args.tool, 15))
    env3d = make_env("mujoco-3d-contact", seed=0)
    used = moved(env3d, env3d.execute_many(babble)).any(axis=1)
    motor3d = {"random": rng.uniform(-1, 1, (args.commands, 15)), "tool": babble[used][: args.tool]}

    print("execute, CPU time per call:")
    for name, motor in (
        ("mujoco-contact", motor2d),
        ("mujoco", motor2d),
        ("mujoco-3d-contact", motor3d),
        ("mujoco-3d", motor3d),
    ):
        speed(name, motor, args.repeats)
    print("items moved (count of commands):")
    for name, motor in (
        ("mujoco-contact", motor2d),
        ("mujoco", motor2d),
        ("mujoco-3d-contact", motor3d),
        ("mujoco-3d", motor3d),
    ):
        events(name, motor)
    print(f"load average at end: {os.getloadavg()}")


if __name__ == "__main__":
    main()
