"""Who moved what in a contact sweep: per architecture, the movements (summed over its trials)
that moved each stick and each object, and those that took an object to the sensory bound
(flung out of the box: a value of a moved object clipped there); with --per-trial, one row per
trial instead (condition, index, seed), for paired tests against a twin sweep on the same seeds
(experiments/contact-100k-rules.toml).

"Moved": one of the item's sensory values differs from its value after the rest command
(`macob.envs.probe.moved`). Writes a CSV and prints the same as a markdown table.

    PYTHONPATH=$PWD python experiments/contact_moved.py runs/contact \
        [--out docs/results/contact/moved.csv] [--per-trial]
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

import numpy as np

from macob import ARCHITECTURES, load_trial, make_env
from macob.envs.probe import moved, tool_items


def trial_counts(sweep: Path) -> list[dict]:
    """One row per finished trial of the sweep, in directory order: condition, index, seed,
    architecture, movements, {item: movements that moved it}, flung: movements leaving an
    object at the bound."""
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
        objects = np.concatenate([np.arange(env.layout.dim)[env.layout.slice(o.name)]
                                  for o in env.scene.objects])
        rest = env.execute(np.zeros(env.motor_dim))[objects]
        values = trial.sensory[:, objects]
        flung = ((np.abs(values) >= env.layout.bound) & (values != rest)).any(axis=1)
        rows.append({
            "condition": f"{path.parents[2].name}/{path.parents[1].name}",
            "index": int(path.parent.name.removeprefix("trial-")),
            "seed": trial.config["seed"],
            "architecture": trial.config["arch"],
            "movements": len(hits),
            **{item: int(hits[:, j].sum()) for j, item in enumerate(items)},
            "flung": int(flung.sum()),
        })
    return rows


def counts(sweep: Path) -> list[dict]:
    """One row per architecture (in the paper's order) with finished trials: trials, then the
    sums of `trial_counts` over its trials (movements, each item, flung)."""
    rows: dict[str, dict] = {}
    for trial in trial_counts(sweep):
        summed = [k for k in trial if k not in ("condition", "index", "seed", "architecture")]
        arch = trial["architecture"]
        row = rows.setdefault(arch, {"architecture": arch, "trials": 0, **dict.fromkeys(summed, 0)})
        row["trials"] += 1
        for key in summed:
            row[key] += trial[key]
    return [rows[a] for a in ARCHITECTURES if a in rows]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("sweep", type=Path)
    parser.add_argument("--out", type=Path, default=Path("docs/results/contact/moved.csv"))
    parser.add_argument("--per-trial", action="store_true", help="one row per trial")
    args = parser.parse_args()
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
        print("| " + " | ".join(f"{row[c]:,}" if isinstance(row[c], int) else row[c]
                                for c in columns) + " |")


if __name__ == "__main__":
    main()
