"""Local-pool faults, real processes and signals: a killed worker, a terminated or killed sweep."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from waiting import wait_for

from macob.evaluate.competence import load_competence
from macob.exploration.store import TrialStore, load_trial
from macob.pool import WorkerDied, run_pool
from macob.sweep import sweep
from macob.sweep_record import read_sweep

pytestmark = pytest.mark.skipif(
    not Path("/proc/self/stat").is_file(), reason="processes are looked up in /proc"
)

STUDY = """
[study]
name = "faults"
env = "reference"
trials = 2
iterations = {iterations}
checkpoint_every = 200

[evaluation]
goals = 10
models = ["NN"]

[grid]
architectures = ["M-NN-AMB", "M-NN-RMB"]
noise = [0.0]
"""
ROOT = Path(__file__).resolve().parents[1]


def _conditions(tmp_path: Path, iterations: int) -> Path:
    path = tmp_path / "faults.toml"
    path.write_text(STUDY.format(iterations=iterations))
    return path


def _partial(out: Path, specs) -> list[str]:
    """The trials with a checkpoint that are not finished."""
    labels = []
    for spec in specs:
        try:
            iterations = TrialStore(out / spec.path).state().iterations
        except (FileNotFoundError, ValueError):
            continue
        if 0 < iterations < spec.condition.iterations:
            labels.append(spec.label)
    return labels


def _stat(pid: int) -> tuple[str, int] | None:
    """(state, parent PID) of a process from /proc, or None when there is no such process."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except (FileNotFoundError, ProcessLookupError):
        return None
    state, ppid = stat[stat.rindex(")") + 2 :].split()[:2]
    return state, int(ppid)


def _children(pid: int) -> list[int]:
    """The PIDs of every descendant of `pid`."""
    parents = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit() and (stat := _stat(int(entry.name))) is not None:
            parents[int(entry.name)] = stat[1]
    found, frontier = [], [pid]
    while frontier:
        frontier = [p for p, parent in parents.items() if parent in frontier]
        found += frontier
    return found


def _workers(pid: int) -> list[int]:
    """The pool's worker processes of the sweep process `pid`."""
    workers = []
    for child in _children(pid):
        try:
            if b"spawn_main" in Path(f"/proc/{child}/cmdline").read_bytes():
                workers.append(child)
        except FileNotFoundError:
            continue
    return workers


def _alive(pid: int) -> bool:
    stat = _stat(pid)
    return stat is not None and stat[0] != "Z"


def test_a_killed_worker_costs_one_retry_not_the_sweep(tmp_path, capsys):
    conditions = _conditions(tmp_path, 3000)
    out = tmp_path / "pool"
    outcome = {}

    def run():
        try:
            outcome["result"] = sweep(conditions, out, workers=2, progress=True)
        except BaseException as error:  # noqa: BLE001 - re-raised in the test thread
            outcome["error"] = error

    thread = threading.Thread(target=run)
    thread.start()
    try:
        specs = wait_for(
            lambda: (out / "sweep.json").is_file() and read_sweep(out)[1], 30, "the sweep record"
        )
        wait_for(lambda: len(_partial(out, specs)) == 2, 120, "both workers to checkpoint")
        victim = _workers(os.getpid())[0]
        os.kill(victim, signal.SIGKILL)
    finally:
        thread.join(300)
    assert not thread.is_alive(), "the sweep did not finish"
    if "error" in outcome:
        raise outcome["error"]
    result = outcome["result"]
    printed = capsys.readouterr().out
    retried = re.findall(
        rf"worker {victim} killed by SIGKILL while running (\S+); retrying it "
        r"in a fresh worker \(1 of 2\)",
        printed,
    )
    assert len(retried) == 1, printed
    label = retried[0]
    assert not result.failures
    assert sorted(r["label"] for r in result.results) == sorted(s.label for s in specs)
    runs = json.loads((out / label / "sweep.json").read_text())["runs"]
    assert len(runs) == 1 and runs[0]["from_iteration"] > 0 and runs[0]["pid"] != victim

    clean = tmp_path / "clean"
    sweep(conditions, clean, workers=1, progress=False)
    for spec in specs:
        state = TrialStore(out / spec.path).state()
        assert state.iterations == spec.condition.iterations
        assert sorted(p.name for p in (out / spec.path).glob("chunk_*.npz")) == sorted(state.chunks)
        a, b = load_trial(out / spec.path), load_trial(clean / spec.path)
        for key in ("motor", "sensory", "module_index", "goals", "interests"):
            np.testing.assert_array_equal(getattr(a, key), getattr(b, key))
        np.testing.assert_array_equal(
            load_competence(out / spec.path).errors, load_competence(clean / spec.path).errors
        )


def _start_sweep(conditions: Path, out: Path) -> subprocess.Popen:
    command = [
        sys.executable,
        "-m",
        "macob.cli",
        "sweep",
        str(conditions),
        "--out",
        str(out),
        "--workers",
        "2",
        "--quiet",
    ]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.Popen(
        command,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
        env=env,
        cwd=ROOT,
    )


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL])
def test_no_worker_outlives_the_sweep(tmp_path, sig):
    conditions = _conditions(tmp_path, 50_000)
    out = tmp_path / "pool"
    proc = _start_sweep(conditions, out)
    children = []
    try:
        specs = wait_for(
            lambda: (out / "sweep.json").is_file() and read_sweep(out)[1], 60, "the sweep record"
        )
        wait_for(lambda: len(_partial(out, specs)) == 2, 120, "both workers to checkpoint")
        children = _children(proc.pid)
        assert len(_workers(proc.pid)) == 2  # and multiprocessing's resource tracker
        os.kill(proc.pid, sig)  # the main process only, as a batch system or `kill` does
        _, err = proc.communicate(timeout=60)
        wait_for(lambda: not any(_alive(c) for c in children), 30, "the workers to leave")
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        for child in children:
            if _alive(child):
                os.kill(child, signal.SIGKILL)
    if sig == signal.SIGTERM:
        assert proc.returncode == 130
        assert err.strip().splitlines() == [
            f"macob: interrupted: 0 of 4 trials finished in {out}; "
            "run the same command again to resume"
        ]
    # Both running trials were checkpointed by their workers on the way out.
    saved = [
        TrialStore(out / s.path).state().iterations
        for s in specs
        if TrialStore(out / s.path).state_path.is_file()
    ]
    assert len(saved) >= 2 and all(0 < n < 50_000 for n in saved)


def _double_or_die(item: int) -> int:
    """Pool work for the test below: item 3 kills its worker every time."""
    if item == 3:
        os.kill(os.getpid(), signal.SIGKILL)
    return 2 * item


def test_the_retries_of_a_dying_item_are_bounded():
    results, lines = {}, []
    run_pool(
        _double_or_die,
        range(6),
        2,
        lambda item, value, error: results.setdefault(item, (value, error)),
        retries=2,
        say=lines.append,
    )
    assert sorted(results) == list(range(6))
    assert {k: v for k, (v, _) in results.items() if k != 3} == {0: 0, 1: 2, 2: 4, 4: 8, 5: 10}
    value, error = results[3]
    assert value is None and isinstance(error, WorkerDied)
    assert str(error) == "its worker died 3 times, last killed by SIGKILL"
    assert [line.split(" killed by SIGKILL while running 3; ")[1] for line in lines] == [
        "retrying it in a fresh worker (1 of 2)",
        "retrying it in a fresh worker (2 of 2)",
    ]


KILL_ONCE = """
import os, signal, sys
from pathlib import Path
from macob import explore
from macob.pool import run_pool

def work(item):
    trial = explore(arch="M-NN-AMB", iterations=20, seed=item, out=Path(sys.argv[1]) / str(item))
    marker = Path(sys.argv[1]) / "killed"
    if item == 1 and not marker.exists():
        marker.touch()
        os.kill(os.getpid(), signal.SIGKILL)
    return trial.iterations

if __name__ == "__main__":
    done = {}
    run_pool(work, range(3), 2, lambda item, value, error: done.setdefault(item, value),
             say=print)
    print(sorted(done.items()))
"""


def test_a_killed_worker_leaves_no_leaked_semaphore(tmp_path):
    """A worker killed mid-item held no named semaphore (tqdm's default lock is one): the
    resource tracker has nothing to clean up and warns of nothing when the pool ends."""
    (tmp_path / "kill_once.py").write_text(KILL_ONCE)
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    done = subprocess.run(
        [sys.executable, str(tmp_path / "kill_once.py"), str(tmp_path)],
        capture_output=True,
        text=True,
        timeout=300,
        env=env,
        cwd=tmp_path,
    )
    assert done.returncode == 0, done.stderr
    assert "killed by SIGKILL while running 1; retrying it" in done.stdout
    assert done.stdout.strip().splitlines()[-1] == "[(0, 20), (1, 20), (2, 20)]"
    assert "leaked" not in done.stderr and "resource_tracker" not in done.stderr, done.stderr


def test_two_sweeps_on_one_out_run_each_trial_once(tmp_path):
    """Started together, two sweeps wait for each other's trials (one lock per trial) and say
    so: every trial is run by one of them, and their counts add up to the study."""
    conditions = _conditions(tmp_path, 400)
    out = tmp_path / "pool"
    procs = [_start_sweep(conditions, out) for _ in range(2)]
    try:
        outputs = [proc.communicate(timeout=600) for proc in procs]
    finally:
        for proc in procs:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
    assert [proc.returncode for proc in procs] == [0, 0], outputs
    counts = []
    for stdout, stderr in outputs:
        assert "Traceback" not in stderr, stderr
        line = re.search(
            r"4 of 4 trials finished in \S+ \((\d+) already done, (\d+) run now"
            r"(?:, (\d+) finished by another process meanwhile)?",
            stdout,
        )
        assert line, stdout
        counts.append([int(v or 0) for v in line.groups()])
    assert sum(ran for _, ran, _ in counts) == 4, outputs
    assert all(sum(c) == 4 for c in counts), counts
    for spec in read_sweep(out)[1]:
        runs = json.loads((out / spec.path / "sweep.json").read_text())["runs"]
        assert len(runs) == 1 and runs[0]["from_iteration"] == 0, runs


def _seconds_to_leave(conditions: Path, out: Path) -> float:
    """Start a sweep, SIGKILL it once both workers checkpointed: the seconds until its last
    worker is gone."""
    proc = _start_sweep(conditions, out)
    try:
        specs = wait_for(
            lambda: (out / "sweep.json").is_file() and read_sweep(out)[1], 60, "the sweep record"
        )
        wait_for(lambda: len(_partial(out, specs)) == 2, 120, "both workers to checkpoint")
        workers = _workers(proc.pid)
        os.kill(proc.pid, signal.SIGKILL)
        killed = time.monotonic()
        wait_for(lambda: not any(_alive(w) for w in workers), 60, "the workers to leave")
        return time.monotonic() - killed
    finally:
        if proc.poll() is None:
            proc.kill()
        proc.wait()


@pytest.mark.benchmark
def test_how_soon_workers_leave_a_killed_sweep(tmp_path):
    """The time from SIGKILL of `macob sweep` to the exit of its last worker (each worker
    checkpoints its trial first), printed for docs/reliability.md; not asserted."""
    conditions = _conditions(tmp_path, 50_000)
    times = [_seconds_to_leave(conditions, tmp_path / f"pool-{run}") for run in range(5)]
    print(
        f"\nworkers gone after SIGKILL of the sweep: {', '.join(f'{t:.2f}' for t in times)} s "
        f"(median {np.median(times):.2f} s, max {max(times):.2f} s)"
    )
