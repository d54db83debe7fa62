"""The registries (macob.exploration.registry) and the tutorial's out-of-package architecture
(examples/competence_babbling.py, docs/architectures.md) run through a study."""

import sys
from pathlib import Path

import numpy as np
import pytest

import macob
from macob.conditions import ConditionsError, load_study, parse_study
from macob.exploration.plugins import import_plugin
from macob.exploration.registry import ARCHITECTURES, CHOOSERS, architecture
from macob.sweep import sweep

ROOT = Path(__file__).resolve().parent.parent
STUDY = ROOT / "examples" / "competence_study.toml"


def test_the_paper_architectures_say_whether_their_chooser_reads_interest():
    reads = {
        name: architecture(name).reads_interest
        for name in (
            "RmB",
            "F-NN-RGB",
            "F-LWLR-RGB",
            "M-NN-RMB",
            "M-NN-AMB",
            "M-LWLR-RMB",
            "M-LWLR-AMB",
        )
    }
    assert reads == {
        "RmB": False,
        "F-NN-RGB": False,
        "F-LWLR-RGB": False,
        "M-NN-RMB": False,
        "M-NN-AMB": True,
        "M-LWLR-RMB": False,
        "M-LWLR-AMB": True,
    }
    assert not CHOOSERS["random"].reads_interest and CHOOSERS["prop"].reads_interest


def test_registering_refuses_clashes_and_unknown_parts():
    with pytest.raises(ValueError, match="already registered"):
        macob.register_architecture("M-NN-AMB", modular=True, model="LWLR", choice="prop")
    with pytest.raises(ValueError, match="only in letter case"):
        macob.register_architecture("m-nn-amb", modular=True, model="NN", choice="prop")
    with pytest.raises(ValueError, match="unknown sensorimotor model 'GP'; registered: NN, LWLR"):
        macob.register_architecture("M-GP-AMB", modular=True, model="GP", choice="prop")
    with pytest.raises(ValueError, match="unknown chooser 'softmax'"):
        macob.register_architecture("M-NN-SMB", modular=True, model="NN", choice="softmax")
    assert "M-GP-AMB" not in ARCHITECTURES and "M-NN-SMB" not in ARCHITECTURES
    # the same definition again is allowed (a plugin imported twice)
    again = macob.register_architecture("M-NN-AMB", modular=True, model="NN", choice="prop")
    assert again is ARCHITECTURES["M-NN-AMB"]


def test_a_registered_chooser_and_model_drive_an_explorer(tmp_path):
    calls = []

    def first_module(interests, rng):
        calls.append(interests.copy())
        return 0

    macob.register_chooser("test-first", first_module, reads_interest=True)
    macob.register_sensorimotor_model("test-nn", macob.learning.NNModel)
    macob.register_architecture("M-TEST-FIRST", modular=True, model="test-nn", choice="test-first")
    trial = macob.explore(arch="M-TEST-FIRST", iterations=60, seed=1, out=tmp_path / "t")
    assert len(calls) == 60 and (trial.module_index == 0).all()
    assert np.array_equal(np.array(calls), trial.interests)


def test_a_plugin_that_cannot_be_imported_is_named(tmp_path):
    data = {
        "study": {"name": "s", "imports": ["missing_plugin.py"]},
        "grid": {"architectures": ["RmB"], "noise": [0.0]},
    }
    with pytest.raises(
        ConditionsError,
        match=r"\[study\] imports: plugin file not found: .*"
        "missing_plugin.py",
    ):
        parse_study(data, "s.toml", base=tmp_path)
    data["study"]["imports"] = ["no_such_module_xyz"]
    with pytest.raises(ConditionsError, match="no module 'no_such_module_xyz'"):
        parse_study(data, "s.toml", base=tmp_path)


def test_the_tutorial_architecture_runs_in_a_study_beside_amb(tmp_path):
    study = load_study(STUDY)
    assert [c.arch for c in study.conditions] == ["M-NN-AMB", "M-NN-CMB"]
    assert architecture("M-NN-CMB").reads_interest
    result = sweep(study, tmp_path / "runs", workers=2, progress=False)
    assert result.done == 4 and not result.failures
    plugin = next(
        m for name, m in sys.modules.items() if name.startswith("macob_plugin_competence_babbling_")
    )
    for index in range(2):
        trial = macob.load_trial(tmp_path / "runs" / f"M-NN-CMB/noise-0/trial-{index:03d}")
        # the interests it chose from are the competences of its modules, recomputed here
        layout = trial.layout
        models = [plugin.CompetenceInterest(*layout.bounds(name)) for name in layout.names]
        expected = np.empty_like(trial.interests)
        for t in range(trial.iterations):
            expected[t] = [m.interest for m in models]
            chosen = trial.module_index[t]
            dims = layout.slice(layout.names[chosen])
            if not np.isnan(trial.goals[t, dims]).all():
                models[chosen].update(trial.goals[t, dims], trial.sensory[t, dims])
        np.testing.assert_array_equal(trial.interests, expected)
        assert (trial.interests[-1] > 0).all()  # every module was chosen with a goal
    amb = macob.load_trial(tmp_path / "runs" / "M-NN-AMB/noise-0/trial-000")
    assert not np.array_equal(amb.interests, trial.interests)


def test_the_tutorial_shows_the_example_module_as_it_is():
    code = (ROOT / "examples" / "competence_babbling.py").read_text().split('"""', 2)[2].strip()
    assert f"```python\n{code}\n```" in (ROOT / "docs" / "architectures.md").read_text()


def test_an_interest_model_without_update_many_works_unread_and_across_a_resume(tmp_path):
    plugin = import_plugin(str(ROOT / "examples" / "competence_babbling.py"))
    assert not hasattr(plugin.CompetenceInterest, "update_many")
    macob.register_architecture(
        "M-NN-CRMB", modular=True, model="NN", choice="random", interest="competence"
    )
    assert not architecture("M-NN-CRMB").reads_interest  # its updates wait for the commit
    whole = macob.explore(
        arch="M-NN-CRMB", iterations=600, seed=3, out=tmp_path / "whole", checkpoint_every=200
    )
    macob.explore(
        arch="M-NN-CRMB", iterations=300, seed=3, out=tmp_path / "parts", checkpoint_every=200
    )
    parts = macob.explore(
        arch="M-NN-CRMB", iterations=600, seed=3, out=tmp_path / "parts", checkpoint_every=200
    )
    for name in ("motor", "sensory", "module_index", "interests"):
        assert np.array_equal(getattr(whole, name), getattr(parts, name)), name
    assert whole.interests[-1].max() > 0
