"""Faults injected into real `macob explore` processes: kill -9, SIGINT and SIGTERM at known
instants of a commit (MACOB_TEST_PAUSE_AT), two writers on one trial, a full disk, the umask.
Every resumed trial must equal an uninterrupted one (array_equal)."""

import json
import os
import platform
import selectors
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from macob import explore, load_trial
from macob.atomic import PAUSE_ENV, PAUSE_SECONDS_ENV
from macob.cli import main
from macob.exploration.store import TrialStore
from macob.sweep import _trial_lock, sweep
from macob.sweep_plan import planned
from macob.sweep_record import read_sweep

REPO = Path(__file__).resolve().parents[1]
ARRAYS = ("motor", "sensory", "module_index", "goals", "interests")
RUN = {"arch": "M-NN-AMB", "seed": 3, "checkpoint_every": 100, "iterations": 300}
ARGS = [
    sys.executable,
    "-m",
    "macob.cli",
    "explore",
    "--arch",
    "M-NN-AMB",
    "--iterations",
    "300",
    "--seed",
    "3",
    "--checkpoint-every",
    "100",
    "--quiet",
]
TIMEOUT = 120


def assert_same(a, b):
    for name in ARRAYS:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)


@pytest.fixture(scope="module")
def clean(tmp_path_factory):
    """The uninterrupted trial every faulty run must end up equal to."""
    return explore(out=tmp_path_factory.mktemp("clean") / "t", **RUN)


def environ(pause=None, seconds=30.0):
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(REPO), *filter(None, [os.environ.get("PYTHONPATH")])]),
    }
    env.pop(PAUSE_ENV, None)
    if pause:
        env[PAUSE_ENV], env[PAUSE_SECONDS_ENV] = pause, str(seconds)
    return env


def start(out, pause=None, seconds=30.0, extra=(), **popen):
    return subprocess.Popen(
        [*ARGS, "--out", str(out), *extra],
        env=environ(pause, seconds),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        **popen,
    )


def wait_paused(process, point):
    """Block until `process` prints that it paused at `point` (bounded)."""
    selector = selectors.DefaultSelector()
    selector.register(process.stderr, selectors.EVENT_READ)
    deadline = time.monotonic() + TIMEOUT
    while time.monotonic() < deadline:
        if selector.select(timeout=1.0):
            line = process.stderr.readline()
            assert line, f"process ended before pausing at {point}: {process.wait()}"
            if line.strip() == f"macob-test: paused at {point}":
                return
    raise AssertionError(f"no pause at {point} within {TIMEOUT} s")


def finish(process):
    stdout, stderr = process.communicate(timeout=TIMEOUT)
    return (
        process.returncode,
        stdout,
        [line for line in stderr.splitlines() if not line.startswith("macob-test:")],
    )


def rerun(out, extra=()):
    done = subprocess.run(
        [*ARGS, "--out", str(out), *extra],
        env=environ(),
        capture_output=True,
        text=True,
        timeout=TIMEOUT,
    )
    assert done.returncode == 0, done.stderr
    return done


def assert_clean_dir(out):
    """Only the files the state names, no leftovers of interrupted writes."""
    state = json.loads((out / "state.json").read_text())
    assert sorted(p.name for p in out.glob("chunk_*")) == state["chunks"]
    assert not [p for p in out.iterdir() if p.name.endswith(".tmp")]
    TrialStore(out).verify()


@pytest.mark.parametrize(
    "point, committed",
    [
        ("config-partial", None),
        ("chunk-partial@2", 100),
        ("chunk-written@2", 100),
        ("state-partial@2", 100),
        ("state-written@2", 200),
    ],
)
def test_kill_9_at_any_instant_of_a_commit(tmp_path, clean, point, committed):
    out = tmp_path / "t"
    process = start(out, pause=point)
    wait_paused(process, point.split("@")[0])
    process.kill()
    process.wait(timeout=TIMEOUT)
    state = out / "state.json"
    assert (json.loads(state.read_text())["iterations"] if state.is_file() else None) == committed
    rerun(out)
    assert_same(load_trial(out), clean)
    assert_clean_dir(out)


@pytest.mark.parametrize(
    "signum, point",
    [
        (signal.SIGINT, "chunk-partial@2"),
        (signal.SIGINT, "state-partial@2"),
        (signal.SIGTERM, "chunk-partial@2"),
        (signal.SIGTERM, "chunk-written@2"),
    ],
)
def test_signal_inside_a_commit_checkpoints_and_exits(tmp_path, clean, signum, point):
    out = tmp_path / "t"
    process = start(out, pause=point, seconds=1.5)
    wait_paused(process, point.split("@")[0])
    process.send_signal(signum)
    code, _, errors = finish(process)
    assert code == 128 + signum
    name = signal.Signals(signum).name
    assert errors == [
        f"macob: interrupted by {name}: 200 iterations saved in {out}; run the "
        "same command again to resume"
    ]
    assert_clean_dir(out)
    assert "resumed from iteration 200" in rerun(out).stdout
    assert_same(load_trial(out), clean)


def ignore_sigint():
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def test_a_background_job_keeps_sigint_ignored_and_sigterm_stops_it(tmp_path, clean):
    """A job a non-interactive shell starts in the background (`cmd &` in a script) inherits
    SIGINT ignored (POSIX); macob keeps it so, like any program: SIGINT changes nothing and the
    trial ends whole, while SIGTERM, the route docs/reliability.md gives, still stops it."""
    out = tmp_path / "t"
    process = start(out, pause="chunk-written@2", seconds=1.5, preexec_fn=ignore_sigint)
    wait_paused(process, "chunk-written")
    process.send_signal(signal.SIGINT)
    code, _, errors = finish(process)
    assert (code, errors) == (0, [])
    assert_same(load_trial(out), clean)
    other = tmp_path / "u"
    process = start(other, pause="chunk-written@2", seconds=1.5, preexec_fn=ignore_sigint)
    wait_paused(process, "chunk-written")
    process.send_signal(signal.SIGTERM)
    code, _, errors = finish(process)
    assert code == 128 + signal.SIGTERM
    assert errors == [
        f"macob: interrupted by SIGTERM: 200 iterations saved in {other}; run the "
        "same command again to resume"
    ]


def test_second_explore_refuses_and_wait_takes_over_from_a_dead_holder(tmp_path, clean):
    out = tmp_path / "t"
    holder = start(out, pause="chunk-written@1")
    wait_paused(holder, "chunk-written")
    refused = subprocess.run(
        [*ARGS, "--out", str(out)], env=environ(), capture_output=True, text=True, timeout=TIMEOUT
    )
    assert refused.returncode == 2
    assert refused.stderr.splitlines() == [
        f"macob: error: {out} is being written by another process (host {platform.node()}, "
        f"PID {holder.pid}); wait for it to finish, or pass --wait (wait=True) to wait for it"
    ]
    waiting = start(out, extra=["--wait"])
    time.sleep(1.5)
    assert waiting.poll() is None
    holder.kill()  # the lock dies with its holder; the waiting one takes it over
    holder.wait(timeout=TIMEOUT)
    code, stdout, errors = finish(waiting)
    assert code == 0, errors
    assert out.with_name("t.lock").read_text() == f"{platform.node()} {waiting.pid}\n"
    assert_same(load_trial(out), clean)
    assert_clean_dir(out)


def test_two_explores_started_together_one_computes(tmp_path, clean):
    """Both start at once; the one that gets the lock pauses after its first commit (30 s, far
    longer than the other's start-up), the other must refuse meanwhile."""
    out = tmp_path / "t"
    both = [start(out, pause="state-written@1") for _ in range(2)]
    deadline = time.monotonic() + TIMEOUT
    while all(p.poll() is None for p in both) and time.monotonic() < deadline:
        time.sleep(0.1)
    loser = next(p for p in both if p.poll() is not None)
    winner = next(p for p in both if p is not loser)
    code, _, errors = finish(loser)
    assert code == 2 and len(errors) == 1 and f"PID {winner.pid})" in errors[0], errors
    assert winner.poll() is None  # still computing (paused inside its run)
    winner.kill()
    winner.wait(timeout=TIMEOUT)
    rerun(out)
    assert_same(load_trial(out), clean)


def test_sweep_lock_holder_beside_explore(tmp_path, clean):
    out = tmp_path / "t"
    with _trial_lock(out):
        refused = subprocess.run(
            [*ARGS, "--out", str(out)],
            env=environ(),
            capture_output=True,
            text=True,
            timeout=TIMEOUT,
        )
        assert refused.returncode == 2
        assert f"(host {platform.node()}, PID {os.getpid()})" in refused.stderr
        assert len(refused.stderr.splitlines()) == 1
        waiting = start(out, extra=["--wait"])
        time.sleep(1.5)
        assert waiting.poll() is None and not out.exists()
    code, _, errors = finish(waiting)
    assert code == 0, errors
    assert_same(load_trial(out), clean)


@pytest.fixture
def small_disk(tmp_path):
    """A 64 KB tmpfs (root only; skipped where mounting is not allowed)."""
    mount = tmp_path / "disk"
    mount.mkdir()
    made = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(mount)], capture_output=True
    )
    if made.returncode:
        pytest.skip("cannot mount a tmpfs here")
    try:
        yield mount
    finally:
        subprocess.run(["umount", str(mount)], check=True)


def test_full_disk_one_line_nothing_lost(small_disk, clean):
    out = small_disk / "t"
    process = start(out)
    code, _, errors = finish(process)
    assert code == 2 and len(errors) == 1, errors
    assert "the disk is full" in errors[0] and "run the same command again" in errors[0]
    saved = json.loads((out / "state.json").read_text())["iterations"]
    assert f"the last checkpoint, at iteration {saved}, is intact" in errors[0]
    assert saved < 300
    assert not [p for p in out.iterdir() if p.name.endswith(".tmp")]
    subprocess.run(["mount", "-o", "remount,size=4m", str(small_disk)], check=True)
    rerun(out)
    assert_same(load_trial(out), clean)


def test_files_follow_the_umask(tmp_path):
    out = tmp_path / "t"
    done = subprocess.run(
        [*ARGS, "--iterations", "150", "--out", str(out)],
        env=environ(),
        capture_output=True,
        text=True,
        timeout=TIMEOUT,
        umask=0o022,
    )
    assert done.returncode == 0, done.stderr
    for path in [*out.iterdir(), out.with_name("t.lock")]:
        assert stat.S_IMODE(path.stat().st_mode) == 0o644, path


SMALL_STUDY = """
[study]
name = "tiny"
env = "reference"
trials = 1
iterations = 300
checkpoint_every = 100

[evaluation]
goals = 10
models = ["NN"]

[grid]
architectures = ["M-NN-AMB"]
noise = [0.0]
"""


def test_sweep_and_report_see_a_damaged_chunk_and_the_sweep_heals_it(tmp_path, capsys):
    conditions = tmp_path / "tiny.toml"
    conditions.write_text(SMALL_STUDY)
    out = tmp_path / "out"
    sweep(conditions, out, workers=1, progress=False)
    spec = read_sweep(out)[1][0]
    trial = out / spec.path
    before = load_trial(trial)
    chunk = trial / "chunk_00000100_00000200.npz"
    chunk.write_bytes(chunk.read_bytes()[:-40])
    assert not planned(out, spec).done
    capsys.readouterr()
    assert main(["report", str(out), "--no-video"]) == 2
    errors = capsys.readouterr().err.splitlines()
    assert len(errors) == 1 and f"{chunk} is damaged" in errors[0]
    result = sweep(conditions, out, workers=1, progress=False)
    assert result.skipped == 0 and len(result.results) == 1 and not result.failures
    assert planned(out, spec).done
    assert_same(load_trial(trial), before)
