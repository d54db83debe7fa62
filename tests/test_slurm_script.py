"""The job-array route without a scheduler: the script `--emit-slurm` writes, `--trial INDEX`
against the same trial of a sweep, and the refusals (tests/test_slurm.py submits to SLURM)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from macob.conditions import load_study
from macob.estimate import trial_seconds
from macob.exploration.store import load_trial
from macob.slurm import array_ranges, emit_slurm, run_indexed_trial, trial_at, wall_time
from macob.sweep import sweep

ROOT = Path(__file__).resolve().parents[1]
STUDY = """
[study]
name = "array"
trials = 2
iterations = 60
checkpoint_every = 20

[evaluation]
goals = 5
models = ["NN"]
checkpoints = [1.0]

[grid]
architectures = ["RmB", "M-NN-AMB"]
noise = [0.0]
"""


@pytest.fixture
def conditions(tmp_path) -> Path:
    file = tmp_path / "array.toml"
    file.write_text(STUDY)
    return file


def _macob(*args) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run(
        [sys.executable, "-m", "macob", *map(str, args)],
        capture_output=True,
        text=True,
        env=env,
        timeout=120,
    )


@pytest.mark.parametrize(
    ("indices", "expected"),
    [([0], "0"), ([0, 1, 2, 5, 7, 8], "0-2,5,7-8"), ([3, 5, 7], "3,5,7"), ([4, 5], "4-5")],
)
def test_array_ranges(indices, expected):
    assert array_ranges(indices) == expected


def test_wall_time_is_four_times_the_longest_estimate_in_whole_minutes(conditions):
    specs = load_study(conditions).trials()
    assert wall_time(specs) == "0:10:00"  # a minute's trials get the floor
    long = load_study(ROOT / "experiments" / "iros2016.toml").trials()
    minutes = -(-4 * max(trial_seconds(s) for s in long) // 60)
    assert wall_time(long) == f"{int(minutes) // 60}:{int(minutes) % 60:02d}:00"


def test_the_script_runs_every_unfinished_trial_by_its_index(conditions, tmp_path):
    out, script = tmp_path / "out", tmp_path / "job.sh"
    assert emit_slurm(conditions, out, script) == [0, 1, 2, 3]
    text = script.read_text()
    lines = text.splitlines()
    assert lines[0] == "#!/bin/bash"
    assert "#SBATCH --array=0-3" in lines and "#SBATCH --cpus-per-task=1" in lines
    assert f"#SBATCH --output={out.resolve()}/slurm-logs/%A_%a.out" in lines
    assert lines[-1] == (
        f"exec {sys.executable} -m macob sweep {conditions.resolve()} --out "
        f'{out.resolve()} --trial "$SLURM_ARRAY_TASK_ID" --quiet'
    )
    assert (out / "sweep.json").is_file() and (out / "slurm-logs").is_dir()

    spec, summary, ran = run_indexed_trial(conditions, out, 2)
    assert ran and spec == trial_at(load_study(conditions), 2)
    assert summary["label"] == spec.label == "M-NN-AMB/noise-0/trial-000"
    assert run_indexed_trial(conditions, out, 2)[2] is False
    assert emit_slurm(conditions, out, script) == [0, 1, 3]
    assert "#SBATCH --array=0-1,3" in script.read_text().splitlines()

    local = tmp_path / "local"
    sweep(conditions, local, workers=1, progress=False)
    a, b = load_trial(out / spec.path), load_trial(local / spec.path)
    for key in ("motor", "sensory", "module_index", "interests", "goals"):
        np.testing.assert_array_equal(getattr(a, key), getattr(b, key))


def test_the_cli_runs_one_trial_and_says_so(conditions, tmp_path):
    out = tmp_path / "out"
    done = _macob("sweep", conditions, "--out", out, "--trial", 1)
    assert done.returncode == 0, done.stderr
    spec = load_study(conditions).trials()[1]
    assert done.stdout.startswith(f"done {spec.label} (trial 1, seed {spec.seed}, ")
    again = _macob("sweep", conditions, "--out", out, "--trial", 1)
    assert again.stdout == f"{spec.label} is finished: left alone\n"


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (
            ["--trial", "4"],
            "--trial must be a trial index from 0 to 3 (study 'array' has 4 trials), got 4",
        ),
        (["--trial", "-1"], "--trial must be a trial index from 0 to 3"),
        (["--trial", "0", "--emit-slurm", "x.sh"], "--trial and --emit-slurm do not go together"),
        (["--trial", "0", "--workers", "2"], "--trial and --workers do not go together"),
        (
            ["--emit-slurm", "x.sh", "--scheduler", "tcp://127.0.0.1:1"],
            "--emit-slurm and --scheduler do not go together",
        ),
        (["--emit-slurm", "."], "--emit-slurm: . is a directory"),
    ],
)
def test_bad_array_options_are_one_line_and_write_nothing(conditions, tmp_path, args, message):
    out = tmp_path / "out"
    done = subprocess.run(
        [sys.executable, "-m", "macob", "sweep", str(conditions), "--out", str(out), *args],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
        timeout=120,
    )
    assert done.returncode == 2
    assert done.stderr.startswith(f"macob: error: {message}"), done.stderr
    assert len(done.stderr.splitlines()) == 1
    assert not out.exists() and not (tmp_path / "x.sh").exists()


def test_a_finished_study_has_nothing_to_submit(conditions, tmp_path):
    out = tmp_path / "out"
    sweep(conditions, out, workers=1, progress=False)
    with pytest.raises(ValueError, match="every one of the 4 trials .* is finished"):
        emit_slurm(conditions, out, tmp_path / "job.sh")
    assert not (tmp_path / "job.sh").exists()
