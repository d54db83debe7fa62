"""`macob status DIR`: what a sweep directory holds now, read while a real sweep runs, after it
is stopped by SIGTERM and when it is finished; the lock probe; the lines themselves."""

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from waiting import wait_for

from macob.exploration.lock import locked
from macob.sweep_status import SweepStatus, Unfinished, status_lines

ROOT = Path(__file__).resolve().parent.parent
ENV = {**os.environ, "PYTHONPATH": str(ROOT), "OMP_NUM_THREADS": "1"}
STUDY = """
[study]
name = "status-test"
trials = 2
iterations = 20000
checkpoint_every = 2000
[evaluation]
goals = 5
models = ["NN"]
checkpoints = [1.0]
[grid]
architectures = ["M-NN-AMB"]
noise = [0.0]
"""


def _macob_status(target):
    return subprocess.run(
        [sys.executable, "-m", "macob", "status", str(target)],
        capture_output=True,
        text=True,
        env=ENV,
        timeout=120,
    )


def _status(out):
    ran = _macob_status(out)
    assert ran.returncode == 0, ran.stderr
    return ran.stdout.splitlines()


def test_the_status_of_a_running_a_stopped_and_a_finished_sweep(tmp_path):
    study, out = tmp_path / "s.toml", tmp_path / "out"
    study.write_text(STUDY)
    command = [sys.executable, "-m", "macob", "sweep", str(study), "--out", str(out)]
    sweep = subprocess.Popen(
        [*command, "--workers", "1", "--quiet"],
        env=ENV,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        start_new_session=True,
    )
    try:
        running = wait_for(
            lambda: (
                (out / "sweep.json").is_file()
                and (lines := _status(out))[1] == "running now: 1"
                and " of 20,000 iterations" in lines[2]
                and lines
            ),
            120,
            "a running trial with its iterations",
        )
        assert running[0] == f"status-test in {out}: 0 of 2 trials finished and evaluated"
        label, count = running[2].strip().split(": ")
        assert label == "M-NN-AMB/noise-0/trial-000"
        assert 0 < int(count.split(" of ")[0].replace(",", "")) <= 20000
        assert running[3] == "waiting: 1" and running[4].startswith("left: about ")
        os.kill(sweep.pid, signal.SIGTERM)
        assert sweep.wait(timeout=120) == 130, sweep.stderr.read()
    finally:
        if sweep.poll() is None:
            os.killpg(sweep.pid, signal.SIGKILL)
            sweep.wait()
    stopped = _status(out)
    assert stopped[1] == "running now: 0"
    assert stopped[2] == "waiting: 2 (1 explored part-way, resumed where they stopped)"
    assert not locked(out / "M-NN-AMB" / "noise-0" / "trial-000")
    finish = subprocess.run(
        [*command, "--workers", "1", "--quiet"], env=ENV, capture_output=True, timeout=600
    )
    assert finish.returncode == 0, finish.stderr
    assert _status(out) == [
        f"status-test in {out}: 2 of 2 trials finished and evaluated (2 per condition: rounds 1-2)",
        "running now: 0",
        "waiting: 0",
    ]


def test_the_lock_probe_sees_another_process_holding_a_trial(tmp_path):
    trial = tmp_path / "trial-000"
    trial.mkdir()
    assert not locked(trial)  # no lock file yet
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import sys, time\nfrom macob.exploration.lock import trial_lock\n"
            f"with trial_lock({str(trial)!r}):\n    print('held', flush=True)\n"
            "    time.sleep(60)",
        ],
        env=ENV,
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert holder.stdout.readline().strip() == "held"
        assert locked(trial)
    finally:
        holder.kill()
        holder.wait()
    assert not locked(trial)  # the kernel dropped the dead holder's lock


def test_the_lines_say_what_runs_waits_and_how_long_is_left():
    status = SweepStatus(
        "study",
        Path("/runs/s"),
        28,
        14,
        (1, 1),
        (
            Unfinished("A/noise-0/trial-001", True, 25_000, 100_000, False),
            Unfinished("B/noise-0/trial-001", True, 100_000, 100_000, True),
            Unfinished("C/noise-0/trial-001", False, 5_000, 100_000, False),
            *(Unfinished(f"D{i}/noise-0/trial-001", False, 0, 100_000, False) for i in range(11)),
        ),
        7200.0,
        (12, 2.0),
    )
    assert status_lines(status) == [
        "study in /runs/s: 14 of 28 trials finished and evaluated (1 per condition)",
        "running now: 2",
        "  A/noise-0/trial-001: 25,000 of 100,000 iterations",
        "  B/noise-0/trial-001: evaluating",
        "waiting: 12 (1 explored part-way, resumed where they stopped)",
        "left: about 2 CPU-hours by the estimate; the 12 trial(s) finished here in one run took "
        "2 times their estimate, so about 2 hours on the 2 running worker(s)",
    ]
    quiet = SweepStatus("study", Path("/runs/s"), 28, 20, (1, 2), status.unfinished[2:], 60.0, None)
    assert status_lines(quiet)[0].endswith("(1 to 2 per condition: 1 whole round(s))")
    assert status_lines(quiet)[-1] == "left: about 1 CPU-minute by the estimate"


@pytest.mark.parametrize("where", ["nowhere", "file"])
def test_a_directory_that_is_not_a_sweep_is_one_line(tmp_path, where):
    target = tmp_path / where
    if where == "file":
        target.write_text("x")
    ran = _macob_status(target)
    assert ran.returncode == 2 and ran.stderr.count("\n") == 1 and "Traceback" not in ran.stderr
    assert f"{target} is not a sweep directory" in ran.stderr
