"""A sweep's progress in iterations across running trials, and its busy-machine estimate."""

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from macob.conditions import load_study
from macob.sweep import start_progress
from macob.sweep_progress import (
    ProgressWriter,
    core_share,
    cpu_duration,
    duration,
    measured_rate,
    progress_file,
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
    assert cpu_duration(70) == "1 CPU-minute" and cpu_duration(20) == "0 CPU-minutes"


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


def _study(tmp_path):
    study = tmp_path / "s.toml"
    study.write_text(
        '[study]\nname = "r"\ntrials = 5\niterations = 1000\n'
        'checkpoint_every = 500\n[evaluation]\ngoals = 5\nmodels = ["NN"]\n'
        'checkpoints = [1.0]\n[grid]\narchitectures = ["RmB"]\nnoise = [0.0]\n'
    )
    return load_study(study).trials()


def _record(out, spec, runs):
    path = out / spec.path / "sweep.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(
        json.dumps({"condition": spec.condition.name, "index": spec.index, "runs": runs})
    )


def test_a_resumed_sweep_reads_the_time_left_at_the_rate_its_finished_trials_showed(tmp_path):
    specs = _study(tmp_path)
    estimate = {spec.label: 10.0 * (spec.index + 1) for spec in specs}
    out = tmp_path / "out"
    whole = {"from_iteration": 0, "to_iteration": 1000, "explore_seconds": 25.0}
    _record(out, specs[0], [{**whole, "evaluate_seconds": 5.0}])  # 30 s against 10
    # evaluated again later (new settings): the run that explored it is the one counted
    _record(
        out,
        specs[1],
        [
            {**whole, "evaluate_seconds": 15.0},
            {**whole, "from_iteration": 1000, "explore_seconds": 0.0, "evaluate_seconds": 3.0},
        ],
    )
    # resumed after an interruption: its first run recorded nothing, so it does not count
    _record(
        out,
        specs[2],
        [
            {
                "from_iteration": 500,
                "to_iteration": 1000,
                "explore_seconds": 9.0,
                "evaluate_seconds": 1.0,
            }
        ],
    )
    (out / specs[3].path).mkdir(parents=True)
    (out / specs[3].path / "sweep.json").write_text("{not json")  # damaged: not counted
    assert measured_rate(out, specs[:4] + specs[4:], estimate) == (2, (30 + 40) / (10 + 20))
    assert measured_rate(out, [specs[4]], estimate) is None  # no record at all
    assert measured_rate(out, [], estimate) is None
    line = start_line(3, 3600, 2, 0.0, 2, (2, 2.5))
    assert line == (
        "3 trial(s) to run: about 60 CPU-minutes (estimated from docs/results/speed.md), "
        "about 30 min on 2 worker(s); the 2 trial(s) finished here in one run took 2.5 times "
        "their estimate (a worker's wall time), so about 75 min at that rate"
    )
    assert start_line(3, 3600, None, None, 2, (2, 2.5)) == (
        "3 trial(s) to run: about 60 CPU-minutes (estimated from docs/results/speed.md); "
        "the 2 trial(s) finished here in one run took 2.5 times their estimate "
        "(a worker's wall time)"
    )


def test_a_resumed_sweeps_time_left_follows_this_runs_pace_alone(tmp_path, capsys):
    specs = _study(tmp_path)  # five trials of equal cost
    out = tmp_path / "out"
    progress_file(out, specs[3]).parent.mkdir(parents=True)
    progress_file(out, specs[3]).write_text("500")  # an interrupted trial's last count
    shown = start_progress("r", out, specs, specs[3:], 1, progress=True)
    cost = shown.estimate[specs[0].label]
    assert shown.bar.n == shown.bar.initial == pytest.approx(3.5 * cost)
    shown.bar.start_t -= 10  # 10 s later, a quarter of a trial done in this run
    progress_file(out, specs[3]).write_text("750")
    shown.poll()
    # 1.25 trials left at a quarter of a trial per 10 s: 50 s (counting the 3.5 trials done
    # before as this run's work would say 3 s)
    assert "<00:50," in str(shown.bar), str(shown.bar)
    shown.bar.close()
    capsys.readouterr()
