"""Sweeps on a real SLURM (scripts/slurm-local.sh: slurmctld + slurmd + munge in a network
namespace with only loopback): (a) dask-jobqueue's SLURMCluster, its workers SLURM jobs; (b) a
plain job array, one trial per task (`--emit-slurm`, `--trial`), then `macob report`; (c) a task
cancelled mid-trial with `scancel` and resubmitted, bit-identical to an uninterrupted trial.

Run where SLURM is up (`scripts/slurm-local.sh start`, as root; .ci/run does it); skipped
elsewhere. Every command that talks to SLURM or to the Dask scheduler runs inside the namespace
(`scripts/slurm-local.sh run CMD`).
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from macob.conditions import load_study
from macob.evaluate.competence import load_competence
from macob.explore.store import TrialStore, load_trial
from macob.sweep import sweep

ROOT = Path(__file__).resolve().parents[1]
LOCAL = ROOT / "scripts" / "slurm-local.sh"
ENV = {**os.environ, "PYTHONPATH": os.pathsep.join(
    [str(ROOT), *filter(None, [os.environ.get("PYTHONPATH")])])}


def _slurm_up() -> bool:
    if shutil.which("sbatch") is None or os.geteuid() != 0:
        return False
    return subprocess.run([str(LOCAL), "status"], capture_output=True, timeout=30).returncode == 0


pytestmark = [pytest.mark.slurm, pytest.mark.skipif(
    not _slurm_up(), reason="no local SLURM: scripts/slurm-local.sh start (root, slurm-wlm)")]

STUDY = """
[study]
name = "slurm-{name}"
env = "reference"
trials = {trials}
iterations = {iterations}
checkpoint_every = {every}

[evaluation]
goals = 20
models = ["NN"]
checkpoints = [0.0, 1.0]

[grid]
architectures = {architectures}
noise = [0.0]
"""


def _study(tmp_path: Path, name: str, trials=2, iterations=400, every=100,
           architectures=("M-NN-AMB", "RmB")) -> Path:
    file = tmp_path / f"{name}.toml"
    file.write_text(STUDY.format(name=name, trials=trials, iterations=iterations, every=every,
                                 architectures=list(architectures)).replace("'", '"'))
    return file


def _in_netns(*command: str, timeout: float = 60, check: bool = True
              ) -> subprocess.CompletedProcess:
    done = subprocess.run([str(LOCAL), "run", *command], capture_output=True, text=True,
                          env=ENV, timeout=timeout)
    if check:
        assert done.returncode == 0, f"{' '.join(command)}: {done.stderr}"
    return done


def _macob(*args: str, timeout: float = 120) -> subprocess.CompletedProcess:
    done = subprocess.run([sys.executable, "-m", "macob", *args], capture_output=True, text=True,
                          env=ENV, timeout=timeout)
    assert done.returncode == 0, f"macob {' '.join(args)}: {done.stderr}"
    return done


def _submit(*args: str) -> str:
    """sbatch ARGS inside the namespace; the job id."""
    return _in_netns("sbatch", "--parsable", *args).stdout.strip().split(";")[0]


def _wait_gone(job: str, timeout: float):
    """Until squeue lists no task of `job`."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if not _in_netns("squeue", "-h", "-j", job, "-o", "%i", check=False).stdout.strip():
            return
        time.sleep(0.5)
    raise TimeoutError(f"SLURM job {job} still queued or running after {timeout} s")


def _same_arrays(a_dir: Path, b_dir: Path, specs):
    for spec in specs:
        a, b = load_trial(a_dir / spec.path), load_trial(b_dir / spec.path)
        assert a.config["seed"] == b.config["seed"] == spec.seed
        for key in ("motor", "sensory", "module_index", "interests", "goals"):
            np.testing.assert_array_equal(getattr(a, key), getattr(b, key))
        np.testing.assert_array_equal(load_competence(a_dir / spec.path).errors,
                                      load_competence(b_dir / spec.path).errors)


def test_a_job_array_runs_one_trial_per_task_then_the_report(tmp_path):
    conditions = _study(tmp_path, "array")
    specs = load_study(conditions).trials()
    out, script = tmp_path / "array", tmp_path / "array.sh"
    emitted = _macob("sweep", str(conditions), "--out", str(out), "--emit-slurm", str(script))
    assert f"a job array of {len(specs)} task(s)" in emitted.stdout
    assert f"#SBATCH --array=0-{len(specs) - 1}\n" in script.read_text()

    job = _submit(str(script))
    _wait_gone(job, 240)
    logs = sorted((out / "slurm-logs").glob(f"{job}_*.out"))
    assert [p.name for p in logs] == [f"{job}_{i}.out" for i in range(len(specs))]
    for i, (log, spec) in enumerate(zip(logs, specs, strict=True)):
        assert f"done {spec.label} (trial {i}, seed {spec.seed}," in log.read_text(), log

    local = tmp_path / "local"
    sweep(conditions, local, workers=1, progress=False)
    _same_arrays(out, local, specs)
    report = _macob("report", str(out), "--no-video")
    assert "report" in report.stdout and (out / "report.md").is_file()
    assert f"{len(specs)} of {len(specs)}" in (out / "report.md").read_text()
    # Every trial finished: the script would have nothing to run.
    again = subprocess.run([sys.executable, "-m", "macob", "sweep", str(conditions), "--out",
                            str(out), "--emit-slurm", str(script)], capture_output=True,
                           text=True, env=ENV, timeout=120)
    assert again.returncode == 2 and "nothing to submit" in again.stderr


def test_a_cancelled_task_resumes_bit_identically(tmp_path):
    conditions = _study(tmp_path, "cancel", trials=1, iterations=3000, every=50,
                        architectures=("M-NN-AMB",))
    spec, = load_study(conditions).trials()
    out, script = tmp_path / "cancel", tmp_path / "cancel.sh"
    _macob("sweep", str(conditions), "--out", str(out), "--emit-slurm", str(script))
    job = _submit(str(script))
    store = TrialStore(out / spec.path)
    end = time.monotonic() + 240
    while not (store.state_path.is_file() and store.state()["iterations"] >= 200):
        assert time.monotonic() < end, "the task wrote no checkpoint"
        time.sleep(0.1)
    _in_netns("scancel", job)
    _wait_gone(job, 60)
    cancelled_at = store.state()["iterations"]
    assert 0 < cancelled_at < spec.condition.iterations
    assert not (out / spec.path / "competence.json").exists()

    resubmitted = _submit(str(script))
    _wait_gone(resubmitted, 300)
    assert load_trial(out / spec.path).iterations == spec.condition.iterations
    runs = json.loads((out / spec.path / "sweep.json").read_text())["runs"]
    assert [run["from_iteration"] for run in runs] == [cancelled_at]
    local = tmp_path / "local"
    sweep(conditions, local, workers=1, progress=False)
    _same_arrays(out, local, [spec])


CLUSTER = """
import os
import sys
from dask_jobqueue import SLURMCluster
from macob.sweep import sweep

cluster = SLURMCluster(
    cores=1, processes=1, memory="1GB", walltime="00:15:00", queue="debug",
    python=sys.executable,
    scheduler_options={{"host": "127.0.0.1", "dashboard_address": "127.0.0.1:0"}},
    worker_extra_args=["--host", "127.0.0.1", "--dashboard-address", "127.0.0.1:0",
                       "--lifetime", "14m", "--lifetime-stagger", "30s"],
    job_extra_directives=["--output={logs}/%j.out"],
)
cluster.scale(jobs=2)
result = sweep("{conditions}", "{out}", scheduler=cluster, progress=False)
print(f"pid {{os.getpid()}}")
print(f"{{result.done}} of {{result.total}} trials, {{len(result.failures)}} failed")
cluster.close()
"""


def test_a_sweep_on_a_slurm_cluster_of_dask_workers(tmp_path):
    pytest.importorskip("dask_jobqueue")
    conditions = _study(tmp_path, "jobqueue")
    specs = load_study(conditions).trials()
    out, logs = tmp_path / "jobqueue", tmp_path / "logs"
    logs.mkdir()
    program = tmp_path / "run_study.py"
    program.write_text(textwrap.dedent(CLUSTER.format(logs=logs, conditions=conditions,
                                                      out=out)))
    done = _in_netns(sys.executable, str(program), timeout=400, check=False)
    assert done.returncode == 0, done.stderr[-3000:]
    assert f"{len(specs)} of {len(specs)} trials, 0 failed" in done.stdout
    # Each trial ran in a worker (a SLURM job), not in the process of the sweep, and every
    # worker listened on 127.0.0.1 only.
    here = int(re.search(r"^pid (\d+)$", done.stdout, re.MULTILINE).group(1))
    for spec in specs:
        runs = json.loads((out / spec.path / "sweep.json").read_text())["runs"]
        assert len(runs) == 1 and runs[0]["pid"] != here
    worker_logs = list(logs.glob("*.out"))
    assert worker_logs
    for log in worker_logs:
        assert re.search(r"Start worker at:\s+tcp://127\.0\.0\.1:", log.read_text()), log
    local = tmp_path / "local"
    sweep(conditions, local, workers=1, progress=False)
    _same_arrays(out, local, specs)
