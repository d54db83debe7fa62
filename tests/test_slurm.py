"""Sweeps on a real SLURM (scripts/slurm-local.sh: slurmctld + slurmd + munge in a network
namespace with only loopback), by the commands of docs/study.md's cluster section as written
(shortened as their docs-test markers say, tests/docblocks.py): a plain job array, one trial per
task (`--emit-slurm`, `--trial`), then `macob report`; dask-jobqueue's SLURMCluster, its workers
SLURM jobs; Dask workers submitted by hand, plain and with TLS. Each gives the arrays of a local
run (a flat, a modular and a noisy trial compared). And a task cancelled mid-trial with
`scancel` and resubmitted resumes bit-identically.

Run where SLURM is up (`scripts/slurm-local.sh start`, as root; .ci/run does it); skipped
elsewhere. Every command that talks to SLURM or to a Dask scheduler runs inside the namespace
(`scripts/slurm-local.sh run CMD`).
"""

from __future__ import annotations

import json
import os
import re
import shlex
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from docblocks import SHELLS, blocks, short_study, workspace

from macob.conditions import load_study
from macob.evaluate.competence import load_competence
from macob.exploration.store import TrialStore, load_trial
from macob.sweep import run_trial, sweep

ROOT = Path(__file__).resolve().parents[1]
LOCAL = ROOT / "scripts" / "slurm-local.sh"
ENV = {
    **os.environ,
    "PYTHONPATH": os.pathsep.join([str(ROOT), *filter(None, [os.environ.get("PYTHONPATH")])]),
}


def _slurm_up() -> bool:
    if shutil.which("sbatch") is None or os.geteuid() != 0:
        return False
    return subprocess.run([str(LOCAL), "status"], capture_output=True, timeout=30).returncode == 0


pytestmark = [
    pytest.mark.slurm,
    pytest.mark.skipif(
        not _slurm_up(), reason="no local SLURM: scripts/slurm-local.sh start (root, slurm-wlm)"
    ),
]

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


def _study(
    tmp_path: Path,
    name: str,
    trials=2,
    iterations=400,
    every=100,
    architectures=("M-NN-AMB", "RmB"),
) -> Path:
    file = tmp_path / f"{name}.toml"
    file.write_text(
        STUDY.format(
            name=name,
            trials=trials,
            iterations=iterations,
            every=every,
            architectures=list(architectures),
        ).replace("'", '"')
    )
    return file


def _in_netns(
    *command: str, timeout: float = 60, check: bool = True
) -> subprocess.CompletedProcess:
    done = subprocess.run(
        [str(LOCAL), "run", *command], capture_output=True, text=True, env=ENV, timeout=timeout
    )
    if check:
        assert done.returncode == 0, f"{' '.join(command)}: {done.stderr}"
    return done


def _macob(*args: str, timeout: float = 120) -> subprocess.CompletedProcess:
    done = subprocess.run(
        [sys.executable, "-m", "macob", *args],
        capture_output=True,
        text=True,
        env=ENV,
        timeout=timeout,
    )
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
        np.testing.assert_array_equal(
            load_competence(a_dir / spec.path).errors, load_competence(b_dir / spec.path).errors
        )


def test_a_cancelled_task_resumes_bit_identically(tmp_path):
    conditions = _study(
        tmp_path, "cancel", trials=1, iterations=3000, every=50, architectures=("M-NN-AMB",)
    )
    (spec,) = load_study(conditions).trials()
    out, script = tmp_path / "cancel", tmp_path / "cancel.sh"
    _macob("sweep", str(conditions), "--out", str(out), "--emit-slurm", str(script))
    job = _submit(str(script))
    store = TrialStore(out / spec.path)
    end = time.monotonic() + 240
    while not (store.state_path.is_file() and store.state().iterations >= 200):
        assert time.monotonic() < end, "the task wrote no checkpoint"
        time.sleep(0.1)
    _in_netns("scancel", job)
    _wait_gone(job, 60)
    cancelled_at = store.state().iterations
    assert 0 < cancelled_at < spec.condition.iterations
    # SLURM's SIGTERM reached the trial, which committed its whole iterations and said so.
    log = (out / "slurm-logs" / f"{job}_0.out").read_text()
    assert f"interrupted by SIGTERM: {cancelled_at} iterations" in log, log
    assert not (out / spec.path / "competence.json").exists()

    resubmitted = _submit(str(script))
    _wait_gone(resubmitted, 300)
    assert load_trial(out / spec.path).iterations == spec.condition.iterations
    runs = json.loads((out / spec.path / "sweep.json").read_text())["runs"]
    assert [run["from_iteration"] for run in runs] == [cancelled_at]
    local = tmp_path / "local"
    sweep(conditions, local, workers=1, progress=False)
    _same_arrays(out, local, [spec])


# ---------------------------------------------------------------------------------------------
# docs/study.md's cluster section, block by block

STUDY_MD = ROOT / "docs" / "study.md"
DOC_BLOCKS = {b.first: b for b in blocks(STUDY_MD, SHELLS + ("python",)) if b.mode == "slurm"}
# The trials compared with a local run: a flat, a modular and a noisy one of short/iros2016.toml.
COMPARED = ("RmB/noise-0/trial-000", "F-LWLR-RGB/noise-0/trial-000", "M-NN-AMB/noise-0.1/trial-000")


def _doc_block(first: str):
    """The SLURM block whose first command (shortened) holds `first`."""
    block = next((b for key, b in DOC_BLOCKS.items() if first in key), None)
    assert block is not None, f"docs/study.md has no SLURM block beginning with {first!r}"
    return block


@pytest.fixture(scope="module")
def short_iros2016(tmp_path_factory):
    """(the shortened study's trials, a directory with the `COMPARED` trials run locally)."""
    folder = tmp_path_factory.mktemp("local")
    (folder / "iros2016.toml").write_text(short_study("iros2016"))
    specs = load_study(folder / "iros2016.toml").trials()
    for spec in specs:
        if spec.label in COMPARED:
            run_trial(spec, str(folder / "out"))
    return specs, folder / "out"


def _run_doc_block(block, tmp_path: Path, before: str = "", timeout: float = 420):
    """Run a block (bash, or python as a script) in a fresh workspace inside the namespace;
    cancel the SLURM jobs it left and end the processes it started in the background."""
    work = workspace(tmp_path / "cwd")
    home = tmp_path / "home"
    home.mkdir()
    if block.language == "python":
        (work / "block.py").write_text(block.code)
        code = f"{shlex.quote(sys.executable)} block.py"
    else:
        code = block.code
    script = "\n".join(
        [
            "set -euo pipefail",
            f'macob() {{ {shlex.quote(sys.executable)} -m macob "$@"; }}',
            "trap 'kill $(jobs -p) 2>/dev/null || true' EXIT",
            before,
            code,
        ]
    )
    env = {
        **ENV,
        "HOME": str(home),
        "MPLBACKEND": "Agg",
        "PATH": os.pathsep.join([str(Path(sys.executable).parent), os.environ["PATH"]]),
    }
    queued = set(_in_netns("squeue", "-h", "-o", "%A").stdout.split())
    try:
        done = subprocess.run(
            [str(LOCAL), "run", "bash", "-c", script],
            cwd=work,
            env=env,
            capture_output=True,
            text=True,
            timeout=timeout,
        )
    finally:
        left = set(_in_netns("squeue", "-h", "-o", "%A").stdout.split()) - queued
        if left:
            _in_netns("scancel", *sorted(left))
    assert done.returncode == 0, f"{block.where}:\n{done.stdout[-2000:]}\n{done.stderr[-4000:]}"
    return work, done


def _compare_with_local(out: Path, short_iros2016):
    specs, local = short_iros2016
    _same_arrays(out, local, [s for s in specs if s.label in COMPARED])


def test_the_documented_job_array(tmp_path, short_iros2016):
    specs, _ = short_iros2016
    work, done = _run_doc_block(_doc_block("--out runs/iros2016 --emit-slurm"), tmp_path)
    out = work / "runs" / "iros2016"
    assert f"a job array of {len(specs)} task(s)" in done.stdout
    logs = sorted((out / "slurm-logs").glob("*.out"))
    assert len(logs) == len(specs)
    for log in logs:
        index = int(log.stem.rsplit("_", 1)[1])
        assert f"done {specs[index].label} (trial {index}, " in log.read_text(), log
    assert f"{len(specs)} of {len(specs)}" in (out / "report.md").read_text()
    _compare_with_local(out, short_iros2016)


def test_the_documented_dask_jobqueue_script(tmp_path, short_iros2016):
    pytest.importorskip("dask_jobqueue")
    specs, _ = short_iros2016
    work, done = _run_doc_block(_doc_block("from pathlib import Path"), tmp_path)
    assert f"{len(specs)} of {len(specs)} trials, 0 failed" in done.stdout
    logs = list((work / "runs" / "iros2016-logs").glob("*.out"))
    assert len(logs) == 2
    for log in logs:  # every worker (and its nanny) listened on 127.0.0.1 only
        text = log.read_text()
        assert re.search(r"Start worker at:\s+tcp://127\.0\.0\.1:", text), text
        assert re.search(r"Start Nanny at: 'tcp://127\.0\.0\.1:", text), text
    _compare_with_local(work / "runs" / "iros2016", short_iros2016)


def test_the_documented_workers_by_hand(tmp_path, short_iros2016):
    specs, _ = short_iros2016
    work, done = _run_doc_block(_doc_block("dask scheduler --host"), tmp_path)
    assert f"{len(specs)} of {len(specs)} trials finished" in done.stdout
    assert (work / "runs" / "iros2016" / "report.md").is_file()
    _assert_workers_listened_on_loopback(work, "tcp", 2)
    _compare_with_local(work / "runs" / "iros2016", short_iros2016)


def _assert_workers_listened_on_loopback(work: Path, protocol: str, jobs: int):
    """The logs of the `sbatch --wrap` workers (slurm-JOB.out in the submitting directory):
    each worker listened on 127.0.0.1 only (the docs' --host, shortened)."""
    logs = sorted(work.glob("slurm-*.out"))
    assert len(logs) == jobs
    for log in logs:
        text = log.read_text()
        assert re.search(rf"Start worker at:\s+{protocol}://127\.0\.0\.1:", text), text


def test_the_documented_tls_cluster(tmp_path, short_iros2016):
    if shutil.which("openssl") is None:
        pytest.skip("no openssl to make the certificates")
    specs, _ = short_iros2016
    certificates = next(b for b in blocks(STUDY_MD) if b.first.startswith("openssl req -x509"))
    work, done = _run_doc_block(
        _doc_block('TLS="--tls-ca-file'), tmp_path, before=certificates.code
    )
    assert f"{len(specs)} of {len(specs)} trials finished" in done.stdout
    _assert_workers_listened_on_loopback(work, "tls", 1)
    _compare_with_local(work / "runs" / "iros2016", short_iros2016)
