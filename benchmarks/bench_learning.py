"""Speed and memory figures of macob.learning (printed, never asserted).

    python benchmarks/bench_learning.py            # 1k, 10k, 100k points (about 3 minutes)
    python benchmarks/bench_learning.py --quick    # 1k, 10k

Times are per call: the median over calls of the best of `repeats` passes, in CPU time of this
process (the machine is shared: wall time would include other processes' time slices; the code
timed is single-threaded, so on an idle machine both agree). Data:

* motor vectors (12-D): "uniform" in [-1, 1]^12 (random motor babbling; the hardest case for a
  k-d tree) and "babbling" (20% uniform, 80% an earlier vector plus Gaussian noise of std 0.02,
  0.1 or 0.3, clipped: the clustered data goal babbling produces);
* outcomes: a smooth map tanh(0.3 M W) into 6-D (all distinct);
* queries near stored points (motor + N(0, 0.01)), goals near stored outcomes (+ N(0, 0.05)).

"LWLR inverse" is the default model (regression "gram", fast path), "public" the same inverse
driven by `scipy.optimize.minimize` instead of scipy's private `setulb` routine (the fallback for
another scipy; identical results here), "plain" the same inverse by scipy's own finite
differences with a full k-NN query per evaluation (identical results), "pinv" the original's
literal regression formula (see macob.learning.lwlr).

Memory: the 15 LWLR models of a modular trial sharing one MotorMemory, measured in a fresh
process (RSS growth) and by the models' own `nbytes()` estimates.
"""

from __future__ import annotations

import argparse
import functools
import gc
import json
import subprocess
import sys
import time

import numpy as np

from macob.learning import GrowingIndex, LWLRModel, MotorMemory, NNModel

MOTOR_DIM = 12
MODULE_DIMS = [9, 6, 6] + [6] * 12  # hand, two sticks, 12 objects (spec 4.2)


def motor_data(n: int, kind: str, rng: np.random.Generator) -> np.ndarray:
    """(n, 12) motor vectors: "uniform" or "babbling" (see the module docstring)."""
    if kind == "uniform":
        return rng.uniform(-1, 1, (n, MOTOR_DIM))
    m = np.empty((n, MOTOR_DIM))
    m[:100] = rng.uniform(-1, 1, (min(n, 100), MOTOR_DIM))
    fresh = rng.random(n) < 0.2
    parent = (rng.random(n) * np.arange(n)).astype(int)
    scale = rng.choice([0.02, 0.1, 0.3], n)
    noise = rng.normal(size=(n, MOTOR_DIM))
    uniform = rng.uniform(-1, 1, (n, MOTOR_DIM))
    for t in range(100, n):
        m[t] = uniform[t] if fresh[t] else np.clip(m[parent[t]] + scale[t] * noise[t], -1, 1)
    return m


def outcome_map(dim: int, seed: int = 0):
    """A smooth map from motor vectors (n, 12) to outcomes (n, dim)."""
    w = np.random.default_rng(seed).normal(size=(MOTOR_DIM, dim))
    return lambda m: np.tanh(0.3 * m @ w)


def per_call(fn, args: list, repeats: int = 3) -> float:
    """Median over args of the best of `repeats` CPU timings of fn(arg), in seconds."""
    best = np.full(len(args), np.inf)
    for _ in range(repeats):
        for i, a in enumerate(args):
            t = time.process_time()
            fn(a)
            best[i] = min(best[i], time.process_time() - t)
    return float(np.median(best))


def us(seconds: float) -> str:
    return f"{seconds * 1e6:.0f} us" if seconds < 1e-2 else f"{seconds * 1e3:.1f} ms"


def rss_mb() -> float:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    return float("nan")


def bench_size(n: int, kind: str, rng, n_queries=200, n_inverses=40, n_plain=10) -> dict:
    motor = motor_data(n, kind, rng)
    sensory = outcome_map(6)(motor)
    adds = {}
    for name, points in (("6-D", sensory), ("12-D", motor)):  # from empty, one at a time
        index = GrowingIndex(points.shape[1])
        t = time.process_time()
        for p in points:
            index.add(p)
        adds[name] = (time.process_time() - t) / n
    model = LWLRModel(MOTOR_DIM, 6)
    model.update_many(motor, sensory)
    nn = NNModel(MOTOR_DIM, 6, motor=model.motor)
    nn.update_many(motor, sensory)
    literal = LWLRModel(MOTOR_DIM, 6, motor=model.motor, regression="pinv")
    literal.update_many(motor, sensory)
    public = LWLRModel(MOTOR_DIM, 6, motor=model.motor, driver="public")
    public.update_many(motor, sensory)
    q12 = list(motor[rng.integers(0, n, n_queries)] + rng.normal(0, 0.01, (n_queries, 12)))
    goals = list(sensory[rng.integers(0, n, n_queries)] + rng.normal(0, 0.05, (n_queries, 6)))

    def plain(goal):
        return model.inverse(goal, plain=True)

    return {
        "n": n,
        "data": kind,
        "add 6-D": adds["6-D"],
        "add 12-D": adds["12-D"],
        "query 6-D k=1": per_call(functools.partial(model.sensory_index.query, k=1), goals),
        "query 12-D k=10": per_call(functools.partial(model.motor.index.query, k=10), q12),
        "NN inverse": per_call(nn.inverse, goals),
        "LWLR forward": per_call(model.forward, q12),
        "LWLR inverse": per_call(model.inverse, goals[:n_inverses]),
        "LWLR inv. public": per_call(public.inverse, goals[:n_inverses]),
        "LWLR inverse plain": per_call(plain, goals[:n_plain], repeats=1),
        "LWLR inv. pinv": per_call(literal.inverse, goals[:n_inverses]),
    }


def print_table(rows: list) -> None:
    keys = [k for k in rows[0] if k not in ("n", "data")]
    print("\n" + f"{'n':>7} {'data':>9} " + " ".join(f"{k:>18}" for k in keys))
    for r in rows:
        print(f"{r['n']:>7} {r['data']:>9} " + " ".join(f"{us(r[k]):>18}" for k in keys))


def bench_memory(n: int, duplicate_heavy: bool) -> dict:
    """The models of a modular trial (15 LWLR modules sharing one MotorMemory) at n points.

    Meant for a fresh process (see `main`), so that the RSS growth is this set's alone.
    """
    rng = np.random.default_rng(1)
    motor = motor_data(n, "uniform", rng)
    outcomes = []
    for i, dim in enumerate(MODULE_DIMS):
        sensory = outcome_map(dim, seed=i)(motor)
        if duplicate_heavy and i >= 3:  # objects: mostly at rest (one repeated outcome)
            sensory[rng.random(n) < 0.9] = sensory[0]
        outcomes.append(sensory)
    gc.collect()
    before = rss_mb()
    memory = MotorMemory(MOTOR_DIM)
    models = [LWLRModel(MOTOR_DIM, dim, motor=memory) for dim in MODULE_DIMS]
    for model, sensory in zip(models, outcomes, strict=True):
        model.update_many(motor, sensory)
    for model in models:  # builds the shared motor index and every sensory side's trees
        model.inverse(np.zeros(model.sensory_dim))
    gc.collect()
    return {
        "rss_mb": rss_mb() - before,
        "estimate_mb": (memory.nbytes() + sum(m.nbytes() for m in models)) / 2**20,
        "motor_mb": memory.nbytes() / 2**20,
    }


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="1k and 10k points only")
    parser.add_argument("--sizes", default=None, help="comma-separated sizes")
    parser.add_argument("--memory", type=int, default=None, help=argparse.SUPPRESS)
    parser.add_argument("--heavy", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.memory:  # the child process of the memory figure
        print(json.dumps(bench_memory(args.memory, args.heavy)))
        return None
    sizes = (
        [int(s) for s in args.sizes.split(",")]
        if args.sizes
        else [1000, 10000]
        if args.quick
        else [1000, 10000, 100000]
    )
    rng = np.random.default_rng(0)
    print("macob.learning benchmark (per call; best of repeats, median over calls)")
    rows = []
    for n in sizes:
        for kind in ("uniform", "babbling"):
            rows.append(bench_size(n, kind, rng))
            print(
                " | ".join(
                    f"{k} {v if isinstance(v, (int, str)) else us(v)}" for k, v in rows[-1].items()
                ),
                flush=True,
            )
    print_table(rows)
    n = max(sizes)
    for heavy in (False, True):
        cmd = [sys.executable, __file__, "--memory", str(n)] + (["--heavy"] if heavy else [])
        out = subprocess.run(cmd, check=True, capture_output=True, text=True).stdout
        mem = json.loads(out.splitlines()[-1])
        label = "objects mostly at rest" if heavy else "every outcome distinct"
        print(
            f"\nmemory, 15 LWLR modules sharing one MotorMemory, {n} points, {label}: "
            f"RSS +{mem['rss_mb']:.0f} MB (estimated {mem['estimate_mb']:.0f} MB, of which "
            f"the motor memory and its index {mem['motor_mb']:.0f} MB)"
        )
    return rows


if __name__ == "__main__":
    main()
