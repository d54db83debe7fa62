"""Figures of the MuJoCo backend: speed, fidelity to the reference env, rendering cost.

    python benchmarks/bench_mujoco.py [--commands 1000] [--repeats 3] [--baseline DIR]

Prints (CPU time of this process, medians over repeats, the load average beside; the machines
are shared, so timings are noisy):
  * `execute` median and p90 (ms) on random motor commands, the mj_step count per movement,
    the raw mj_step cost of the whole, tool and arm-only models, and the ratio to the 3 ms
    limit;
  * the same for grasp-rich commands (they run on the tool model with the rules);
  * with `--baseline DIR` (a checkout of an earlier commit, e.g. from `git worktree add`), the
    `execute` medians of both checkouts on the same commands, measured in alternating child
    processes (one repeat each, `--repeats` times);
  * event agreement and error quantiles against the reference env on the 34 golden cases
    (variant B) and on random + grasp-rich commands (variant G, found by babbling through the
    reference env), animals excluded;
  * seconds per rendered 480 x 480 frame, and per mp4;
  * for the 3-D scene (`make_env("mujoco-3d")`): how often random commands (DMP variant G) move
    each item (`--babble` commands; grasp-rich commands are taken from them), `execute` median and
    p90 on random and grasp-rich commands, the raw mj_step cost, and seconds per 480 x 480 frame
    from the perspective camera.
Runs on one core (the process is pinned to CPU 0 where the OS allows it). `--only 2d` or
`--only 3d` runs one part.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import mujoco
import numpy as np

from macob import make_env
from macob.envs.probe import moved, tool_commands

GOLDEN = Path(__file__).resolve().parents[1] / "tests" / "data" / "golden_env_cases.npz"
LIMIT_MS = 3.0


def animal_mask(layout):
    keep = np.ones(layout.dim, dtype=bool)
    for name in ("cat", "dog"):
        keep[layout.slice(name)] = False
    return keep


def load() -> str:
    return "load {:.1f} {:.1f} {:.1f}".format(*os.getloadavg())


def per_call_ms(env, motor):
    """CPU time (ms) of `env.execute` on each command."""
    times = np.empty(len(motor))
    for i, m in enumerate(motor):
        start = time.process_time()
        env.execute(m)
        times[i] = time.process_time() - start
    return times * 1e3


def random_speed(env, random, repeats):
    """Print the `execute` median and p90 on random commands (medians over repeats)."""
    env.execute_many(random[:50])  # warm up
    medians, p90s = [], []
    for _ in range(repeats):
        env.fast_movements = 0
        times = per_call_ms(env, random)
        medians.append(np.median(times))
        p90s.append(np.quantile(times, 0.9))
    fast = env.fast_movements / len(random)
    median = float(np.median(medians))
    print(
        f"execute, random commands: median {median:.3f} ms, p90 {np.median(p90s):.3f} ms "
        f"({fast:.1%} on the arm-only model); limit {LIMIT_MS} ms -> ratio "
        f"{median / LIMIT_MS:.2f}; {load()}"
    )


def raw_step_us(model, repeats):
    data = mujoco.MjData(model)
    data.ctrl[:3] = 0.5
    n = 20000
    costs = []
    for _ in range(repeats):
        mujoco.mj_resetData(model, data)
        data.ctrl[:3] = 0.5
        start = time.process_time()
        mujoco.mj_step(model, data, n)
        costs.append((time.process_time() - start) / n * 1e6)
    return float(np.median(costs))


def speed_medians(commands: int) -> dict:
    """`execute` medians (ms) on the 2-D scene's random and grasp-rich commands (one repeat):
    what `--baseline` compares, with any checkout's macob."""
    random, grasps = tool_commands(commands, commands, seed=7)
    env = make_env("mujoco", seed=0)
    env.execute_many(random[:50])  # warm up
    return {
        "random": float(np.median(per_call_ms(env, random))),
        "grasp": float(np.median(per_call_ms(env, grasps[: max(100, commands // 5)]))),
    }


def against_baseline(args):
    """Print the `execute` medians of this checkout and of `args.baseline`, measured in
    alternating child processes on the same commands."""
    here = Path(__file__).resolve().parents[1]
    runs = {"baseline": [], "this": []}
    for _ in range(args.repeats):
        for label, root in (("baseline", args.baseline), ("this", here)):
            env = os.environ | {"PYTHONPATH": str(root)}
            out = subprocess.run(
                [sys.executable, __file__, "--speed-child", str(args.commands)],
                env=env,
                check=True,
                capture_output=True,
                text=True,
            ).stdout
            runs[label].append(json.loads(out.splitlines()[-1]))
    print(
        f"baseline {args.baseline} vs this checkout, {args.repeats} alternating child runs "
        f"each, CPU time; {load()}"
    )
    for kind in ("random", "grasp"):
        before = [r[kind] for r in runs["baseline"]]
        after = [r[kind] for r in runs["this"]]
        print(
            f"  execute median, {kind} commands: baseline {np.median(before):.3f} ms "
            f"({' '.join(f'{v:.3f}' for v in before)}), this {np.median(after):.3f} ms "
            f"({' '.join(f'{v:.3f}' for v in after)}) -> "
            f"x{np.median(before) / np.median(after):.2f}"
        )


def fidelity(motor, dmp, expected=None, atol=0.0):
    ref = make_env("reference", dmp=dmp, seed=0)
    env = make_env("mujoco", dmp=dmp, seed=0)
    s = env.execute_many(motor)
    expected = ref.execute_many(motor) if expected is None else expected
    agree = (moved(env, s) == moved(ref, expected, atol=atol)).all(axis=1)
    errors = np.abs(s - expected)[agree][:, animal_mask(env.layout)]
    per_command = errors.max(axis=1)
    return agree, errors.ravel(), per_command


def quantiles(values):
    q = np.quantile(values, [0.5, 0.9, 0.99, 1.0])
    return "median {:.1e}  p90 {:.1e}  p99 {:.1e}  max {:.1e}".format(*q)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--commands", type=int, default=1000)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument(
        "--babble",
        type=int,
        default=20000,
        help="random commands babbled through the 3-D scene (default 20000)",
    )
    parser.add_argument("--only", choices=["2d", "3d"], default=None)
    parser.add_argument(
        "--baseline",
        type=Path,
        default=None,
        help="a checkout of an earlier commit to compare `execute` with",
    )
    parser.add_argument("--speed-child", type=int, default=None, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {sorted(os.sched_getaffinity(0))[0]})
    if args.speed_child is not None:
        print(json.dumps(speed_medians(args.speed_child)))
        return
    if args.baseline is not None:
        against_baseline(args)
    if args.only != "3d":
        two_d(args)
    if args.only != "2d":
        three_d(args)


def two_d(args):
    """The 2-D scene: speed, fidelity to the reference env, rendering."""

    env = make_env("mujoco", seed=0)
    physics = env.physics
    kp, kv = env.model.actuator_gainprm[0, 0], -env.model.actuator_biasprm[0, 2]
    print(
        f"MuJoCo {mujoco.__version__}; integrator discrete, timestep "
        f"{physics.timestep * 1e3:g} ms, {physics.substeps} substeps per control step "
        f"({physics.control_duration * 1e3:g} ms), servo kp {kp:.3g}, kv {kv:.3g}, solref "
        f"{physics.solref_resolved}"
    )

    random, grasps = tool_commands(args.commands, args.commands, seed=7)
    print("\n== speed (one core) ==")
    per_step = env.steps_per_movement
    full_us = raw_step_us(env.model, args.repeats)
    tool_us = raw_step_us(env.simulation.tool_model, args.repeats)
    arm_us = raw_step_us(env.arm_model, args.repeats)
    random_speed(env, random, args.repeats)
    grasp_times = per_call_ms(env, grasps[: max(100, args.commands // 5)])
    print(
        f"execute, grasp-rich commands (arm-only model until the grasp, then the tool model "
        f"+ rules): median {np.median(grasp_times):.3f} ms, p90 "
        f"{np.quantile(grasp_times, 0.9):.3f} ms; {load()}"
    )
    print(
        f"mj_step per movement: {per_step} (50 control steps x {physics.substeps}), plus "
        f"mj_kinematics at the sample and closing steps"
    )
    print(
        f"raw mj_step: whole model {full_us:.2f} us, tool model {tool_us:.2f} us, arm-only "
        f"model {arm_us:.2f} us -> {per_step * arm_us / 1e3:.3f} ms / "
        f"{per_step * tool_us / 1e3:.3f} ms of stepping per movement (arm only / tool model)"
    )

    print("\n== fidelity against the reference env (animals excluded) ==")
    with np.load(GOLDEN) as golden:
        agree, errors, per_command = fidelity(golden["motor"], "B", golden["sensory"], atol=1e-6)
    print(
        f"golden cases (variant B, {len(agree)}): agreement {agree.mean():.1%}; per command "
        f"max error {quantiles(per_command)} (the file holds 6 decimals)"
    )
    for label, motor in (
        ("random", random),
        ("grasp-rich", grasps),
        ("all", np.vstack([random, grasps])),
    ):
        agree, errors, per_command = fidelity(motor, "G")
        print(
            f"{label} ({len(motor)}, variant G): agreement {agree.mean():.2%}; all values "
            f"{quantiles(errors)}; per command max {quantiles(per_command)}"
        )

    print("\n== rendering 480 x 480 ==")
    from macob.envs.render import gl_backend

    env.render_frames(grasps[0], size=(480, 480))  # context creation
    costs = []
    for r in range(args.repeats):
        start = time.perf_counter()
        env.render_frames(grasps[r], size=(480, 480))
        costs.append((time.perf_counter() - start) / 50)
    trajectory_ms = np.median(per_call_ms(env, grasps[:20]))
    with tempfile.TemporaryDirectory() as folder:
        start = time.perf_counter()
        env.render_video(grasps[0], Path(folder) / "movie.mp4", size=(480, 480))
        video = time.perf_counter() - start
    print(
        f"backend {gl_backend()}: {np.median(costs) * 1e3:.1f} ms per frame (wall time, incl. "
        f"the simulation, ~{trajectory_ms / 50:.2f} ms per frame); one 50-frame mp4 "
        f"{video:.2f} s"
    )


def three_d(args):
    """The 3-D scene: babbling rates, speed, rendering."""
    env = make_env("mujoco-3d", seed=0)
    print(
        f"\n== 3-D scene ({env.scene.path.name}: {len(env.scene.arm.joints)} joints, motor "
        f"{env.motor_dim}-D, sensory {env.sensory_dim}-D) =="
    )
    rng = np.random.default_rng(11)
    pool = rng.uniform(-1, 1, (args.babble, env.motor_dim))
    start = time.process_time()
    s = env.execute_many(pool)
    babble_ms = (time.process_time() - start) / len(pool) * 1e3
    names = [n for n in env.layout.names if n not in ("hand", "cat", "dog")]
    events = moved(env, s, names)
    rates = events.mean(axis=0)
    print(
        f"random babbling ({len(pool)} commands, variant G; {babble_ms:.3f} ms per movement "
        f"through execute_many): fraction of commands that move each item"
    )
    for name, rate, count in zip(names, rates, events.sum(axis=0), strict=True):
        error = np.sqrt(rate * (1 - rate) / len(pool))
        print(f"  {name:10s} {rate:7.3%} +- {error:.3%} ({count})")
    grasps = pool[events[:, :2].any(axis=1)]
    objects = pool[events[:, 2:].any(axis=1)]
    print(
        f"  any stick {events[:, :2].any(axis=1).mean():.3%}, any object "
        f"{events[:, 2:].any(axis=1).mean():.3%}"
    )

    random = rng.uniform(-1, 1, (args.commands, env.motor_dim))
    random_speed(env, random, args.repeats)
    rich = np.vstack([objects, grasps])[: max(100, args.commands // 5)]
    grasp_times = per_call_ms(env, rich)
    tool_us = raw_step_us(env.simulation.tool_model, args.repeats)
    arm_us = raw_step_us(env.arm_model, args.repeats)
    print(
        f"execute, grasp-rich commands ({len(rich)}, {min(len(objects), len(rich))} catching an "
        f"object; tool model + rules from the grasp on): median "
        f"{np.median(grasp_times):.3f} ms, p90 {np.quantile(grasp_times, 0.9):.3f} ms"
    )
    noisy = make_env("mujoco-3d", seed=0, noise=0.1)
    noisy_times = per_call_ms(noisy, rich)
    print(
        f"execute, grasp-rich commands, stick noise 0.1: median {np.median(noisy_times):.3f} "
        f"ms, p90 {np.quantile(noisy_times, 0.9):.3f} ms"
    )
    print(
        f"raw mj_step: tool model {tool_us:.2f} us, arm-only model {arm_us:.2f} us -> "
        f"{env.steps_per_movement * arm_us / 1e3:.3f} ms / "
        f"{env.steps_per_movement * tool_us / 1e3:.3f} ms of stepping per movement; {load()}"
    )

    from macob.envs.render import gl_backend

    env.render_frames(rich[0], size=(480, 480))  # context creation
    costs = []
    for r in range(args.repeats):
        start = time.perf_counter()
        env.render_frames(rich[r % len(rich)], size=(480, 480))
        costs.append((time.perf_counter() - start) / 50)
    print(
        f"rendering 480 x 480 from the {env.scene.camera!r} camera ({gl_backend()}): "
        f"{np.median(costs) * 1e3:.1f} ms per frame (incl. the simulation)"
    )


if __name__ == "__main__":
    main()
