"""The table, the figure and the CPU times of a baselines experiment (`macob.gym.baselines`).

    python -m macob.gym.baselines_report DIR [--budget 5000]

reads DIR/runs/*/*.json and writes DIR/table.md (competence at the budget: the median over seeds
of each run's median error (m) over the goals, its seeds' range, the success rate (error < 0.1
m) and the runs in it), DIR/competence.png (median error against movements, one panel per
target, each method's median over its seeds with the range of the seeds as a band) and
DIR/cpu.md (the CPU time of every run). A method is in a cell only with the runs that finished;
the table names them.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from macob.atomic import read_json, write_text, write_with  # noqa: E402
from macob.envs import make_env  # noqa: E402
from macob.envs.goals import rest_positions  # noqa: E402
from macob.gym.baselines import AGENTS, EXPLORERS, TARGETS  # noqa: E402

METHODS = (*EXPLORERS, *AGENTS)
SUCCESS = 0.1  # m, the success distance of the goal envs
NEAR = 50  # movements: a checkpoint this close to the budget is at it (one PPO rollout: 41)
COLOURS = {
    "RmB": "tab:gray",
    "M-NN-AMB": "tab:blue",
    "M-LWLR-AMB": "tab:green",
    "SAC+HER": "tab:red",
    "PPO": "tab:orange",
}


def load_runs(out: Path) -> list[dict]:
    """Every finished run in out/runs, in a stable order."""
    return [read_json(p) for p in sorted((out / "runs").glob("*/*.json"))]


def curves(
    runs: list[dict], method: str, target: str
) -> tuple[np.ndarray, np.ndarray, list[int]] | None:
    """(sizes (C,), per-seed median errors (n, C), seeds) of one method on one target."""
    rows = [
        (r["seed"], r["sizes"], np.median(r["errors"][target], axis=1))
        for r in runs
        if r["method"] == method and target in r["errors"]
    ]
    if not rows:
        return None
    rows.sort(key=lambda row: row[0])
    return (
        np.array(rows[0][1], dtype=float),
        np.array([row[2] for row in rows]),
        [row[0] for row in rows],
    )


def at_budget(
    runs: list[dict], method: str, target: str, budget: int
) -> tuple[np.ndarray, np.ndarray, list[int]] | None:
    """(per-seed median errors, per-seed success rates, seeds) at the checkpoint of `budget`
    movements (the nearest, within NEAR of it), or None."""
    median, success, seeds = [], [], []
    for r in runs:
        if r["method"] != method or target not in r["errors"]:
            continue
        gaps = np.abs(np.array(r["sizes"], dtype=float) - budget)
        if gaps.min() > NEAR:
            continue
        errors = np.array(r["errors"][target][int(np.argmin(gaps))])
        median.append(np.median(errors))
        success.append(np.mean(errors < SUCCESS))
        seeds.append(r["seed"])
    return (np.array(median), np.array(success), seeds) if seeds else None


def moved_fraction(target: str, n: int = 10_000, seed: int = 0) -> float:
    """The share of n uniform random movements (reference env) after which the target is not
    at its rest position (farther than 1 mm): how often random babbling moves it at all."""
    env = make_env("reference")
    motor = np.random.default_rng(seed).uniform(-1.0, 1.0, (n, env.motor_dim))
    final = env.execute_many(motor)[:, env.layout.final_position(target)]
    rest = rest_positions(env.scene)[target]
    return float(np.mean(np.linalg.norm(final - rest, axis=1) > 1e-3))


def table(runs: list[dict], budget: int) -> str:
    """The markdown table of competence at `budget` movements."""
    moved = ", ".join(f"{t} {moved_fraction(t):.2%}" for t in TARGETS)
    lines = [
        f"Random movements that move the target at all (10,000, reference env): {moved}.",
        "",
        f"Competence after {budget:,} movements: median error (m) over the goals, median "
        f"over seeds [seeds' min - max]; success: share of goals within {SUCCESS} m, mean "
        f"over seeds; n: the seeds in the cell.",
        "",
        "| method | " + " | ".join(TARGETS) + " |",
        "|---|" + "---|" * len(TARGETS),
    ]
    for method in METHODS:
        cells = []
        for target in TARGETS:
            found = at_budget(runs, method, target, budget)
            if found is None:
                cells.append("not run")
                continue
            median, success, seeds = found
            cells.append(
                f"{np.median(median):.3f} [{median.min():.3f} - {median.max():.3f}], "
                f"success {success.mean():.0%}, n={len(seeds)} (seeds "
                f"{', '.join(map(str, seeds))})"
            )
        lines.append(f"| {method} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def cpu_table(runs: list[dict]) -> str:
    """The markdown table of every run's CPU time."""
    lines = ["| method | target | seed | movements | CPU s |", "|---|---|---|---|---|"]
    total = 0.0
    for r in runs:
        target = next(iter(r["errors"])) if r["method"] in AGENTS else "all four"
        lines.append(
            f"| {r['method']} | {target} | {r['seed']} | {r['movements']:,} | "
            f"{r['cpu_seconds']:.0f} |"
        )
        total += r["cpu_seconds"]
    lines.append(f"| all | | | | {total:.0f} ({total / 3600:.2f} core-hours) |")
    return "\n".join(lines) + "\n"


def figure(runs: list[dict], path: Path, budget: int) -> Path:
    """Median error against movements, one panel per target."""
    fig, axes = plt.subplots(1, len(TARGETS), figsize=(4.2 * len(TARGETS), 3.8), sharey=True)
    for ax, target in zip(axes, TARGETS, strict=True):
        for method in METHODS:
            found = curves(runs, method, target)
            if found is None:
                continue
            sizes, errors, seeds = found
            middle = np.median(errors, axis=0)
            ax.plot(
                sizes, middle, "o-", color=COLOURS[method], ms=3, label=f"{method} (n={len(seeds)})"
            )
            if len(seeds) > 1:
                ax.fill_between(
                    sizes,
                    errors.min(axis=0),
                    errors.max(axis=0),
                    color=COLOURS[method],
                    alpha=0.15,
                    lw=0,
                )
        ax.axvline(budget, color="k", lw=0.6, ls=":")
        ax.legend(fontsize=6, loc="lower left")  # n differs per target: a legend in each
        ax.set_title(target)
        ax.set_xlabel("movements")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("median competence error (m)")
    fig.suptitle(
        "Competence on the paper's goals (200 of the shared 1,000, [-1.5, 1.5]^2); "
        "line: median over seeds, band: the seeds' range",
        fontsize=9,
    )
    fig.tight_layout()
    write_with(path, lambda tmp: fig.savefig(tmp, dpi=110, format="png"), tmp_suffix=".png")
    plt.close(fig)
    return path


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m macob.gym.baselines_report", description=__doc__.split("\n\n")[0]
    )
    parser.add_argument("out", type=Path, help="the experiment's directory")
    parser.add_argument("--budget", type=int, default=5000, help="movements of the table")
    args = parser.parse_args(argv)
    runs = load_runs(args.out)
    if not runs:
        print(f"error: no finished runs in {args.out / 'runs'}", file=sys.stderr)
        return 2
    write_text(args.out / "table.md", table(runs, args.budget))
    write_text(args.out / "cpu.md", cpu_table(runs))
    figure(runs, args.out / "competence.png", args.budget)
    print((args.out / "table.md").read_text())
    return 0


if __name__ == "__main__":
    sys.exit(main())
