"""A sweep's progress in iterations across running trials, and its busy-machine estimate."""

import os
import re
import subprocess
import sys
from pathlib import Path

from macob.sweep_progress import (
    ProgressWriter,
    core_share,
    cpu_duration,
    duration,
    read_progress,
    start_line,
)

ROOT = Path(__file__).resolve().parent.parent


def test_times_are_in_minutes_hours_or_days():
    assert duration(8 * 60 + 20) == "8 min"
    assert duration(2973 * 60) == "49.5 hours"
    assert duration(100 * 3600) == "4.2 days"
    assert cpu_duration(15 * 60) == "15 CPU-minutes"
    assert cpu_duration(95 * 60) == "1.6 CPU-hours"


def test_the_estimate_says_when_the_machine_is_busier_than_its_cores():
    assert core_share(0.5, 2, 1) == 1.0 and core_share(2.0, 2, 2) == 0.5
    free = start_line(56, 15 * 60, 2, 0.3, 2)
    assert free == (
        "56 trial(s) to run: about 15 CPU-minutes (estimated from "
        "docs/results/speed.md), about 8 min on 2 worker(s)"
    )
    busy = start_line(56, 15 * 60, 2, 2.0, 2)
    assert busy == free + (
        "; the machine is busy (load average 2.0 on 2 cores before this "
        "sweep): each worker gets about 50% of a core, so about 15 min"
    )
    assert start_line(3, 7200, None, 9.0, 2) == (
        "3 trial(s) to run: about 2 CPU-hours (estimated from docs/results/speed.md)"
    )


def test_a_progress_file_holds_the_latest_count_written_at_most_once_a_second(tmp_path):
    path = tmp_path / "trial-000.progress"
    assert read_progress(path) == 0
    writer = ProgressWriter(path, iterations=1000)
    writer(100)
    writer(200)  # within a second of the first: not written
    assert read_progress(path) == 100
    writer(1000)  # the last count is always written
    assert read_progress(path) == 1000 and list(tmp_path.iterdir()) == [path]
    writer.remove()
    assert not path.exists()


def test_a_running_sweep_shows_iterations_before_any_trial_finishes(tmp_path):
    study = tmp_path / "s.toml"
    study.write_text(
        '[study]\nname = "p"\ntrials = 2\niterations = 8000\n'
        'checkpoint_every = 8000\n[evaluation]\ngoals = 5\nmodels = ["NN"]\n'
        'checkpoints = [1.0]\n[grid]\narchitectures = ["M-NN-AMB"]\n'
        "noise = [0.0]\n"
    )
    ran = subprocess.run(
        [
            sys.executable,
            "-m",
            "macob",
            "sweep",
            study,
            "--out",
            tmp_path / "out",
            "--workers",
            "2",
        ],
        capture_output=True,
        text=True,
        timeout=600,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )
    assert ran.returncode == 0, ran.stderr
    shown = re.findall(r"([\d,]+)/16,000 iterations, (\d)/2 trials", ran.stderr)
    counts = [(int(n.replace(",", "")), int(t)) for n, t in shown]
    # a checkpoint-free trial: before the first trial finished, iterations were counted
    assert any(0 < n < 16000 and t == 0 for n, t in counts), counts
    assert counts[-1] == (16000, 2)
    assert [n for n, _ in counts] == sorted(n for n, _ in counts)
    assert not list((tmp_path / "out").rglob("*.progress"))
