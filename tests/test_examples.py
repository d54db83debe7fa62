"""Every script in examples/ runs (as a user runs it) and prints what it says it does."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "examples"
EXPECTED = {  # script -> lines its output must contain
    "api_tour.py": [
        "motor 12-D -> sensory 93-D, 15 sensory spaces",
        "cells reached in 1500 iterations",
    ],
    "new_scene.py": [
        "reference: sensory 99-D, modules 16",
        "mujoco: sensory 99-D, modules 16",
        "movements move magnetic4",
    ],
    "new_architecture.py": [
        "M-NN-CMB: modular True, model NN, choice prop, interest competence, reads interest True",
        "M-NN-AMB: ",
        "M-NN-CMB: ",
    ],
    "trial_video.py": ["first to move stick1", "wrote discoveries.mp4"],
    "study_results.py": [
        "4 trials; columns: condition,",
        "RmB/noise-0: cells per trial",
        "M-NN-AMB/noise-0: cells per trial",
    ],
}


def test_every_example_is_tested():
    scripts = {p.name for p in EXAMPLES.glob("*.py")} - {"competence_babbling.py"}
    assert scripts == set(EXPECTED)


@pytest.mark.parametrize("script", sorted(EXPECTED))
def test_the_example_runs(script, tmp_path):
    ran = subprocess.run(
        [sys.executable, str(EXAMPLES / script), str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=600,
        cwd=tmp_path,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )
    assert ran.returncode == 0, ran.stderr
    for line in EXPECTED[script]:
        assert line in ran.stdout, ran.stdout
    if script == "trial_video.py":
        assert (tmp_path / "discoveries.mp4").stat().st_size > 10_000
