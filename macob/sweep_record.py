"""A sweep directory's record: `sweep.json` (the study, its evaluation and every trial's seed,
then one entry per run of the sweep) and a copy of the conditions file.

The sweep writes it; the report and the sweep read it back (`read_sweep`) and ask which of its
trials are finished and evaluated (`is_evaluated`).
"""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path

from macob.atomic import read_json, write_json, write_text
from macob.conditions import Condition, Evaluation, Study, TrialSpec
from macob.evaluate.competence import SUMMARY_FILE, evaluation_settings
from macob.explore.plugins import import_plugins

SWEEP_FILE = "sweep.json"
CONDITIONS_COPY = "conditions.toml"


def write_sweep_record(out: Path, study: Study):
    """sweep.json (the study and every trial's seed) and a copy of the conditions file."""
    out.mkdir(parents=True, exist_ok=True)
    if study.source is not None:
        write_text(out / CONDITIONS_COPY, Path(study.source).read_text())
    history = read_json(out / SWEEP_FILE).get("runs", []) if (out / SWEEP_FILE).is_file() else []
    write_json(out / SWEEP_FILE, {"runs": history,
        "study": study.name, "description": study.description, "seed": study.seed,
        "source": None if study.source is None else str(study.source),
        "evaluation": asdict(study.evaluation),
        "conditions": [asdict(c) for c in study.conditions],
        "trials": [{"condition": t.condition.name, "index": t.index, "seed": t.seed,
                    "path": str(t.path)} for t in study.trials()]})


def read_sweep(out: str | Path) -> tuple[Study, list[TrialSpec]]:
    """The study a sweep directory was run with (from its sweep.json) and its trials."""
    out = Path(out)
    file = out / SWEEP_FILE
    if not file.is_file():
        raise FileNotFoundError(f"{out} is not a sweep directory (no {SWEEP_FILE}); "
                                "run `macob sweep FILE --out DIR` first")
    data = read_json(file)
    if (out / "config.json").is_file() or not isinstance(data, dict) or "conditions" not in data:
        raise ValueError(f"{out} is not a sweep directory ({file} is not a sweep's record; a "
                         "trial directory?); give the directory of `macob sweep FILE --out DIR`")
    evaluation = Evaluation(**{k: tuple(v) if isinstance(v, list) else v
                               for k, v in data["evaluation"].items()})
    conditions = tuple(Condition(**c) for c in data["conditions"])
    import_plugins(dict.fromkeys(spec for c in conditions for spec in c.imports))
    study = Study(name=data["study"], conditions=conditions, evaluation=evaluation,
                  description=data.get("description", ""), seed=data.get("seed", 0),
                  source=None if data.get("source") is None else Path(data["source"]))
    return study, study.trials()


def is_evaluated(out: Path, spec: TrialSpec) -> bool:
    """The trial is explored to the study's length and evaluated with the study's settings
    (its chunks are not verified here: `TrialStore.verify`)."""
    path = out / spec.path
    state, config = path / "state.json", path / "config.json"
    if not (state.is_file() and config.is_file() and (path / SUMMARY_FILE).is_file()):
        return False
    config = read_json(config)
    if read_json(state)["iterations"] < max(config["iterations"], spec.condition.iterations):
        return False
    e = spec.evaluation
    wanted = evaluation_settings(config, e.goals, e.models, e.checkpoints)
    return read_json(path / SUMMARY_FILE).get("settings") == wanted
