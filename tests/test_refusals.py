"""Absurd or mistyped values given to the API are refused in one line, never truncated or cast,
and nothing is written; a full disk names the file it could not write."""

from __future__ import annotations

import errno
import os
import shutil

import gymnasium as gym
import numpy as np
import pytest

import macob.gym  # noqa: F401  (registers the environments)
from macob import atomic, exploration_cells, explore, make_env
from macob.cli import main
from macob.sweep import sweep

RUN = {"arch": "RmB", "iterations": 20}


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"iterations": 10.7}, "iterations must be an integer in 1..10,000,000, got 10.7"),
        ({"iterations": True}, "iterations must be an integer in 1..10,000,000, got True"),
        ({"iterations": 10**26}, "iterations must be an integer in 1..10,000,000, got 100,000,"),
        ({"seed": 2.9}, "seed must be an integer >= 0, got 2.9"),
        ({"seed": -1}, "seed must be an integer >= 0, got -1"),
        (
            {"checkpoint_every": 2.5},
            "checkpoint_every must be an integer in 1..10,000,000, got 2.5",
        ),
        (
            {"sigma_ratio": -0.1},
            "sigma_ratio must be a number in [0, 1] (exploration noise std / "
            "motor range), got -0.1",
        ),
        ({"sigma_ratio": float("nan")}, "sigma_ratio must be a number in [0, 1]"),
        ({"sigma_ratio": "0.01"}, "sigma_ratio must be a number in [0, 1]"),
        ({"sigma_ratio": 1j}, "sigma_ratio must be a number in [0, 1]"),
        (
            {"noise": 1e308},
            "noise must be a number in [0, 10] (stick-angle std, units of pi), got 1e+308",
        ),
        ({"noise": float("inf")}, "noise must be a number in [0, 10]"),
        ({"dmp": ""}, "unknown DMP variant ''; valid variants: A, B, G"),
        ({"out": ""}, "explore() needs an output directory (out=...), got ''"),
    ],
)
def test_explore_refuses_instead_of_truncating(tmp_path, monkeypatch, kwargs, message):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ValueError) as error:
        explore(**{**RUN, "out": tmp_path / "t", **kwargs})
    assert message in str(error.value) and "\n" not in str(error.value)
    assert not any(tmp_path.iterdir())  # no config.json, no .lock


def test_numpy_integers_are_integers(tmp_path):
    trial = explore(
        arch="RmB",
        iterations=np.int64(20),
        seed=np.uint8(2),
        checkpoint_every=np.int32(10),
        out=tmp_path / "t",
    )
    assert trial.iterations == 20 and trial.config["seed"] == 2


def test_a_sweep_out_must_be_named(tmp_path, monkeypatch):
    (tmp_path / "s.toml").write_text(
        '[study]\nname = "s"\ntrials = 1\niterations = 10\n[[condition]]\narch = "RmB"\n'
    )
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ValueError, match="the sweep needs an output directory"):
        sweep(tmp_path / "s.toml", "", progress=False)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.toml"]


@pytest.mark.parametrize("env_name", ["reference", "mujoco"])
def test_complex_motor_commands_are_refused(env_name):
    env = make_env(env_name)
    motor = np.full(12, 0.5) + 0.1j
    for run in (env.execute, env.trajectory):
        with pytest.raises(ValueError, match="motor command must be real numbers"):
            run(motor)
    with pytest.raises(ValueError, match="motor command must be real numbers"):
        env.execute_many(motor[None])


@pytest.mark.parametrize("value", [np.inf, -np.inf, np.nan, 0.5 + 1j])
def test_the_servo_env_refuses_what_it_cannot_follow(value):
    env = gym.make("macob/ToolArm-v0").unwrapped
    env.reset(seed=0)
    action = np.zeros(4)
    action = action.astype(complex) if isinstance(value, complex) else action
    action[1] = value
    with pytest.raises(ValueError, match="action (holds a non-finite value at index|must be real)"):
        env.step(action)


@pytest.mark.parametrize("value", [np.inf, 0.5 + 1j])
def test_the_movement_env_refuses_what_it_cannot_run(value):
    env = gym.make("macob/ToolArmMovement-v0").unwrapped
    env.reset(seed=0)
    action = np.zeros(12, dtype=type(value))
    action[3] = value
    with pytest.raises(ValueError, match="motor command"):
        env.step(action)


def test_exploration_cells_refuses_nan_rows():
    points = np.zeros((5, 2))
    assert exploration_cells(points) == 1
    points[3, 1] = np.nan
    with pytest.raises(ValueError, match=r"row 3 holds NaN or inf \(1 of 5 rows\)"):
        exploration_cells(points)


def test_render_refuses_an_absurd_frame_size():
    from macob.envs.render import RenderError

    env = make_env("mujoco")
    with pytest.raises(RenderError, match=r"frame width and height must be 2..4096 pixels"):
        env.render_frames(np.zeros(12), size=(100_000, 100_000))


def test_a_full_disk_names_the_report_file(tmp_path, monkeypatch, capsys):
    """ENOSPC at the fsync of the report's files: one line naming the file, exit 2."""
    study = (
        '[study]\nname = "full"\ntrials = 1\niterations = 30\n[evaluation]\ngoals = 3\n'
        'models = ["NN"]\n[[condition]]\narch = "RmB"\n'
    )
    (tmp_path / "full.toml").write_text(study)
    sweep(tmp_path / "full.toml", tmp_path / "sw", workers=1, progress=False)
    before = {p: p.read_bytes() for p in (tmp_path / "sw").rglob("*") if p.is_file()}
    real_fsync = os.fsync

    def full(fd):
        if os.readlink(f"/proc/self/fd/{fd}").endswith(".tmp"):
            raise OSError(errno.ENOSPC, "No space left on device")
        real_fsync(fd)

    monkeypatch.setattr(atomic.os, "fsync", full)
    assert main(["report", str(tmp_path / "sw"), "--no-video"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert err.startswith(f"macob: error: cannot write {tmp_path / 'sw'}/")
    assert err.endswith(": the disk is full")
    after = {p: p.read_bytes() for p in (tmp_path / "sw").rglob("*") if p.is_file()}
    assert {p: v for p, v in after.items() if p in before} == before
    assert not [p for p in after if p.name.endswith(".tmp")]
    shutil.rmtree(tmp_path / "sw")
