"""What the report uses of a sweep directory: per condition, its finished and evaluated trials.

`collect(out)` reads the sweep's record (`macob.sweep_record`), then every trial that is finished
and evaluated through its `TrialStore` (verified: a damaged chunk raises DamagedTrialError naming
it), its exploration summary and its competence; the others are listed as unfinished.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from macob.conditions import Condition, Study, TrialSpec
from macob.evaluate.competence import load_competence
from macob.evaluate.exploration import TABLE_SPACES
from macob.evaluate.replay import NNReplay, nn_replay
from macob.evaluate.summary import exploration_summary
from macob.exploration.store import TrialStore, load_trial
from macob.exploration.trialdir import TrialDir, TrialStatus
from macob.sweep_record import read_sweep, read_trial_record, trial_status


@dataclass
class TrialResult:
    """What the report uses of one trial.

    cells: {space: cells reached} in the Table I spaces; curve_x: (P,) iteration counts and
    curves: {space: (P,)} cells reached at them; checkpoints: (C,) iteration counts of the
    competence checkpoints; errors: (C, M, S, G) float32 competence errors (arm lengths) per
    checkpoint, model, space and goal. Its arrays and config: `TrialStore(path)`.
    """

    spec: TrialSpec
    path: Path
    iterations: int
    cells: dict[str, int]
    curve_x: np.ndarray
    curves: dict[str, np.ndarray]
    checkpoints: np.ndarray
    errors: np.ndarray  # (C, M, S, G)
    models: tuple[str, ...]
    explore_seconds: float | None
    evaluate_seconds: float | None
    versions: dict = field(default_factory=dict)
    seconds: float = 0.0  # every recorded run of its exploration and evaluation, in all
    replay: NNReplay | None = None

    def final_errors(self, model: str) -> np.ndarray:
        """The errors of `model` at the last checkpoint, (S * G,)."""
        return self.errors[-1, self.models.index(model)].ravel()


@dataclass
class ConditionResult:
    """A condition of the sweep, its planned trial count, its finished and evaluated trials and
    the labels of the others."""

    condition: Condition
    planned: int
    trials: list[TrialResult] = field(default_factory=list)
    unfinished: list[str] = field(default_factory=list)

    def pooled_cells(self) -> np.ndarray:
        """Cells of every trial and space, (trials * spaces,)."""
        return np.array([t.cells[s] for t in self.trials for s in TABLE_SPACES])

    def pooled_errors(self, model: str) -> np.ndarray:
        """The last checkpoint's errors of `model` over every trial, space and goal."""
        return np.concatenate([t.final_errors(model) for t in self.trials])


def _seconds(path: Path) -> tuple[float | None, float | None, float]:
    """Explore and evaluate time of a trial run in one go (None when resumed or unknown), and
    the time of every recorded run of the trial in all (0 when unknown)."""
    record = path / "sweep.json"
    if not record.is_file():
        return None, None, 0.0
    runs = read_trial_record(record).get("runs", [])
    explore = [
        r["explore_seconds"] for r in runs if r["from_iteration"] == 0 and r["explore_seconds"]
    ]
    evaluate = [r["evaluate_seconds"] for r in runs if r["evaluate_seconds"]]
    total = sum(
        (r.get("explore_seconds") or 0.0) + (r.get("evaluate_seconds") or 0.0) for r in runs
    )
    return (explore[-1] if explore else None), (evaluate[-1] if evaluate else None), total


def collect(out: str | Path) -> tuple[Study, list[ConditionResult]]:
    """The sweep's study and, per condition, its finished and evaluated trials."""
    out = Path(out)
    study, specs = read_sweep(out)
    results = {c.name: ConditionResult(c, c.trials) for c in study.conditions}
    for spec in specs:
        path = out / spec.path
        result = results[spec.condition.name]
        status = trial_status(out, spec)  # its chunks verified
        if status is TrialStatus.DAMAGED:
            TrialDir(path).verify()  # the damaged record or chunk, named in one line
        if status is not TrialStatus.EVALUATED:
            result.unfinished.append(spec.label)
            continue
        store = TrialStore(path)
        config = store.config()
        explored = exploration_summary(path)
        competence = load_competence(path)
        if competence is None:  # removed since is_evaluated found it
            raise ValueError(f"{path}: no {spec.label} competence result; evaluate it again")
        explore_s, evaluate_s, seconds = _seconds(path)
        replay = (
            nn_replay(load_trial(path), competence)
            if spec.condition.noise > 0 and "NN" in competence.models
            else None
        )
        result.trials.append(
            TrialResult(
                spec=spec,
                path=path,
                iterations=explored["iterations"],
                cells=explored["cells"],
                curve_x=np.array(explored["x"]),
                curves={s: np.array(v) for s, v in explored["curves"].items()},
                checkpoints=competence.iterations,
                errors=competence.errors.astype(np.float32),
                models=competence.models,
                explore_seconds=explore_s,
                evaluate_seconds=evaluate_s,
                versions=config.get("versions", {}),
                replay=replay,
                seconds=seconds,
            )
        )
    return study, list(results.values())
