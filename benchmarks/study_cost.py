"""A study's CPU cost by the cost model of `macob.estimate` (prints, asserts nothing).

    python benchmarks/study_cost.py experiments/iros2016-tenth.toml experiments/iros2016.toml
    python benchmarks/study_cost.py experiments/iros2016-tenth.toml --env mujoco

For each conditions file: the core-hours of its trials (exploration, and exploration plus the
competence evaluation), by architecture and in total; --env runs every condition in that
backend instead of its own.
"""

from __future__ import annotations

import argparse
import dataclasses

from macob.conditions import load_study
from macob.estimate import trial_seconds


def costs(path: str, env: str | None = None) -> dict[str, tuple[float, float]]:
    """{architecture: (exploration core-hours, with the evaluation)} of the study at `path`."""
    out: dict[str, tuple[float, float]] = {}
    for spec in load_study(path).trials():
        if env is not None:
            spec = dataclasses.replace(spec, condition=dataclasses.replace(spec.condition, env=env))
        explore_only = dataclasses.replace(
            spec, evaluation=dataclasses.replace(spec.evaluation, goals=0)
        )
        a, b = out.get(spec.condition.arch, (0.0, 0.0))
        out[spec.condition.arch] = (
            a + trial_seconds(explore_only) / 3600,
            b + trial_seconds(spec) / 3600,
        )
    return out


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("studies", nargs="+", help="conditions files (.toml)")
    parser.add_argument("--env", help="run every condition in this backend")
    args = parser.parse_args(argv)
    for path in args.studies:
        rows = costs(path, args.env)
        print(
            f"{path}{f' (env {args.env})' if args.env else ''}: core-hours, exploration / "
            f"with evaluation"
        )
        for arch, (explore_h, total_h) in rows.items():
            print(f"  {arch:>12} {explore_h:8.2f} {total_h:8.2f}")
        print(
            f"  {'total':>12} {sum(r[0] for r in rows.values()):8.2f} "
            f"{sum(r[1] for r in rows.values()):8.2f}"
        )


if __name__ == "__main__":
    main()
