"""Conditions files: the shipped studies, trial seeds, and one clear error per mistake."""

from __future__ import annotations

from pathlib import Path

import pytest

from macob.conditions import ConditionsError, load_study, parse_study, trial_seed
from macob.exploration.architectures import ARCHITECTURES

EXPERIMENTS = Path(__file__).parents[1] / "experiments"

MINIMAL = """
[study]
name = "mini"
trials = 2
iterations = 50

[grid]
architectures = ["RmB", "M-NN-AMB"]
noise = [0.0, 0.1]
"""


def write(tmp_path, text: str) -> Path:
    path = tmp_path / "study.toml"
    path.write_text(text)
    return path


def test_iros2016_is_the_papers_study():
    study = load_study(EXPERIMENTS / "iros2016.toml")
    assert len(study.conditions) == 14
    assert {(c.arch, c.noise) for c in study.conditions} == {
        (a, n) for a in ARCHITECTURES for n in (0.0, 0.1)
    }
    for c in study.conditions:
        assert (c.trials, c.iterations, c.env, c.dmp) == (100, 100_000, "reference", "G")
        assert c.interest_form == "code" and c.sigma_ratio == 0.01
    assert study.evaluation.goals == 1000
    assert study.evaluation.models == ("NN", "LWLR")
    assert study.evaluation.checkpoints == (0.0, 0.25, 0.5, 0.75, 1.0)
    assert len(study.trials()) == 1400


def test_quick_has_the_same_conditions_on_the_reference_world():
    quick = load_study(EXPERIMENTS / "quick.toml")
    paper = load_study(EXPERIMENTS / "iros2016.toml")
    assert [(c.arch, c.noise) for c in quick.conditions] == [
        (c.arch, c.noise) for c in paper.conditions
    ]
    assert {c.env for c in quick.conditions} == {"reference"}
    assert {(c.trials, c.iterations) for c in quick.conditions} == {(4, 10_000)}
    assert quick.evaluation.models == ("NN", "LWLR")


def test_trial_seeds_are_stable_and_recorded(tmp_path):
    study = load_study(write(tmp_path, MINIMAL))
    trials = study.trials()
    assert len(trials) == 8 and len({t.seed for t in trials}) == 8
    first = trials[0]
    assert first.seed == trial_seed(0, "RmB/noise-0", 0) == 7581485223586785512
    assert str(first.path) == "RmB/noise-0/trial-000"
    assert str(trials[-1].path) == "M-NN-AMB/noise-0.1/trial-001"
    # Reordering or adding conditions does not change a trial's seed.
    reordered = load_study(
        write(tmp_path, MINIMAL.replace('["RmB", "M-NN-AMB"]', '["M-NN-RMB", "M-NN-AMB", "RmB"]'))
    )
    seeds = {t.label: t.seed for t in reordered.trials()}
    assert all(seeds[t.label] == t.seed for t in trials)
    # The study seed draws another set.
    other = load_study(write(tmp_path, MINIMAL.replace('name = "mini"', 'name = "mini"\nseed = 1')))
    assert other.trials()[0].seed != first.seed


def test_single_conditions_override_the_study_settings(tmp_path):
    study = load_study(
        write(
            tmp_path,
            MINIMAL
            + """
[[condition]]
arch = "M-LWLR-AMB"
noise = 0.1
name = "mujoco/amb-noisy"
env = "mujoco"
iterations = 20
""",
        )
    )
    c = study.condition("mujoco/amb-noisy")
    assert (c.arch, c.noise, c.env, c.iterations, c.trials) == ("M-LWLR-AMB", 0.1, "mujoco", 20, 2)
    assert study.condition("RmB/noise-0").env == "reference"


@pytest.mark.parametrize(
    "text, where, expected",
    [
        (
            MINIMAL.replace("iterations = 50", "iteration = 50"),
            "[study] iteration",
            "unknown key 'iteration'; valid keys: name, description, seed, env, dmp, trials, "
            "iterations",
        ),
        (
            MINIMAL.replace('"RmB"', '"RMB"'),
            "[grid] architectures",
            "unknown value 'RMB'; valid choices: RmB, F-NN-RGB, F-LWLR-RGB, M-NN-RMB, M-NN-AMB, "
            "M-LWLR-RMB, M-LWLR-AMB",
        ),
        (
            MINIMAL.replace("trials = 2", "trials = 0"),
            "[study] trials",
            "an integer in 1..10,000, got 0",
        ),
        (
            MINIMAL.replace("trials = 2", 'trials = "2"'),
            "[study] trials",
            "an integer in 1..10,000, got '2'",
        ),
        (
            MINIMAL.replace("trials = 2", "trials = 1000000000"),
            "[study] trials",
            "an integer in 1..10,000, got 1000000000",
        ),
        (
            MINIMAL.replace("trials = 2", "trials = 2.0"),
            "[study] trials",
            "an integer in 1..10,000, got 2.0",
        ),
        (
            MINIMAL.replace("iterations = 50", "iterations = 12345678901234567890123456"),
            "[study] iterations",
            "an integer in 1..10,000,000, got 12345678901234567890123456",
        ),
        (
            MINIMAL.replace("iterations = 50", "iterations = 50\ncheckpoint_every = 0"),
            "[study] checkpoint_every",
            "an integer in 1..10,000,000, got 0",
        ),
        (
            MINIMAL.replace("iterations = 50", "iterations = 50\nsigma_ratio = inf"),
            "[study] sigma_ratio",
            "a number in [0, 1], got inf",
        ),
        (
            MINIMAL.replace("iterations = 50", "iterations = 50\nsigma_ratio = nan"),
            "[study] sigma_ratio",
            "a number in [0, 1], got nan",
        ),
        (
            MINIMAL.replace("[0.0, 0.1]", "[0.0, -0.1]"),
            "[grid] noise",
            "a number in [0, 10] (stick-angle std, units of pi), got -0.1",
        ),
        (
            MINIMAL.replace("[0.0, 0.1]", "[0.0, 1e308]"),
            "[grid] noise",
            "a number in [0, 10] (stick-angle std, units of pi), got 1e+308",
        ),
        (
            MINIMAL
            + "".join(
                f'[[condition]]\narch = "RmB"\nname = "c{i}"\ntrials = 10000\n' for i in range(10)
            ),
            "conditions",
            "100,008 trials in all; a study holds at most 100,000",
        ),
        (
            MINIMAL.replace('name = "mini"', 'name = "mini"\nenv = "gazebo"'),
            "[study] env",
            "unknown value 'gazebo'; valid choices: reference, mujoco",
        ),
        (
            MINIMAL.replace('name = "mini"', 'name = "mini"\ndmp = "C"'),
            "[study] dmp",
            "valid choices: A, B, G",
        ),
        (
            MINIMAL + "[evaluation]\ngoals = 5000\n",
            "[evaluation] goals",
            "an integer in 1..1000, got 5000",
        ),
        (
            MINIMAL + '[evaluation]\nmodels = ["NN", "GP"]\n',
            "[evaluation] models",
            "unknown value 'GP'; valid choices: NN, LWLR",
        ),
        (
            MINIMAL + "[evaluation]\ncheckpoints = [0.5, 0.25]\n",
            "[evaluation] checkpoints",
            "must be increasing",
        ),
        (
            MINIMAL + "[extra]\nx = 1\n",
            "top level extra",
            "unknown key 'extra'; valid keys: study, evaluation, grid, condition",
        ),
        (
            MINIMAL + '[[condition]]\narch = "RmB"\n',
            "[[condition]] #1 name",
            "duplicate condition 'RmB/noise-0'",
        ),
        (MINIMAL + "[[condition]]\nnoise = 0.1\n", "[[condition]] #1 arch", "missing"),
        (
            MINIMAL + '[[condition]]\narch = "RmB"\nname = "../x"\n',
            "[[condition]] #1 name",
            "relative path",
        ),
        ("[study]\ntrials = 2\n", "[study] name", "missing"),
        ('[study]\nname = "x"\n', "conditions", "none given"),
    ],
)
def test_mistakes_are_one_clear_error(tmp_path, text, where, expected):
    path = write(tmp_path, text)
    with pytest.raises(ConditionsError) as error:
        load_study(path)
    message = str(error.value)
    assert message.startswith(f"{path}: {where}: "), message
    assert expected in message, message


def test_unreadable_files(tmp_path):
    with pytest.raises(ConditionsError, match="conditions file not found"):
        load_study(tmp_path / "missing.toml")
    with pytest.raises(ConditionsError, match=f"{tmp_path} is a directory, not a conditions"):
        load_study(tmp_path)
    path = write(tmp_path, "[study\nname = 1")
    with pytest.raises(ConditionsError, match=f"{path}: invalid TOML"):
        load_study(path)


def test_cli_reports_a_bad_file_in_one_line(tmp_path, capsys):
    from macob.cli import main

    path = write(tmp_path, MINIMAL.replace("trials = 2", "trials = -3"))
    assert main(["sweep", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert err == f"macob: error: {path}: [study] trials: must be an integer in 1..10,000, got -3"
    assert not (tmp_path / "out").exists()


def test_a_byte_order_mark_is_read(tmp_path):
    """Windows editors may start a UTF-8 file with a BOM (EF BB BF): the same study."""
    plain = load_study(write(tmp_path, MINIMAL))
    (tmp_path / "bom.toml").write_bytes(b"\xef\xbb\xbf" + MINIMAL.encode())
    assert load_study(tmp_path / "bom.toml").trials() == plain.trials()


def test_parse_study_without_a_file():
    study = parse_study({"study": {"name": "x"}, "condition": [{"arch": "RmB"}]})
    assert study.source is None and study.conditions[0].name == "RmB/noise-0"
