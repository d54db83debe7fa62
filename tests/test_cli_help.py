"""What a newcomer meets first: --version, python -m macob, --help defaults, architecture names."""

import argparse
import json
import os
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

import macob
from macob.cli import build_parser, main
from macob.exploration.architectures import ARCHITECTURES, architecture

ROOT = Path(__file__).resolve().parents[1]


def run_module(*args):
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run(
        [sys.executable, "-m", "macob", *args], capture_output=True, text=True, env=env, timeout=120
    )


def commands():
    (action,) = [a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction)]
    return action.choices


def flat_help(parser) -> str:
    return " ".join(parser.format_help().split())


def test_version_from_python_m_macob():
    done = run_module("--version")
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == f"macob {macob.version()}"
    assert re.fullmatch(r"\d+\.\d+\.\d+.*", macob.version())


def test_the_version_has_one_source():
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert "version" not in project["project"] and "version" in project["project"]["dynamic"]
    assert project["tool"]["setuptools"]["dynamic"]["version"] == {"attr": "macob.__version__"}


def test_python_m_macob_without_a_command_prints_the_usage():
    done = run_module()
    assert done.returncode == 2
    assert done.stderr.startswith("usage: macob") and "explore" in done.stderr


def test_every_option_with_a_default_shows_it():
    checked = 0
    for name, parser in commands().items():
        text = flat_help(parser)
        for action in parser._actions:
            if not action.option_strings or action.default == argparse.SUPPRESS:
                continue
            if action.required or action.default is None or action.default is False:
                continue
            shown = action.default
            if isinstance(shown, list | tuple):  # as the user types it
                shown = " ".join(map(str, shown))
            assert f"(default: {shown})" in text, (name, action.dest)
            checked += 1
    assert checked >= 12


@pytest.mark.parametrize(
    "command, option, default",
    [
        ("explore", "--seed", "0"),
        ("explore", "--checkpoint-every", "2000"),
        ("explore", "--env", "reference"),
        ("render", "--env", "mujoco"),
        ("render", "--fps", "25"),
        ("render", "--size", "480"),
        ("render", "--seed", "0"),
        ("evaluate", "--goals", "1000"),
        ("evaluate", "--models", "NN,LWLR"),
        ("compare", "--labels", "A B"),
    ],
)
def test_named_defaults(command, option, default):
    text = flat_help(commands()[command]).split(" options: ", 1)[1]
    entry = text.split(f" {option} ", 1)[1].split(" --", 1)[0]  # this option's help
    assert entry.endswith(f"(default: {default})"), entry


def test_every_option_has_help():
    for name, parser in commands().items():
        for action in parser._actions:
            assert action.help, (name, action.dest)


def test_explore_help_describes_iterations():
    assert "length of the trial" in flat_help(commands()["explore"])


@pytest.mark.parametrize("spelling", ["m-nn-amb", "M-nn-Amb", " M-NN-AMB ", "rmb", "f-lwlr-rgb"])
def test_architecture_names_in_any_case(spelling):
    found = architecture(spelling)
    assert found is ARCHITECTURES[found.name]
    assert found.name.casefold() == spelling.strip().casefold()


@pytest.mark.parametrize(
    "typo, suggestion",
    [
        ("M-NN-ABM", "M-NN-AMB"),
        ("MNN-AMB", "M-NN-AMB"),
        ("M-LWLR-AM", "M-LWLR-AMB"),
        ("F-NN-RBG", "F-NN-RGB"),
    ],
)
def test_a_typo_is_answered_with_the_closest_names(typo, suggestion):
    with pytest.raises(ValueError, match=rf"did you mean {suggestion}\b"):
        architecture(typo)


def test_an_unrelated_name_lists_the_architectures():
    with pytest.raises(ValueError) as error:
        architecture("curious")
    assert "did you mean" not in str(error.value)
    assert all(name in str(error.value) for name in ARCHITECTURES)


def test_cli_explore_normalises_the_name(tmp_path, capsys):
    out = tmp_path / "t"
    assert (
        main(["explore", "--arch", "m-nn-amb", "--iterations", "30", "--out", str(out), "--quiet"])
        == 0
    )
    assert json.loads((out / "config.json").read_text())["arch"] == "M-NN-AMB"
    assert "M-NN-AMB on reference: 30 iterations" in capsys.readouterr().out


def test_cli_explore_suggests_on_a_typo(tmp_path, capsys):
    assert (
        main(
            [
                "explore",
                "--arch",
                "M-NN-ABM",
                "--iterations",
                "30",
                "--out",
                str(tmp_path / "t"),
                "--quiet",
            ]
        )
        == 2
    )
    error = capsys.readouterr().err
    assert error.startswith("macob: error: unknown architecture 'M-NN-ABM'; did you mean M-NN-AMB")
    assert not (tmp_path / "t").exists()
