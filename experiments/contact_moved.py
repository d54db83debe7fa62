"""Who moved what in a contact sweep: per architecture, the movements (summed over its trials)
that moved each stick and each object, and those that took an object to the sensory bound
(flung out of the box: a value of a moved object clipped there).

"Moved": one of the item's sensory values differs from its value after the rest command
(`macob.envs.probe.moved`). Writes a CSV and prints the same as a markdown table.

    PYTHONPATH=$PWD python experiments/contact_moved.py runs/contact \
        [--out docs/results/contact/moved.csv]
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

import numpy as np

from macob import ARCHITECTURES, load_trial, make_env
from macob.envs.probe import moved, tool_items


def counts(sweep: Path) -> list[dict]:
    """One row per architecture (in the paper's order) with finished trials: trials,
    movements, {item: movements that moved it}, flung: movements leaving an object at the
    bound."""
    rows: dict[str, dict] = {}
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
        arch = trial.config["arch"]
        row = rows.setdefault(arch, {"architecture": arch, "trials": 0, "movements": 0,
                                     **dict.fromkeys(items, 0), "flung": 0})
        row["trials"] += 1
        row["movements"] += len(hits)
        for j, item in enumerate(items):
            row[item] += int(hits[:, j].sum())
        row["flung"] += int(flung.sum())
    return [rows[a] for a in ARCHITECTURES if a in rows]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("sweep", type=Path)
    parser.add_argument("--out", type=Path, default=Path("docs/results/contact/moved.csv"))
    args = parser.parse_args()
    rows = counts(args.sweep)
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
