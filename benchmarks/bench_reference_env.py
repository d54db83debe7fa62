"""Speed of the reference environment (issue figures): execute median, execute_many rate.

Run: python benchmarks/bench_reference_env.py   (prints figures, asserts nothing)
"""

from __future__ import annotations

import time

import numpy as np

from macob import make_env


def main():
    env = make_env("reference", seed=0)
    rng = np.random.default_rng(0)
    motor = rng.uniform(-1, 1, (20000, 12))
    env.execute_many(motor[:100])
    times = []
    for m in motor[:5000]:
        start = time.perf_counter()
        env.execute(m)
        times.append(time.perf_counter() - start)
    times = np.array(times) * 1e6
    print(
        f"execute: median {np.median(times):.1f} us, p90 {np.percentile(times, 90):.1f} us "
        f"(limit 50 us)"
    )
    grasp = env.execute_many(motor)
    rest = env.execute(np.zeros(12))
    moving = motor[(grasp[:, 9:21] != rest[9:21]).any(axis=1)]
    times = []
    for m in np.resize(moving, (500, 12)):
        start = time.perf_counter()
        env.execute(m)
        times.append(time.perf_counter() - start)
    print(f"execute, commands that move a stick: median {np.median(times) * 1e6:.1f} us")
    big = rng.uniform(-1, 1, (200000, 12))
    rates = []
    for _ in range(3):
        start = time.perf_counter()
        env.execute_many(big)
        rates.append(len(big) / (time.perf_counter() - start))
    print(
        f"execute_many: {max(rates):,.0f} commands/s best of 3, {min(rates):,.0f} worst "
        f"(limit >= 50,000)"
    )


if __name__ == "__main__":
    main()
