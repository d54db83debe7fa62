"""What a report commits of its trials, and the condition samples read back from it.

    goal_errors.npz   per-goal competence errors at the last checkpoint (float32, compressed):
                      condition (n_trials,) str, the condition of each trial as in table2.csv
                      index, seed (n_trials,) int64, the trial's index and seed
                      iterations (n_trials,) int64, the checkpoint's iteration count
                      errors (n_trials, n_models, n_spaces, n_goals) float32, in arm lengths
                      models (n_models,) str, e.g. "NN", "LWLR"; spaces (n_spaces,) str
    trials.csv        per trial: condition, seed, cells per Table I space, median error per model

`load_samples(dir, conditions)` reads them back as `ConditionSample`s, the input of every table
and test of the report: a reader holding the committed files recomputes the same numbers. Where
goal_errors.npz is absent (studies committed before it existed) the samples carry the per-trial
values of trials.csv only, and no pooled Table II value exists.
"""

from __future__ import annotations

import csv
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from macob.atomic import npz_bytes, write_bytes
from macob.conditions import Condition
from macob.evaluate.competence import SPACES
from macob.evaluate.exploration import TABLE_SPACES
from macob.evaluate.samples import ConditionSample
from macob.report.results import ConditionResult

GOAL_ERRORS = "goal_errors.npz"
TRIALS = "trials.csv"


def goal_error_arrays(
    conditions: Sequence[ConditionResult], models: Sequence[str]
) -> dict[str, np.ndarray]:
    """The arrays of goal_errors.npz (module docstring) of a sweep's `ConditionResult`s."""
    trials = [(r.condition.name, t) for r in conditions for t in r.trials]
    shape = (0, len(models), len(SPACES), 0)
    errors = (
        np.stack([t.errors[-1, [t.models.index(m) for m in models]] for _, t in trials])
        if trials
        else np.empty(shape, dtype=np.float32)
    )
    return {
        "condition": np.array([name for name, _ in trials], dtype=str),
        "index": np.array([t.spec.index for _, t in trials], dtype=np.int64),
        "seed": np.array([t.spec.seed for _, t in trials], dtype=np.int64),
        "iterations": np.array([int(t.checkpoints[-1]) for _, t in trials], dtype=np.int64),
        "errors": errors.astype(np.float32),
        "models": np.array(models, dtype=str),
        "spaces": np.array(SPACES, dtype=str),
    }


def write_goal_errors(path: Path, arrays: dict[str, np.ndarray]) -> None:
    """goal_errors.npz, compressed, written atomically."""
    write_bytes(path, npz_bytes(compressed=True, **arrays))


def read_goal_errors(path: Path) -> dict[str, np.ndarray]:
    """The arrays of a goal_errors.npz (no pickled objects)."""
    with np.load(path, allow_pickle=False) as data:
        return {key: data[key] for key in data.files}


def _read_trials(path: Path) -> list[dict]:
    with open(path, newline="") as handle:
        return list(csv.DictReader(handle))


def load_samples(
    directory: str | Path, conditions: list[Condition], models: Sequence[str]
) -> list[ConditionSample]:
    """One `ConditionSample` per condition (in the given order) from a report directory's
    trials.csv and, if present, goal_errors.npz; a condition without trials gets an empty one.
    The two files must hold the same trials (condition and index) in the same order."""
    directory = Path(directory)
    rows = _read_trials(directory / TRIALS) if (directory / TRIALS).is_file() else []
    stored = (
        read_goal_errors(directory / GOAL_ERRORS) if (directory / GOAL_ERRORS).is_file() else None
    )
    if stored is not None:
        listed = [(r["condition"], int(r["index"])) for r in rows]
        held = list(zip(stored["condition"].tolist(), stored["index"].tolist(), strict=True))
        if listed != held:
            raise ValueError(
                f"{directory / GOAL_ERRORS}: its trials are not those of "
                f"{directory / TRIALS} (condition, index), in the same order"
            )
        order = [stored["models"].tolist().index(m) for m in models]
    samples = []
    for condition in conditions:
        chosen = [i for i, r in enumerate(rows) if r["condition"] == condition.name]
        cells = np.array(
            [[int(rows[i][f"cells_{s}"]) for s in TABLE_SPACES] for i in chosen], dtype=np.int64
        ).reshape(len(chosen), len(TABLE_SPACES))
        trial_errors = {
            m: np.array([float(rows[i][f"median_error_{m}"]) for i in chosen]) for m in models
        }
        errors = None
        if stored is not None:
            picked = stored["errors"][chosen]
            errors = {
                m: picked[:, j].reshape(len(chosen), -1) for m, j in zip(models, order, strict=True)
            }
        samples.append(ConditionSample(condition, cells, trial_errors, errors))
    return samples
