"""One k = 1 query of the flat architectures' 93-D indexes, "brute" against "scan" (prints only).

    python benchmarks/bench_knn_flat.py [--sizes 10000 50000 100000] [--trial DIR]

Two indexes per size, as in F-NN-RGB: the interest model's goals (uniform in the 93-D box, every
coordinate varies) and the model's outcomes (with --trial, the first outcomes of a stored trial,
repeated with small noise in their varying coordinates up to the size; else synthetic ones with
45 varying coordinates). Each figure is the CPU time of one query, the mean over 100 uniform
goals, both backends in the same process; the answers are checked equal.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np

from macob.learning.knn import GrowingIndex

DIM, BOUND = 93, 1.5


def outcomes(rng: np.random.Generator, size: int, trial: str | None) -> np.ndarray:
    """(size, 93) outcomes: a trial's, or synthetic with 45 varying coordinates."""
    if trial:
        chunks = sorted(Path(trial).glob("chunk_*.npz"))
        base = np.concatenate([np.load(c)["sensory"] for c in chunks])
    else:
        base = np.tile(rng.uniform(-BOUND, BOUND, DIM), (size, 1))
        base[:, :45] = rng.uniform(-BOUND, BOUND, (size, 45))
    varying = (base != base[0]).any(axis=0)
    reps = -(-size // len(base))
    noisy = [base] + [
        base + np.where(varying, rng.normal(0, 0.01, base.shape), 0.0) for _ in range(reps - 1)
    ]
    return np.concatenate(noisy)[:size]


def per_query_ms(index: GrowingIndex, goals: np.ndarray) -> tuple[float, np.ndarray]:
    index.query(goals[0], 1)  # compile / warm up
    begin = time.process_time()
    found = np.array([index.query(g, 1)[1][0] for g in goals])
    return (time.process_time() - begin) / len(goals) * 1e3, found


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", nargs="+", type=int, default=[10_000, 50_000, 100_000])
    parser.add_argument("--trial", help="a stored trial directory whose outcomes to use")
    args = parser.parse_args(argv)
    rng = np.random.default_rng(0)
    goals = rng.uniform(-BOUND, BOUND, (100, DIM))
    print(f"{'index':>9} {'points':>7} {'brute ms':>9} {'scan ms':>8}  load", flush=True)
    for size in args.sizes:
        for name, points in (
            ("goals", rng.uniform(-BOUND, BOUND, (size, DIM))),
            ("outcomes", outcomes(rng, size, args.trial)),
        ):
            times = []
            answers = []
            for backend in ("brute", "scan"):
                index = GrowingIndex(DIM, backend=backend)
                index.add(points)
                ms, found = per_query_ms(index, goals)
                times.append(ms)
                answers.append(found)
            if not np.array_equal(*answers):
                raise SystemExit(f"{name} at {size}: the backends' answers differ")
            load = " ".join(f"{x:.1f}" for x in os.getloadavg())
            print(f"{name:>9} {size:>7} {times[0]:>9.3f} {times[1]:>8.3f}  {load}", flush=True)


if __name__ == "__main__":
    main()
