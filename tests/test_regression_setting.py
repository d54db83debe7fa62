"""The `regression` trial setting ("gram" | "pinv"): the LWLR models get it, a trial records it,
a study, explore() and `macob explore` set it, and a trial or sweep written without it (today's
layout) is "gram": it loads, resumes and extends without a conflict."""

from __future__ import annotations

import json

import numpy as np
import pytest

from macob import explore
from macob.cli import main
from macob.conditions import ConditionsError, parse_study
from macob.envs import make_env
from macob.exploration.architectures import Explorer
from macob.exploration.trial import TrialConfigError
from macob.sweep import sweep
from macob.sweep_record import read_sweep

ARRAYS = ("motor", "sensory", "module_index", "goals", "interests")
LWLR = {"arch": "F-LWLR-RGB", "seed": 1, "checkpoint_every": 20}
STUDY = """
[study]
name = "routes"
trials = 1
iterations = 30
checkpoint_every = 10
{setting}

[evaluation]
goals = 3
models = ["NN"]
checkpoints = [1.0]

[[condition]]
arch = "F-LWLR-RGB"
"""


def same(a, b) -> bool:
    """Bit for bit (the goals of random iterations are NaN)."""
    return all(
        np.ascontiguousarray(getattr(a, k)).tobytes()
        == np.ascontiguousarray(getattr(b, k)).tobytes()
        for k in ARRAYS
    )


def drop_regression(config_file) -> None:
    """Rewrite a config.json as today's code writes it: without the "regression" key."""
    config = json.loads(config_file.read_text())
    del config["regression"]
    config_file.write_text(json.dumps(config, indent=2))


@pytest.mark.parametrize("arch", ["F-LWLR-RGB", "M-LWLR-AMB"])
def test_the_explorer_gives_its_route_to_every_lwlr_model(arch):
    env = make_env("reference")
    for route in ("gram", "pinv"):
        explorer = Explorer(
            arch, env.layout, env.motor_dim, np.random.default_rng(0), regression=route
        )
        assert {m.model.regression for m in explorer.modules} == {route}
    default = Explorer(arch, env.layout, env.motor_dim, np.random.default_rng(0))
    assert {m.model.regression for m in default.modules} == {"gram"}


def test_an_unknown_route_is_refused_in_one_line_and_writes_nothing(tmp_path):
    with pytest.raises(ValueError) as error:
        explore(**LWLR, iterations=20, out=tmp_path / "t", regression="lstsq")
    assert str(error.value) == "unknown regression route 'lstsq'; valid: gram, pinv"
    assert not any(tmp_path.iterdir())


def test_the_route_changes_an_lwlr_trial_after_motor_babbling_and_is_recorded(tmp_path):
    gram = explore(**LWLR, iterations=40, out=tmp_path / "gram")
    pinv = explore(**LWLR, iterations=40, out=tmp_path / "pinv", regression="pinv")
    assert (gram.config["regression"], pinv.config["regression"]) == ("gram", "pinv")
    assert json.loads((tmp_path / "pinv" / "config.json").read_text())["regression"] == "pinv"
    differs = (gram.motor != pinv.motor).any(axis=1)
    assert not differs[:10].any()  # the first 10 iterations are random motor babbling
    assert differs[10:].any()


def test_the_route_leaves_an_nn_trial_alone(tmp_path):
    run = {"arch": "M-NN-AMB", "seed": 2, "iterations": 60}
    assert same(
        explore(**run, out=tmp_path / "gram"),
        explore(**run, out=tmp_path / "pinv", regression="pinv"),
    )


def test_a_trial_written_without_the_key_is_gram_and_resumes_bit_identically(tmp_path):
    whole = explore(**LWLR, iterations=40, out=tmp_path / "whole")
    explore(**LWLR, iterations=20, out=tmp_path / "old")
    drop_regression(tmp_path / "old" / "config.json")
    before = (tmp_path / "old" / "config.json").read_bytes()
    with pytest.raises(TrialConfigError, match=r"differs in: regression 'gram' \(wanted 'pinv'\)"):
        explore(**LWLR, iterations=40, out=tmp_path / "old", regression="pinv")
    assert (tmp_path / "old" / "config.json").read_bytes() == before
    assert explore(**LWLR, iterations=20, out=tmp_path / "old").iterations == 20  # loads
    extended = explore(**LWLR, iterations=40, out=tmp_path / "old")  # extends, as "gram"
    assert same(extended, whole)
    assert "regression" not in json.loads((tmp_path / "old" / "config.json").read_text())


def test_a_study_sets_the_route_for_its_conditions_and_refuses_another():
    study = parse_study(
        {
            "study": {"name": "s", "regression": "pinv"},
            "condition": [{"arch": "M-LWLR-AMB"}, {"arch": "F-LWLR-RGB", "regression": "gram"}],
        },
        "s.toml",
    )
    assert [c.regression for c in study.conditions] == ["pinv", "gram"]
    assert (
        parse_study({"study": {"name": "s"}, "condition": [{"arch": "RmB"}]}, "s.toml")
        .conditions[0]
        .regression
        == "gram"
    )
    with pytest.raises(ConditionsError) as error:
        parse_study(
            {"study": {"name": "s", "regression": "qr"}, "condition": [{"arch": "RmB"}]}, "s.toml"
        )
    assert "s.toml: [study] regression" in str(error.value)
    assert "unknown value 'qr'; valid choices: gram, pinv" in str(error.value)


def test_a_sweep_runs_its_route_and_reads_todays_records_as_gram(tmp_path):
    (tmp_path / "pinv.toml").write_text(STUDY.format(setting='regression = "pinv"'))
    (tmp_path / "gram.toml").write_text(STUDY.format(setting=""))
    sweep(tmp_path / "pinv.toml", tmp_path / "pinv", progress=False)
    trial = tmp_path / "pinv" / "F-LWLR-RGB" / "noise-0" / "trial-000"
    assert json.loads((trial / "config.json").read_text())["regression"] == "pinv"
    assert read_sweep(tmp_path / "pinv")[0].conditions[0].regression == "pinv"

    sweep(tmp_path / "gram.toml", tmp_path / "old", progress=False)
    old = tmp_path / "old" / "F-LWLR-RGB" / "noise-0" / "trial-000"
    drop_regression(old / "config.json")  # as today's code writes a trial and its sweep.json
    record = json.loads((tmp_path / "old" / "sweep.json").read_text())
    for condition in record["conditions"]:
        del condition["regression"]
    (tmp_path / "old" / "sweep.json").write_text(json.dumps(record, indent=2))
    assert read_sweep(tmp_path / "old")[0].conditions[0].regression == "gram"
    with pytest.raises(ValueError, match=r"regression 'gram' \(wanted 'pinv'\)"):
        sweep(tmp_path / "pinv.toml", tmp_path / "old", progress=False)
    assert sweep(tmp_path / "gram.toml", tmp_path / "old", progress=False)  # no conflict
    assert main(["report", str(tmp_path / "old"), "--no-video"]) == 0


def test_the_command_line_sets_the_route_and_refuses_another_in_one_line(tmp_path, capsys):
    out = tmp_path / "t"
    assert (
        main(
            [
                "explore",
                "--arch",
                "F-LWLR-RGB",
                "--iterations",
                "15",
                "--out",
                str(out),
                "--regression",
                "pinv",
                "--quiet",
            ]
        )
        == 0
    )
    assert json.loads((out / "config.json").read_text())["regression"] == "pinv"
    capsys.readouterr()
    with pytest.raises(SystemExit) as exit:
        main(
            [
                "explore",
                "--arch",
                "F-LWLR-RGB",
                "--iterations",
                "15",
                "--out",
                str(tmp_path / "u"),
                "--regression",
                "svd",
            ]
        )
    err = capsys.readouterr().err.strip().splitlines()
    assert exit.value.code == 2 and len(err) == 1
    assert "--regression" in err[0] and "'svd'" in err[0]
    assert not (tmp_path / "u").exists()
