"""TrialDir.status on real directories (each of its six answers) and the sweep's plan of a mixed
study directory, resumed to the end."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from macob.cli import main
from macob.conditions import Evaluation, parse_study
from macob.evaluate.competence import evaluate_trial
from macob.exploration.config import TrialConfig
from macob.exploration.store import load_trial
from macob.exploration.trial import explore, explore_config
from macob.exploration.trialdir import TrialDir, TrialStatus
from macob.sweep import sweep
from macob.sweep_plan import plan
from macob.sweep_record import StudyEvaluation, read_sweep

CONFIG = TrialConfig("M-NN-AMB", iterations=120, seed=5, checkpoint_every=40)
EVALUATION = Evaluation(goals=3, models=("NN",))


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """A trial of CONFIG, explored, and a copy of it evaluated as EVALUATION."""
    root = tmp_path_factory.mktemp("trials")
    explore_config(CONFIG, root / "explored")
    shutil.copytree(root / "explored", root / "evaluated")
    e = EVALUATION
    evaluate_trial(root / "evaluated", e.goals, e.models, e.checkpoints)
    return root


def status(path):
    return TrialDir(path).status(CONFIG, StudyEvaluation(EVALUATION))


def test_absent(tmp_path):
    assert status(tmp_path / "none") is TrialStatus.ABSENT
    (tmp_path / "empty").mkdir()
    assert status(tmp_path / "empty") is TrialStatus.ABSENT


def test_partial(tmp_path):
    explore_config(CONFIG.replace(iterations=80), tmp_path / "t")
    assert status(tmp_path / "t") is TrialStatus.PARTIAL


def test_explored_and_evaluated(finished):
    assert status(finished / "explored") is TrialStatus.EXPLORED
    assert status(finished / "evaluated") is TrialStatus.EVALUATED
    assert TrialDir(finished / "evaluated").status(CONFIG) is TrialStatus.EXPLORED
    other = StudyEvaluation(Evaluation(goals=4, models=("NN",)))
    assert TrialDir(finished / "evaluated").status(CONFIG, other) is TrialStatus.EXPLORED


@pytest.mark.parametrize("damage", ["chunk", "state", "config"])
def test_damaged(finished, tmp_path, damage):
    trial = tmp_path / "t"
    shutil.copytree(finished / "evaluated", trial)
    file = {"chunk": "chunk_00000040_00000080.npz", "state": "state.json", "config": "config.json"}[
        damage
    ]
    (trial / file).write_bytes((trial / file).read_bytes()[:-40])
    assert status(trial) is TrialStatus.DAMAGED
    with pytest.raises(ValueError, match=f"{trial / file} is damaged"):
        TrialDir(trial).verify()


def test_conflicting(finished, tmp_path):
    assert TrialDir(finished / "explored").status(CONFIG.replace(seed=6)) is TrialStatus.CONFLICTING
    assert TrialDir(finished / "explored").conflicts(CONFIG.replace(seed=6, regression="pinv")) == [
        "seed 5 (wanted 6)",
        "regression 'gram' (wanted 'pinv')",
    ]
    shorter = CONFIG.replace(iterations=100)  # holds more iterations than asked
    assert TrialDir(finished / "explored").status(shorter) is TrialStatus.CONFLICTING
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "notes.txt").write_text("not a trial")
    assert status(tmp_path / "other") is TrialStatus.CONFLICTING


def test_a_directory_of_main_reads_as_explored_and_evaluated(finished, tmp_path):
    """config.json as main's code wrote it (no "regression"): the same trial."""
    trial = tmp_path / "t"
    shutil.copytree(finished / "evaluated", trial)
    record = json.loads((trial / "config.json").read_text())
    del record["regression"]
    (trial / "config.json").write_text(json.dumps(record, indent=2, sort_keys=True))
    assert status(trial) is TrialStatus.EVALUATED
    assert TrialDir(trial).status(CONFIG.replace(regression="pinv")) is TrialStatus.CONFLICTING


STUDY = {
    "study": {"name": "mixed", "trials": 5, "iterations": 120, "checkpoint_every": 40},
    "evaluation": {"goals": 3, "models": ["NN"]},
    "condition": [{"arch": "M-NN-AMB"}],
}


def test_the_plan_of_a_mixed_study_directory_and_its_resume(tmp_path):
    study = parse_study(STUDY)
    specs = study.trials()
    out = tmp_path / "sw"
    clean = tmp_path / "clean"
    sweep(study, clean, progress=False)
    shutil.copytree(clean / specs[0].path, out / specs[0].path)  # evaluated
    shutil.copytree(clean / specs[1].path, out / specs[1].path)  # explored only
    (out / specs[1].path / "competence.json").unlink()
    explore_config(specs[2].config.replace(iterations=80), out / specs[2].path)  # partial
    shutil.copytree(clean / specs[3].path, out / specs[3].path)  # damaged
    chunk = out / specs[3].path / "chunk_00000000_00000040.npz"
    chunk.write_bytes(chunk.read_bytes()[:-40])
    planned = plan(study, out.resolve())
    assert [t.status for t in planned.trials] == [
        TrialStatus.EVALUATED,
        TrialStatus.EXPLORED,
        TrialStatus.PARTIAL,
        TrialStatus.DAMAGED,
        TrialStatus.ABSENT,
    ]
    assert [s.index for s in planned.pending] == [1, 2, 3, 4]
    result = sweep(study, out, progress=False)
    assert result.skipped == 1 and len(result.results) == 4 and not result.failures
    for spec in specs:
        a, b = load_trial(out / spec.path), load_trial(clean / spec.path)
        np.testing.assert_array_equal(a.sensory, b.sensory)
        np.testing.assert_array_equal(a.interests, b.interests)
    assert {t.status for t in plan(study, out.resolve()).trials} == {TrialStatus.EVALUATED}

    explore(specs[4].config.replace(seed=1, iterations=40), out=tmp_path / "x")
    shutil.rmtree(out / specs[4].path)
    shutil.copytree(tmp_path / "x", out / specs[4].path)
    with pytest.raises(
        ValueError,
        match=f"holds trials of another study: {specs[4].label}: "
        f"seed 1 \\(wanted {specs[4].seed}\\)",
    ):
        plan(study, out.resolve())


def test_a_study_directory_of_main_is_planned_reported_and_resumed(tmp_path, capsys):
    """sweep.json and config.json as main's code wrote them (no "regression" anywhere): the plan
    finds every trial evaluated, the report reads them, a longer study extends them."""
    study = parse_study({**STUDY, "study": {**STUDY["study"], "trials": 2}})
    out = tmp_path / "sw"
    sweep(study, out, progress=False)
    record = json.loads((out / "sweep.json").read_text())
    for condition in record["conditions"]:
        del condition["regression"]
    (out / "sweep.json").write_text(json.dumps(record, indent=2, sort_keys=True))
    for spec in study.trials():
        config = json.loads((out / spec.path / "config.json").read_text())
        del config["regression"]
        (out / spec.path / "config.json").write_text(json.dumps(config, indent=2, sort_keys=True))
    read, specs = read_sweep(out)
    assert specs == study.trials()
    assert {t.status for t in plan(read, out.resolve()).trials} == {TrialStatus.EVALUATED}
    assert main(["report", str(out), "--no-video"]) == 0
    capsys.readouterr()
    longer = parse_study({**STUDY, "study": {**STUDY["study"], "trials": 2, "iterations": 160}})
    assert [t.status for t in plan(longer, out.resolve()).trials] == [TrialStatus.PARTIAL] * 2
    result = sweep(longer, out, progress=False)
    assert len(result.results) == 2 and not result.failures
    whole = tmp_path / "whole"
    sweep(longer, whole, progress=False)
    for spec in longer.trials():
        np.testing.assert_array_equal(
            load_trial(out / spec.path).sensory, load_trial(whole / spec.path).sensory
        )
