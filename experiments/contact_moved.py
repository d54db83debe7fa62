"""Who moved what in a contact sweep: per architecture, the movements (summed over its trials)
that moved each stick and each object, that moved any object ("objects"), and those that took an
object to the sensory bound (flung out of the box: a value of a moved object clipped there);
with --per-trial, one row per trial instead (condition, index, seed).

"Moved": one of the item's sensory values differs from its value after the rest command
(`macob.envs.probe.moved`). Writes a CSV and prints the same as a markdown table.

--paired A B compares two --per-trial CSVs of studies that ran the same seeds in two worlds
(experiments/contact-100k.toml and its rule-based twin contact-100k-rules.toml), the trial pair
as the unit: per architecture and measure (each item's count, "objects", "flung"), the two
worlds' medians over the pairs, the median and the mean of the pairs' differences A - B (the
mean is the test's statistic), and the exact two-sided sign-flip permutation test of the
differences (`macob.report.compare.two_sided`, floor 2 / 2^pairs), Holm-adjusted within each
measure over the architectures (each measure is one question: does the world change how often
this moves?). Pairs match by condition and seed.

    PYTHONPATH=$PWD python experiments/contact_moved.py runs/contact \
        [--out docs/results/contact/moved.csv] [--per-trial]
    PYTHONPATH=$PWD python experiments/contact_moved.py --paired contact.csv rules.csv \
        --labels contact rules --out docs/results/contact-100k/moved_against_rules.csv
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

import numpy as np

from macob import ARCHITECTURES, load_trial, make_env
from macob.envs.probe import moved, tool_items
from macob.report.compare import holm, two_sided

KEYS = ("condition", "index", "seed", "architecture")


def trial_counts(sweep: Path) -> list[dict]:
    """One row per finished trial of the sweep, in directory order: condition, index, seed,
    architecture, movements, {item: movements that moved it}, objects: movements that moved
    an object, flung: movements leaving an object at the bound."""
    rows = []
    envs: dict[str, object] = {}
    for path in sorted(sweep.glob("*/noise-*/trial-*/config.json")):
        trial = load_trial(path.parent)
        if not trial.finished:
            continue
        name = trial.config["env"]["env"]
        env = envs.setdefault(name, make_env(name, seed=0))
        items = tool_items(env)
        hits = moved(env, trial.sensory, items)
        objects = np.concatenate(
            [np.arange(env.layout.dim)[env.layout.slice(o.name)] for o in env.scene.objects]
        )
        rest = env.execute(np.zeros(env.motor_dim))[objects]
        values = trial.sensory[:, objects]
        changed = values != rest
        flung = ((np.abs(values) >= env.layout.bound) & changed).any(axis=1)
        rows.append(
            {
                "condition": f"{path.parents[2].name}/{path.parents[1].name}",
                "index": int(path.parent.name.removeprefix("trial-")),
                "seed": trial.config["seed"],
                "architecture": trial.config["arch"],
                "movements": len(hits),
                **{item: int(hits[:, j].sum()) for j, item in enumerate(items)},
                "objects": int(changed.any(axis=1).sum()),
                "flung": int(flung.sum()),
            }
        )
    return rows


def counts(sweep: Path) -> list[dict]:
    """One row per architecture (in the paper's order) with finished trials: trials, then the
    sums of `trial_counts` over its trials (movements, each item, objects, flung)."""
    rows: dict[str, dict] = {}
    for trial in trial_counts(sweep):
        summed = [k for k in trial if k not in KEYS]
        arch = trial["architecture"]
        row = rows.setdefault(arch, {"architecture": arch, "trials": 0, **dict.fromkeys(summed, 0)})
        row["trials"] += 1
        for key in summed:
            row[key] += trial[key]
    return [rows[a] for a in ARCHITECTURES if a in rows]


def read_rows(path: Path) -> list[dict]:
    """A --per-trial CSV's rows, the counts as ints."""
    with open(path, newline="") as f:
        return [
            {k: v if k in KEYS else int(v) for k, v in row.items()} for row in csv.DictReader(f)
        ]


def paired_rows(a: list[dict], b: list[dict], labels: tuple[str, str] = ("A", "B")) -> list[dict]:
    """The module docstring's --paired table from two studies' per-trial rows: one row per
    architecture (the paper's order) and measure, for the trials both ran (same condition and
    seed)."""
    twins = {(r["condition"], r["seed"]): r for r in b}
    pairs = [
        (r, twins[r["condition"], r["seed"]]) for r in a if (r["condition"], r["seed"]) in twins
    ]
    if not pairs:
        raise ValueError("no trial of the same condition and seed in both: nothing to pair")
    measures = [k for k in pairs[0][0] if k not in KEYS and k != "movements"]
    rows = []
    for measure in measures:
        family = []
        for arch in ARCHITECTURES:
            chosen = [(x, y) for x, y in pairs if x["architecture"] == arch]
            if not chosen:
                continue
            va = np.array([x[measure] for x, _ in chosen], dtype=float)
            vb = np.array([y[measure] for _, y in chosen], dtype=float)
            p, _, floor = two_sided(va, vb, paired=True)
            family.append(
                {
                    "architecture": arch,
                    "measure": measure,
                    "pairs": len(chosen),
                    f"median_{labels[0]}": float(np.median(va)),
                    f"median_{labels[1]}": float(np.median(vb)),
                    "median_difference": float(np.median(va - vb)),
                    "mean_difference": float(np.mean(va - vb)),
                    "p_two_sided": p,
                    "p_floor": floor,
                }
            )
        for row, adjusted in zip(family, holm([r["p_two_sided"] for r in family]), strict=True):
            row["p_holm"] = float(adjusted)
            row["verdict"] = (
                "no difference shown"
                if adjusted >= 0.05
                else f"{labels[0]} {'more' if row['mean_difference'] > 0 else 'fewer'}"
            )
        rows += family
    return rows


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("sweep", type=Path, nargs="?")
    parser.add_argument("--out", type=Path, default=Path("docs/results/contact/moved.csv"))
    parser.add_argument("--per-trial", action="store_true", help="one row per trial")
    parser.add_argument(
        "--paired",
        type=Path,
        nargs=2,
        metavar=("A", "B"),
        help="compare two --per-trial CSVs of the same seeds in two worlds",
    )
    parser.add_argument("--labels", nargs=2, default=("A", "B"), metavar=("A", "B"))
    args = parser.parse_args()
    if (args.sweep is None) == (args.paired is None):
        parser.error("give a sweep directory or --paired A B (two --per-trial CSVs), not both")
    if args.paired:
        try:
            rows = paired_rows(*(read_rows(p) for p in args.paired), labels=tuple(args.labels))
        except (OSError, ValueError, KeyError) as error:
            parser.error(f"--paired {args.paired[0]} {args.paired[1]}: {error}")
    else:
        rows = trial_counts(args.sweep) if args.per_trial else counts(args.sweep)
    if not rows:
        raise SystemExit(f"no finished trial under {args.sweep}")
    columns = list(rows[0])
    with open(args.out, "w", newline="") as f:
        writer = csv.DictWriter(f, columns)
        writer.writeheader()
        writer.writerows(rows)
    print("| " + " | ".join(columns) + " |")
    print("|" + "---|" * len(columns))
    for row in rows:
        print("| " + " | ".join(cell(row[c]) for c in columns) + " |")


def cell(value: object) -> str:
    """A markdown cell: counts and medians from 100 on with thousands separators, smaller
    numbers (p-values) to 3 figures."""
    if isinstance(value, int):
        return f"{value:,}"
    if isinstance(value, float):
        return f"{value:,.0f}" if abs(value) >= 100 else f"{value:.3g}"
    return str(value)


if __name__ == "__main__":
    main()
