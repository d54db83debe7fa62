"""A study's results as arrays: a tiny sweep, its report's CSV tables read with the csv module
and numpy (with pandas installed, `pandas.read_csv(out / "trials.csv")` reads the same table).

    python examples/study_results.py [SWEEP_DIR]   a finished, reported sweep (default: run one)
"""

import csv
import sys
import tempfile
from pathlib import Path

import numpy as np

from macob.conditions import parse_study
from macob.report import write_report
from macob.sweep import sweep

STUDY = {
    "study": {"name": "tiny", "trials": 2, "iterations": 800, "checkpoint_every": 400},
    "evaluation": {"goals": 10, "models": ["NN"], "checkpoints": [0.0, 1.0]},
    "grid": {"architectures": ["RmB", "M-NN-AMB"], "noise": [0.0]},
}


def read_table(path: Path) -> dict[str, np.ndarray]:
    """A CSV table as columns: numbers as float arrays, the rest as string arrays."""
    with path.open(newline="") as file:
        rows = list(csv.DictReader(file))
    columns = {}
    for key in rows[0]:
        values = [row[key] for row in rows]
        try:
            columns[key] = np.array(values, dtype=float)
        except ValueError:
            columns[key] = np.array(values)
    return columns


def main(out: Path):
    if not (out / "trials.csv").is_file():
        sweep(parse_study(STUDY, "tiny"), out, workers=1, progress=False)
        write_report(out, video=False)
    trials = read_table(out / "trials.csv")  # one row per trial
    print(f"{len(trials['condition'])} trials; columns: {', '.join(trials)}")
    for condition in dict.fromkeys(trials["condition"]):
        rows = trials["condition"] == condition
        cells = trials["cells_magnetic1"][rows] + trials["cells_hookloop1"][rows]
        print(
            f"{condition}: cells per trial {cells.astype(int).tolist()}, median NN error "
            f"{np.median(trials['median_error_NN'][rows]):.3f}"
        )
    tests = read_table(out / "mannwhitney.csv")  # one row per comparison
    print(
        f"{len(tests['claim'])} comparisons; verdicts: "
        + ", ".join(
            f"{v} {int((tests['verdict'] == v).sum())}" for v in dict.fromkeys(tests["verdict"])
        )
    )


if __name__ == "__main__":
    with tempfile.TemporaryDirectory() as tmp:
        main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(tmp))
