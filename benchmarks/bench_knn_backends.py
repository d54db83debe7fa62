"""The k-NN index's tree backends side by side: the figures behind `GrowingIndex`'s "auto" choice
(the compiled tree up to 9 dimensions, scipy's static trees above; prints, asserts nothing).

    python benchmarks/bench_knn_backends.py                  # 6-, 9- and 12-D, 20k and 100k points
    python benchmarks/bench_knn_backends.py --dims 9 --sizes 20000

For each dimension and size, points uniform in [0, 1)^dim (the hardest case for a k-d tree) are
added one by one, then the index answers single queries near them: k = 1 (the NN inverse, the
interest model), k = 10, and `neighbourhood(x, 32)` (the LWLR inverse's fetch). Each figure is
the CPU time per call of this process over `--calls` calls (the code is single-threaded); both
backends are timed in the same process, one after the other, so that they share the load.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from macob.learning.knn import GrowingIndex


def per_call(fn, args) -> float:
    """CPU microseconds per call of fn over the argument rows."""
    t0 = time.process_time()
    for a in args:
        fn(a)
    return 1e6 * (time.process_time() - t0) / len(args)


def measure(backend: str, points: np.ndarray, queries: np.ndarray, calls: int) -> list[float]:
    """[add, k = 1, k = 10, neighbourhood 32] in us per call for one backend."""
    index = GrowingIndex(points.shape[1], backend=backend)
    index.add_many(points[:-calls])
    add = per_call(index.add, points[-calls:])
    index.query(queries[:2], 10)  # compiled kernels loaded before the timing
    index.neighbourhood(queries[0], 32)
    return [
        add,
        per_call(lambda q: index.query(q, 1), queries),
        per_call(lambda q: index.query(q, 10), queries),
        per_call(lambda q: index.neighbourhood(q, 32), queries),
    ]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dims", type=int, nargs="+", default=[6, 9, 12])
    parser.add_argument("--sizes", type=int, nargs="+", default=[20_000, 100_000])
    parser.add_argument("--calls", type=int, default=2_000)
    args = parser.parse_args()
    print(f"load {os.getloadavg()[0]:.1f}; us per call: add, k = 1, k = 10, neighbourhood 32")
    print("| dim | points | tree | scipy |")
    print("|---|---|---|---|")
    for dim in args.dims:
        for size in args.sizes:
            rng = np.random.default_rng(dim * 1_000_003 + size)
            points = rng.random((size, dim))
            queries = points[rng.integers(0, size, args.calls)]
            queries = queries + rng.normal(0, 0.01, queries.shape)
            cells = [
                ", ".join(f"{v:,.0f}" for v in measure(b, points, queries, args.calls))
                for b in ("tree", "scipy")
            ]
            print(f"| {dim} | {size:,} | {cells[0]} | {cells[1]} |", flush=True)
    print(f"load {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
