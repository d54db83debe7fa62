"""The semantics version of the worlds in config.json (`Environment.config()["semantics"]`):
what each world records, how the records written before it read (`upgrade_config`), and that a
trial directory written by that code still loads, evaluates and resumes without a conflict."""

import json

import numpy as np
import pytest

from macob import explore, make_env
from macob.envs import BACKENDS, upgrade_config
from macob.evaluate.competence import evaluate_trial
from macob.exploration.store import load_trial
from macob.exploration.trial import TrialConfigError, config_conflicts


def test_every_world_records_its_version():
    """The 2-D kinematic and rule-based worlds are at their first version; the 3-D and contact
    worlds at 2 (the table and the speed limit; main's code wrote that as physics_version),
    "mujoco" on the 3-D scene as "mujoco-3d"."""
    versions = {name: make_env(name).config()["semantics"] for name in BACKENDS}
    assert versions == {
        "reference": 1,
        "mujoco": 1,
        "mujoco-3d": 2,
        "mujoco-contact": 2,
        "mujoco-3d-contact": 2,
    }
    spatial = make_env("mujoco", scene="tool_arm_3d").config()
    assert spatial["semantics"] == 2
    assert {k: v for k, v in spatial.items() if k != "env"} == {
        k: v for k, v in make_env("mujoco-3d").config().items() if k != "env"
    }
    assert all("physics_version" not in make_env(name).config() for name in BACKENDS)


def test_records_before_the_table_conflict_with_the_new_physics():
    """A 3-D or contact trial recorded before the table and the speed limit (neither version
    key nor speed_limit) conflicts with one asked now, so no study mixes them; one recorded by
    main's code (physics_version 2) does not; the 2-D rule-based world's record is unchanged."""
    for name in ("mujoco-3d", "mujoco-3d-contact", "mujoco-contact"):
        config = make_env(name, seed=0).config()
        assert config["semantics"] == 2 and config["physics"]["speed_limit"] == 10.0
        physics = {k: v for k, v in config["physics"].items() if k != "speed_limit"}
        before = {k: v for k, v in config.items() if k != "semantics"} | {"physics": physics}
        conflicts = config_conflicts({"arch": "RmB", "env": before}, {"arch": "RmB", "env": config})
        assert "semantics 1 (wanted 2)" in conflicts, conflicts
        main = {k: v for k, v in config.items() if k != "semantics"} | {"physics_version": 2}
        assert config_conflicts({"env": main}, {"env": config}) == []
    config = make_env("mujoco", seed=0).config()
    assert config["semantics"] == 1 and "speed_limit" not in config["physics"]


def test_upgrade_config():
    assert upgrade_config({"env": "mujoco", "noise": 0.0}) == {
        "env": "mujoco",
        "noise": 0.0,
        "semantics": 1,
    }
    assert upgrade_config({"env": "mujoco-3d", "physics_version": 2}) == {
        "env": "mujoco-3d",
        "semantics": 2,
    }
    record = {"env": "mujoco-3d", "semantics": 3}
    assert upgrade_config(record) is record  # (today's records as they are)
    assert upgrade_config({"env": "x", "semantics": 3, "physics_version": 2}) == {
        "env": "x",
        "semantics": 3,
    }


def as_main_wrote_it(path) -> bytes:
    """Rewrite a trial's config.json as main's code wrote it (no "semantics"; the 3-D and
    contact worlds' "physics_version" 2); its bytes."""
    file = path / "config.json"
    config = json.loads(file.read_text())
    env = {}
    for key, value in config["env"].items():
        if key == "semantics":
            if value > 1:
                env["physics_version"] = value
            continue
        env[key] = value
    file.write_text(json.dumps(config | {"env": env}, indent=2, sort_keys=True))
    return file.read_bytes()


@pytest.mark.parametrize("name", ["reference", "mujoco-3d"])
def test_a_directory_written_by_main_loads_evaluates_and_resumes(name, tmp_path):
    out = tmp_path / "trial"
    explore(arch="M-NN-RMB", env=name, iterations=40, seed=3, out=out, checkpoint_every=20)
    written = as_main_wrote_it(out)
    trial = load_trial(out)
    assert trial.motor.shape[0] == 40
    again = explore(arch="M-NN-RMB", env=name, iterations=40, seed=3, out=out, checkpoint_every=20)
    assert again.finished and (out / "config.json").read_bytes() == written  # left alone
    competence = evaluate_trial(out, n_goals=3, checkpoints=(1.0,))
    assert np.isfinite(competence.errors).all()
    longer = explore(arch="M-NN-RMB", env=name, iterations=60, seed=3, out=out, checkpoint_every=20)
    fresh = explore(
        arch="M-NN-RMB",
        env=name,
        iterations=60,
        seed=3,
        out=tmp_path / "fresh",
        checkpoint_every=20,
    )
    for field in ("motor", "sensory", "module_index", "goals", "interests"):
        np.testing.assert_array_equal(getattr(longer, field), getattr(fresh, field))
    env = json.loads((out / "config.json").read_text())["env"]
    assert env["semantics"] == BACKENDS[name].semantics[make_env(name).scene.dim]
    assert "physics_version" not in env  # (rewritten for the longer trial: today's record)
    with pytest.raises(TrialConfigError, match="semantics"):
        old = json.loads((out / "config.json").read_text())
        old["env"]["semantics"] = 7
        (out / "config.json").write_text(json.dumps(old))
        explore(arch="M-NN-RMB", env=name, iterations=60, seed=3, out=out, checkpoint_every=20)
