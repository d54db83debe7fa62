"""CPU time of a flat trial's deferred interest updates (prints, asserts nothing).

    python benchmarks/bench_interest_batch.py          # 100,000 93-D goals, chunks of 2,000
    python benchmarks/bench_interest_batch.py --dim 138 --chunk 5000

`InterestModel.update_many` over uniform goals in the flat box, chunk by chunk as a trial's
commits run it, with one BLAS thread as in a trial: the cost the flat architectures pay for their
interest now that it is off the iteration's critical path.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np
from threadpoolctl import threadpool_limits

from macob.learning.interest import InterestModel


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--iterations", type=int, default=100_000)
    parser.add_argument("--chunk", type=int, default=2_000)
    parser.add_argument("--dim", type=int, default=93)
    args = parser.parse_args(argv)
    rng = np.random.default_rng(0)
    low, high = np.full(args.dim, -1.5), np.full(args.dim, 1.5)
    model = InterestModel(low, high)
    with threadpool_limits(limits=1):
        start = time.process_time()
        for _ in range(args.iterations // args.chunk):
            goals = rng.uniform(low, high, (args.chunk, args.dim))
            model.update_many(goals, np.clip(0.1 * goals, low, high))
        cpu = time.process_time() - start
    load = " ".join(f"{v:.1f}" for v in os.getloadavg())
    print(
        f"{args.iterations} updates of {args.dim}-D goals in chunks of {args.chunk}: {cpu:.1f} s "
        f"CPU, {1000 * cpu / args.iterations:.3f} ms per iteration (load {load})"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
