"""TrialConfig: defaults in one place, checked on construction, config.json round trips (files
written before the regression setting included), conflicts for every setting, the regression
knob from a study, the CLI and explore() to the LWLR models."""

from __future__ import annotations

import copy
import dataclasses
import json

import numpy as np
import pytest

from macob.cli import main
from macob.conditions import PER_TRIAL, Condition, ConditionsError, parse_study
from macob.envs import make_env
from macob.exploration.architectures import Explorer
from macob.exploration.config import TrialConfig
from macob.exploration.store import ARRAYS, load_trial
from macob.exploration.trial import explore

VERSIONS = {
    "dm-control": "1.0.54",
    "macob": "0.1.0",
    "mujoco": "4.2.0",
    "numpy": "2.4.6",
    "python": "3.11.7",
    "scikit-learn": "1.9.1",
    "scipy": "1.17.1",
}
# config.json as main's code wrote it (no "regression"): a MuJoCo trial of the study in progress
MUJOCO = {
    "arch": "RmB",
    "checkpoint_every": 5000,
    "env": {
        "dmp": "G",
        "env": "mujoco",
        "noise": 0.1,
        "physics": {
            "servo_kp": [225000000.0] * 3,
            "servo_kv": [30000.0] * 3,
            "solimp": [0.99, 0.999, 0.001, 0.5, 2.0],
            "solref": [5e-05, 1.0],
            "substeps": 5,
            "timestep": 0.002,
        },
        "scene": "tool_arm_2d",
    },
    "interest_form": "code",
    "iterations": 100000,
    "modules": ["flat"],
    "motor_dim": 12,
    "seed": 2239320208080653199,
    "sensory_dim": 93,
    "sigma_ratio": 0.01,
    "versions": VERSIONS,
}
REFERENCE = {
    "arch": "M-NN-AMB",
    "checkpoint_every": 10000,
    "env": {"dmp": "G", "env": "reference", "noise": 0.0, "scene": "tool_arm_2d"},
    "interest_form": "paper",
    "iterations": 100000,
    "modules": ["hand", "stick1"],
    "motor_dim": 12,
    "seed": 7963613161958945572,
    "sensory_dim": 93,
    "sigma_ratio": 0.01,
    "versions": VERSIONS,
}
WRITTEN_BY_MAIN = {
    "mujoco": (
        MUJOCO,
        TrialConfig(
            "RmB",
            env="mujoco",
            noise=0.1,
            iterations=100000,
            seed=2239320208080653199,
            checkpoint_every=5000,
        ),
    ),
    "reference": (
        REFERENCE,
        TrialConfig(
            "M-NN-AMB", seed=7963613161958945572, checkpoint_every=10000, interest_form="paper"
        ),
    ),
}
# a value other than the default for every setting that changes results
OTHER = {
    "arch": "F-NN-RGB",
    "env": "mujoco",
    "noise": 0.1,
    "dmp": "A",
    "scene": "tool_arm_3d",
    "seed": 1,
    "interest_form": "paper",
    "sigma_ratio": 0.02,
    "regression": "pinv",
}


@pytest.mark.parametrize("name", list(WRITTEN_BY_MAIN))
def test_a_config_json_of_main_reads_back_to_its_trial_config(name):
    record, writer = WRITTEN_BY_MAIN[name]
    config = TrialConfig.from_json(copy.deepcopy(record))
    assert config.regression == "gram"  # no "regression": the normal equations
    assert config.conflicts(writer) == [] and writer.conflicts(config) == []
    assert dataclasses.replace(config, scene=None) == writer  # the scene as recorded
    again = config.to_json()
    assert {k: v for k, v in again.items() if k != "env"} == {
        **{k: record[k] for k in again if k not in ("env", "regression")},
        "regression": "gram",
    }
    assert again["env"] == {k: record["env"][k] for k in ("env", "noise", "dmp", "scene")}
    assert TrialConfig.from_json(again) == config
    assert TrialConfig.from_json(json.loads(json.dumps(again))) == config


def test_a_scene_file_round_trips_by_its_hash(tmp_path):
    scene = make_env("reference").scene.path
    (tmp_path / "scenes").mkdir()
    copied = tmp_path / "scenes" / "mine.xml"
    copied.write_bytes(scene.read_bytes())
    config = TrialConfig("RmB", scene=str(copied))
    assert config.scene == str(copied) and len(config.scene_sha256 or "") == 64
    record = config.to_json()
    record["env"]["scene"] = "../scenes/mine.xml"  # scene_record: relative to the trial
    trial_dir = tmp_path / "trial"
    assert TrialConfig.from_json(record, trial_dir) == config
    moved = TrialConfig.from_json(record)  # the file elsewhere: still the same scene by hash
    assert moved.scene == "../scenes/mine.xml" and moved.conflicts(config) == []
    copied.write_bytes(scene.read_bytes() + b"\n")
    changed = TrialConfig("RmB", scene=str(copied))
    assert moved.conflicts(changed) == [
        f"scene_sha256 {config.scene_sha256!r} (wanted {changed.scene_sha256!r})"
    ]


@pytest.mark.parametrize("name", list(OTHER))
def test_conflicts_name_every_setting_that_changes_results(name):
    base = TrialConfig("RmB", scene="tool_arm_2d")
    other = base.replace(**{name: OTHER[name]})
    value = getattr(other, name)
    assert base.conflicts(other) == [f"{name} {getattr(base, name)!r} (wanted {value!r})"]
    assert other.conflicts(base) == [f"{name} {value!r} (wanted {getattr(base, name)!r})"]
    assert base.conflicts(base) == []


def test_the_length_and_the_checkpoints_do_not_conflict():
    base = TrialConfig("RmB", iterations=100)
    assert base.conflicts(base.replace(iterations=900, checkpoint_every=7)) == []
    named = base.replace(scene="tool_arm_2d")  # None: whatever the environment's own is
    assert base.conflicts(named) == [] and named.conflicts(base) == []


def test_every_field_is_a_conflict_or_neutral():
    names = {f.name for f in dataclasses.fields(TrialConfig)}
    assert names == set(OTHER) | {"iterations", "checkpoint_every", "scene_sha256"}


@pytest.mark.parametrize(
    "changes, message",
    [
        ({"regression": "qr"}, "unknown regression route 'qr'; valid: gram, pinv"),
        ({"env": "mars"}, "unknown environment 'mars'; valid environments: reference, mujoco"),
        ({"interest_form": "x"}, "unknown interest form 'x'; valid: code, paper"),
        ({"arch": "XX"}, "unknown architecture 'XX'"),
        ({"iterations": 0}, "iterations must be an integer in 1..10,000,000, got 0"),
        ({"sigma_ratio": 2}, "sigma_ratio must be a number in [0, 1]"),
        ({"scene": "missing.xml"}, "scene file not found: missing.xml"),
    ],
)
def test_a_bad_setting_is_refused_on_construction(changes, message):
    with pytest.raises(ValueError) as error:
        TrialConfig(**{"arch": "RmB", **changes})
    assert message in str(error.value) and "\n" not in str(error.value)


def test_the_arch_is_stored_by_its_own_name_and_conditions_share_the_defaults():
    assert TrialConfig("m-nn-amb").arch == "M-NN-AMB"
    shared = {f.name for f in dataclasses.fields(TrialConfig)} - set(PER_TRIAL)
    condition = Condition(name="c", arch="RmB")
    for name in shared:  # a Condition holds every trial setting, with TrialConfig's default
        assert getattr(condition, name) == getattr(TrialConfig("RmB"), name), name
    assert condition.config(5) == TrialConfig("RmB", seed=5)


def test_a_study_sets_the_regression():
    data = {
        "study": {"name": "s", "regression": "pinv", "trials": 1},
        "condition": [{"arch": "M-LWLR-AMB"}, {"arch": "RmB", "regression": "gram"}],
    }
    specs = parse_study(data).trials()
    assert [spec.config.regression for spec in specs] == ["pinv", "gram"]
    data["study"]["regression"] = "qr"
    with pytest.raises(
        ConditionsError,
        match=r"\[study\] regression: unknown value 'qr'; "
        "valid choices: gram, pinv",
    ):
        parse_study(data)


def test_the_explorer_passes_the_regression_to_its_lwlr_models():
    layout = make_env("reference").layout
    for regression in ("gram", "pinv"):
        explorer = Explorer(
            "M-LWLR-AMB", layout, 12, np.random.default_rng(0), regression=regression
        )
        assert {m.model.regression for m in explorer.modules} == {regression}
    nn = Explorer("M-NN-AMB", layout, 12, np.random.default_rng(0), regression="pinv")
    assert not hasattr(nn.modules[0].model, "regression")


def test_explore_takes_a_trial_config_or_its_keywords(tmp_path):
    config = TrialConfig("M-NN-RMB", iterations=60, seed=3, checkpoint_every=25)
    a = explore(config, out=tmp_path / "a")
    b = explore("M-NN-RMB", iterations=60, seed=3, checkpoint_every=25, out=tmp_path / "b")
    for name in ARRAYS:
        key = {"module": "module_index", "goal": "goals", "interest": "interests"}.get(name, name)
        np.testing.assert_array_equal(getattr(a, key), getattr(b, key))
    assert a.config == {**b.config, "versions": a.config["versions"]}
    assert a.config["regression"] == "gram"
    with pytest.raises(ValueError, match="not both"):
        explore(config, seed=4, out=tmp_path / "c")
    assert not (tmp_path / "c").exists()


def test_the_cli_records_the_regression(tmp_path, capsys):
    out = tmp_path / "t"
    assert (
        main(
            [
                "explore",
                "--arch",
                "F-LWLR-RGB",
                "--iterations",
                "30",
                "--regression",
                "pinv",
                "--out",
                str(out),
                "--quiet",
            ]
        )
        == 0
    )
    assert json.loads((out / "config.json").read_text())["regression"] == "pinv"
    capsys.readouterr()
    assert (
        main(
            ["explore", "--arch", "F-LWLR-RGB", "--iterations", "30", "--out", str(out), "--quiet"]
        )
        == 2
    )
    assert "differs in: regression 'pinv' (wanted 'gram')" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exited:  # argparse's usage error, one line
        main(
            [
                "explore",
                "--arch",
                "RmB",
                "--iterations",
                "3",
                "--regression",
                "qr",
                "--out",
                str(tmp_path / "u"),
            ]
        )
    assert exited.value.code == 2 and "invalid choice: 'qr'" in capsys.readouterr().err
    assert not (tmp_path / "u").exists()


def test_a_trial_written_without_regression_resumes_bit_identically(tmp_path):
    """A directory of main's code (config.json without "regression") is resumed, not refused,
    and the resumed trial equals one run in one go."""
    out = tmp_path / "old"
    explore("M-NN-AMB", iterations=80, seed=2, checkpoint_every=40, out=out)
    record = json.loads((out / "config.json").read_text())
    del record["regression"]
    (out / "config.json").write_text(json.dumps(record, indent=2, sort_keys=True))
    resumed = explore("M-NN-AMB", iterations=140, seed=2, checkpoint_every=40, out=out)
    whole = explore("M-NN-AMB", iterations=140, seed=2, checkpoint_every=40, out=tmp_path / "new")
    np.testing.assert_array_equal(resumed.motor, whole.motor)
    np.testing.assert_array_equal(resumed.interests, whole.interests)
    stored = json.loads((out / "config.json").read_text())
    assert "regression" not in stored and stored["iterations"] == 140
    assert load_trial(out).iterations == 140
