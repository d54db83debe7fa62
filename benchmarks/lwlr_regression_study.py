"""Does the LWLR regression's float64 route change what an LWLR architecture explores?

macob's LWLR (`macob.learning.lwlr`) evaluates the regression of spec 3.5 by the "gram" route by
default; the original system's literal formula is `regression="pinv"`. The two are the same
function in exact arithmetic, not in float64 (the module's docstring says where they differ).
This script runs one LWLR architecture with each route on the same seeds (the trial setting
`explore(..., regression=...)`), and compares Table I's cells of magnetic1 and hookloop1
(two-sided Mann-Whitney U over the pooled values). The paired cause tests with the trial as the
unit are studies: experiments/causes-lwlr-*.toml, docs/results/causes/.

    python benchmarks/lwlr_regression_study.py --arch F-LWLR-RGB --iterations 20000 \\
        --seeds 0-4 --out runs/lwlr-regression

Trials go to OUT/<arch>-<regression>-<iterations>-<seed> (their config.json records the route);
a finished one is loaded, not re-run.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
from scipy import stats

import macob
from macob.evaluate.exploration import TABLE_SPACES, exploration_cells
from macob.exploration.architectures import REGRESSIONS


def run(arch: str, regression: str, iterations: int, seed: int, out: Path) -> list[int]:
    """The trial's cells in magnetic1 and hookloop1 (run first if not finished)."""
    trial = macob.explore(
        arch=arch,
        env="reference",
        iterations=iterations,
        seed=seed,
        regression=regression,
        out=out / f"{arch}-{regression}-{iterations}-{seed}",
    )
    return [exploration_cells(trial.layout.project(trial.sensory, s)) for s in TABLE_SPACES]


def seeds(text: str) -> list[int]:
    """'0-4' or '0,2,5'."""
    if "-" in text:
        first, last = (int(v) for v in text.split("-"))
        return list(range(first, last + 1))
    return [int(v) for v in text.split(",")]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--arch", default="F-LWLR-RGB", choices=["F-LWLR-RGB", "M-LWLR-RMB", "M-LWLR-AMB"]
    )
    parser.add_argument("--iterations", type=int, default=20_000)
    parser.add_argument("--seeds", type=seeds, default=seeds("0-4"))
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args(argv)
    cells = {}
    for seed in args.seeds:
        for regression in REGRESSIONS:
            start = time.process_time()
            cells.setdefault(regression, []).append(
                run(args.arch, regression, args.iterations, seed, args.out)
            )
            print(
                f"{args.arch} {regression} seed {seed}: cells {cells[regression][-1]} "
                f"({time.process_time() - start:.0f} CPU s here)",
                file=sys.stderr,
            )
    for regression in REGRESSIONS:
        values = np.ravel(cells[regression])
        print(
            f"{args.arch} {args.iterations} {regression}: seeds {args.seeds}, cells "
            f"{cells[regression]}, median {np.median(values):g}"
        )
    test = stats.mannwhitneyu(
        np.ravel(cells["gram"]), np.ravel(cells["pinv"]), alternative="two-sided"
    )
    print(
        f"gram against pinv: two-sided Mann-Whitney p = {test.pvalue:.3f} "
        f"({len(args.seeds) * len(TABLE_SPACES)} values each)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
