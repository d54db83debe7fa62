"""A sweep on a real Dask cluster (scheduler + 2 workers on 127.0.0.1) survives a killed worker."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("distributed")

from macob.conditions import load_study  # noqa: E402
from macob.evaluate.competence import load_competence  # noqa: E402
from macob.explore.store import TrialStore, load_trial  # noqa: E402
from macob.sweep import sweep  # noqa: E402

STUDY = """
[study]
name = "dask-fault"
env = "reference"
trials = 3
iterations = 2500
checkpoint_every = 100

[evaluation]
goals = 20
models = ["NN"]

[grid]
architectures = ["M-NN-AMB", "M-NN-RMB"]
noise = [0.0]
"""

DASK = str(Path(sys.executable).with_name("dask"))


def _start(args: list[str], log: Path) -> subprocess.Popen:
    handle = open(log, "w")  # noqa: SIM115 - closed with the process
    env = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
    return subprocess.Popen([DASK, *args], stdout=handle, stderr=subprocess.STDOUT, env=env,
                            start_new_session=True)


def _wait_for(predicate, timeout: float, what: str, procs=()):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return
        for proc in procs:
            if proc.poll() is not None:
                raise RuntimeError(f"a dask process exited early while waiting for {what}")
        time.sleep(0.02)
    raise TimeoutError(f"timed out waiting for {what}")


def _stop(proc: subprocess.Popen):
    if proc.poll() is None:
        proc.terminate()
        try:
            proc.wait(10)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(10)


def _partial_trial_of(out: Path, pid: int, specs) -> str | None:
    """A trial `pid` is working on that has a checkpoint but is not finished."""
    for spec in specs:
        lock = out / spec.path.parent / f"{spec.path.name}.lock"
        store = TrialStore(out / spec.path)
        try:
            holder = lock.read_text().split()
        except FileNotFoundError:
            continue
        if holder and int(holder[-1]) == pid and store.state_path.is_file():
            if 0 < store.state()["iterations"] < spec.condition.iterations:
                return spec.label
    return None


def test_sweep_survives_a_killed_worker(tmp_path):
    conditions = tmp_path / "fault.toml"
    conditions.write_text(STUDY)
    study = load_study(conditions)
    specs = study.trials()
    out = tmp_path / "cluster"
    scheduler_file = tmp_path / "scheduler.json"
    procs = []
    try:
        procs.append(_start(["scheduler", "--host", "127.0.0.1", "--port", "0",
                             "--no-dashboard", "--scheduler-file", str(scheduler_file)],
                            tmp_path / "scheduler.log"))
        _wait_for(scheduler_file.is_file, 60, "the scheduler", procs)
        workers = [_start(["worker", "--scheduler-file", str(scheduler_file),
                           "--host", "127.0.0.1", "--nworkers", "1", "--nthreads", "1",
                           "--no-nanny", "--no-dashboard", "--death-timeout", "60",
                           "--name", f"w{i}", "--local-directory", str(tmp_path / f"w{i}")],
                          tmp_path / f"worker{i}.log") for i in range(2)]
        procs += workers

        from distributed import Client

        with Client(scheduler_file=str(scheduler_file), timeout="60s") as client:
            client.wait_for_workers(2, timeout=60)

        outcome = {}

        def run():
            try:
                outcome["result"] = sweep(conditions, out, scheduler=str(scheduler_file),
                                          progress=False)
            except BaseException as error:  # noqa: BLE001 - re-raised in the test thread
                outcome["error"] = error

        thread = threading.Thread(target=run)
        thread.start()
        victim = workers[0]
        killed = {}

        def victim_mid_trial():
            label = _partial_trial_of(out, victim.pid, specs)
            if label:
                killed["label"] = label
            return bool(label)

        _wait_for(victim_mid_trial, 90, "worker 0 to checkpoint a trial", procs)
        os.kill(victim.pid, signal.SIGKILL)
        victim.wait(10)
        thread.join(240)
        assert not thread.is_alive(), "the sweep did not finish"
        if "error" in outcome:
            raise outcome["error"]
        result = outcome["result"]
    finally:
        for proc in reversed(procs):
            _stop(proc)

    assert not result.failures
    assert sorted(r["label"] for r in result.results) == sorted(s.label for s in specs)
    # The killed worker's trial was resumed from its checkpoint on the other worker.
    runs = json.loads((out / killed["label"] / "sweep.json").read_text())["runs"]
    assert len(runs) == 1 and runs[0]["from_iteration"] > 0
    assert runs[0]["pid"] == workers[1].pid

    # Every trial exactly once, with the arrays of a local run of the same seeds.
    local = tmp_path / "local"
    sweep(conditions, local, workers=1, progress=False)
    for spec in specs:
        store = TrialStore(out / spec.path)
        state = store.state()
        assert state["iterations"] == spec.condition.iterations
        chunks = sorted(p.name for p in store.path.glob("chunk_*.npz"))
        assert chunks == sorted(state["chunks"]) and len(set(chunks)) == len(chunks)
        a, b = load_trial(out / spec.path), load_trial(local / spec.path)
        assert a.config["seed"] == b.config["seed"] == spec.seed
        for key in ("motor", "sensory", "module_index", "interests"):
            np.testing.assert_array_equal(getattr(a, key), getattr(b, key))
        np.testing.assert_array_equal(a.goals, b.goals)
        np.testing.assert_array_equal(load_competence(out / spec.path).errors,
                                      load_competence(local / spec.path).errors)
