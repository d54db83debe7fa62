"""A sweep directory's record: `sweep.json` (the study, its evaluation and every trial's seed,
then one entry per run of the sweep) and a copy of the conditions file.

The sweep writes it; the report and the sweep read it back (`read_sweep`) and ask what state
each of its trials is in (`trial_status`: `TrialDir.status` with the study's evaluation).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace
from pathlib import Path
from typing import Any

from macob.atomic import DamagedRecordError, read_json, write_json, write_text
from macob.conditions import ConditionsError, Evaluation, Study, TrialSpec, parse_study
from macob.evaluate.competence import evaluation_settings, stored_settings
from macob.exploration.trialdir import TrialDir, TrialStatus

SWEEP_FILE = "sweep.json"
TRIAL_RECORD = "sweep.json"  # a trial's record of its runs, in its directory
CONDITIONS_COPY = "conditions.toml"


def _check_runs(record: object) -> None:
    """A record with a "runs" list of JSON objects (sweep.json of a sweep or of a trial)."""
    if not isinstance(record, dict):
        raise ValueError(f"expected a JSON object, got {type(record).__name__}")
    runs = record.get("runs", [])
    if not (isinstance(runs, list) and all(isinstance(run, dict) for run in runs)):
        raise ValueError("'runs' must be a list of JSON objects")


def _check_trial_record(record: Any) -> None:
    """A trial's sweep.json: its runs, each with its iterations and times."""
    _check_runs(record)
    for run in record.get("runs", []):
        for key in ("from_iteration", "explore_seconds", "evaluate_seconds"):
            value = run.get(key)
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise ValueError(f"a run's {key!r} must be a number, got {value!r}")


def _check_sweep_record(record: Any) -> None:
    """A sweep's sweep.json: the study's name, evaluation and conditions, and its runs."""
    _check_runs(record)
    if not isinstance(record.get("study"), str):
        raise ValueError("'study' must be the study's name")
    if not isinstance(record.get("evaluation"), dict):
        raise ValueError("'evaluation' must be a JSON object")
    conditions = record.get("conditions")
    if not (
        isinstance(conditions, list) and conditions and all(isinstance(c, dict) for c in conditions)
    ):
        raise ValueError("'conditions' must be a non-empty list of JSON objects")


def read_trial_record(path: Path) -> dict:
    """A trial's sweep.json (condition, index, seed, runs), checked: DamagedRecordError."""
    return read_json(path, _check_trial_record)


def write_sweep_record(out: Path, study: Study) -> str | None:
    """sweep.json (the study and every trial's seed) and a copy of the conditions file.

    A damaged sweep.json is rewritten from the study (its history of runs is lost); the line
    that says so is returned (else None).
    """
    out.mkdir(parents=True, exist_ok=True)
    if study.source is not None:
        write_text(out / CONDITIONS_COPY, Path(study.source).read_text())
    history, healed = [], None
    if (out / SWEEP_FILE).is_file():
        try:
            history = read_json(out / SWEEP_FILE, _check_runs).get("runs", [])
        except DamagedRecordError as damage:
            healed = f"{damage}; rewritten from the conditions file (its history of runs is lost)"
    write_json(
        out / SWEEP_FILE,
        {
            "runs": history,
            "study": study.name,
            "description": study.description,
            "seed": study.seed,
            "source": None if study.source is None else str(study.source),
            "evaluation": asdict(study.evaluation),
            "conditions": [asdict(c) for c in study.conditions],
            "trials": [
                {
                    "condition": t.condition.name,
                    "index": t.index,
                    "seed": t.seed,
                    "path": str(t.path),
                }
                for t in study.trials()
            ],
        },
    )
    return healed


def append_run(out: Path, run: dict) -> None:
    """Append one run of the sweep (wall time, executor, counts) to its sweep.json."""
    record = read_json(out / SWEEP_FILE, _check_runs)
    record.setdefault("runs", []).append(run)
    write_json(out / SWEEP_FILE, record)


def read_sweep(out: str | Path) -> tuple[Study, list[TrialSpec]]:
    """The study a sweep directory was run with (from its sweep.json) and its trials."""
    out = Path(out)
    file = out / SWEEP_FILE
    if not file.is_file():
        raise FileNotFoundError(
            f"{out} is not a sweep directory (no {SWEEP_FILE}); "
            "run `macob sweep FILE --out DIR` first"
        )
    if (out / "config.json").is_file():
        raise ValueError(
            f"{out} is not a sweep directory ({file} is not a sweep's record; a "
            "trial directory?); give the directory of `macob sweep FILE --out DIR`"
        )
    data = read_json(file, _check_sweep_record)
    # the scenes and plugins are checked where they are used: a scene as recorded (its path
    # relative to the trials, macob.scene), the plugins imported at the study level
    recorded = data["conditions"]
    conditions = [{k: v for k, v in c.items() if k not in ("imports", "scene")} for c in recorded]
    imports = list(dict.fromkeys(i for c in recorded for i in c.get("imports") or ()))
    try:
        study = parse_study(
            {
                "study": {
                    "name": data["study"],
                    "seed": data.get("seed", 0),
                    "description": data.get("description", ""),
                    **({"imports": imports} if imports else {}),
                },
                "evaluation": data["evaluation"],
                "condition": conditions,
            },
            str(file),
        )
    except (ConditionsError, TypeError, AttributeError) as error:
        raise DamagedRecordError(file, str(error).removeprefix(f"{file}: ")) from None
    scenes = tuple(
        replace(condition, scene=c.get("scene"), imports=tuple(c.get("imports") or ()))
        for condition, c in zip(study.conditions, recorded, strict=True)
    )
    source = data.get("source")
    study = replace(study, conditions=scenes, source=None if source is None else Path(source))
    return study, study.trials()


@dataclass(frozen=True)
class StudyEvaluation:
    """A study's evaluation as `TrialDir.status` asks for it (`EvaluationCheck`)."""

    evaluation: Evaluation

    def holds(self, path: Path, config: dict) -> bool:
        """Whether the trial at `path` (config.json `config`) holds a competence result with
        the study's settings (a damaged summary does not: it is recomputed)."""
        e = self.evaluation
        return stored_settings(path) == evaluation_settings(
            config, e.goals, e.models, e.checkpoints
        )


def trial_status(out: Path, spec: TrialSpec) -> TrialStatus:
    """`TrialDir.status` of a study's trial in the sweep directory `out`."""
    return TrialDir(out / spec.path).status(spec.config, StudyEvaluation(spec.evaluation))
