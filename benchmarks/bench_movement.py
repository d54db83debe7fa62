"""The cost of one movement in the MuJoCo worlds: CPU ms per random command, physics steps.

    python benchmarks/bench_movement.py [--envs mujoco mujoco-3d ...] [--commands 1000]
        [--repeats 3] [--baseline DIR] [--profile]

Per world (default: the four MuJoCo worlds), `--commands` random commands (seed 1, the DMP
variant of the world's default) executed by `execute_many` after 20 for warm-up; prints the CPU
time (`time.process_time`) per movement, the physics steps per movement (mean; the speed limit's
ramps make them more than 50 x substeps) and the share of movements that grasp (run beyond the
arm-only model), with the load average (1 / 5 / 15 min) beside each row. Each measurement is a
child process (one thread); with `--baseline DIR` (a checkout of another commit) the children
alternate between DIR's code and this checkout's, `--repeats` times each, and the medians are
printed side by side. `--profile` adds, for this checkout, the cost of `mj_step` per physics step
(median wall time, with and without active contacts) and the contacts per step, the
speed-limited steps run by the readable `step_servo` so that every `mj_step` is seen.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

WORLDS = ("mujoco", "mujoco-contact", "mujoco-3d", "mujoco-3d-contact")
HERE = Path(__file__).resolve().parents[1]


def steps_of(env) -> int:
    """Physics steps of the movement `env` just ran (the simulated time of its last model)."""
    if env.fast_movements:
        data = env.arm_world.data
    elif env.simulation.worlds:
        data = env.simulation.worlds[0].data
    else:
        data = env.data
    return round(data.time / env.physics.timestep)


def measure(name: str, n: int) -> dict:
    """One child's figures: CPU ms per movement, physics steps per movement, grasp share."""
    from macob import make_env

    env = make_env(name, seed=0)
    motor = np.random.default_rng(1).uniform(-1, 1, (n + 20, env.motor_dim))
    env.execute_many(motor[:20])
    t0 = time.process_time()
    env.execute_many(motor[20:])
    cpu = time.process_time() - t0
    steps, grasps = [], 0
    for command in motor[20:]:
        env.fast_movements = 0
        env.execute(command)
        grasps += env.fast_movements == 0
        steps.append(steps_of(env))
    return {"ms": 1e3 * cpu / n, "steps": float(np.mean(steps)), "grasps": grasps / n}


def profile(name: str, n: int) -> dict:
    """mj_step's median wall time per physics step (us), without and with contacts, and the
    mean contacts per step, over n random movements (the readable servo path)."""
    import mujoco

    from macob import make_env
    from macob.envs import physics, ramp

    def readable(self, plan, radii, reach, first=0, last=None):
        physics.step_servo(
            self.model, self.data, self.servo, self.joint_qpos, plan, radii, reach, first, last
        )

    ramp.Ramp.step = readable
    env = make_env(name, seed=0)
    motor = np.random.default_rng(1).uniform(-1, 1, (n, env.motor_dim))
    real, clock, seen = mujoco.mj_step, time.perf_counter, []

    def timed(model, data, nstep=1):
        for _ in range(nstep):
            t = clock()
            real(model, data)
            seen.append((clock() - t, data.ncon))

    mujoco.mj_step = timed
    env.execute_many(motor)
    mujoco.mj_step = real
    a = np.array(seen)
    touching = a[:, 1] > 0
    return {
        "us_free": float(np.median(a[~touching, 0]) * 1e6) if (~touching).any() else None,
        "us_contact": float(np.median(a[touching, 0]) * 1e6) if touching.any() else None,
        "contact_share": float(touching.mean()),
        "ncon": float(a[:, 1].mean()),
        "steps": len(a) / n,
    }


def child(code: Path, name: str, n: int, what: str) -> dict:
    env = dict(os.environ, PYTHONPATH=str(code), OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1")
    out = subprocess.run(
        [sys.executable, str(Path(__file__).resolve()), "--child", what, name, str(n)],
        env=env,
        check=True,
        capture_output=True,
        text=True,
    )
    return json.loads(out.stdout.splitlines()[-1])


def load() -> str:
    return " ".join(f"{v:.1f}" for v in os.getloadavg())


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--envs", nargs="+", default=list(WORLDS), choices=WORLDS)
    parser.add_argument("--commands", type=int, default=1000)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--baseline", type=Path)
    parser.add_argument("--profile", action="store_true")
    parser.add_argument("--child", nargs=3, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child:
        what, name, n = args.child
        print(json.dumps((measure if what == "measure" else profile)(name, int(n))))
        return 0
    codes = {"this": HERE} | ({"baseline": args.baseline.resolve()} if args.baseline else {})
    for name in args.envs:
        runs: dict[str, list[dict]] = {label: [] for label in codes}
        loads = [load()]
        for _ in range(args.repeats):
            for label, code in codes.items():
                runs[label].append(child(code, name, args.commands, "measure"))
            loads.append(load())
        row = [f"{name}: {args.commands} random commands x {args.repeats}"]
        for label, found in runs.items():
            ms = [r["ms"] for r in found]
            row.append(
                f"{label} {np.median(ms):.3f} ms/movement (runs {', '.join(f'{v:.3f}' for v in ms)}"
                f"), {found[0]['steps']:.1f} physics steps, grasps {found[0]['grasps']:.1%}"
            )
        if args.baseline:
            ratio = np.median([r["ms"] for r in runs["baseline"]]) / np.median(
                [r["ms"] for r in runs["this"]]
            )
            row.append(f"baseline / this {ratio:.2f}x")
        print("; ".join(row) + f"; load {' -> '.join(loads)}", flush=True)
        if args.profile:
            p = child(HERE, name, min(args.commands, 500), "profile")
            print(
                f"  mj_step: {p['steps']:.1f} physics steps/movement, median "
                f"{p['us_free'] or float('nan'):.2f} us without contacts, "
                f"{p['us_contact'] or float('nan'):.2f} us with ({p['contact_share']:.0%} of the "
                f"steps, {p['ncon']:.2f} contacts/step); load {load()}",
                flush=True,
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
