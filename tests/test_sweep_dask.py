"""Sweeps on real Dask clusters on 127.0.0.1: a killed worker, a TLS-secured scheduler."""

from __future__ import annotations

import datetime
import ipaddress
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
from macob.exploration.store import TrialStore, load_trial  # noqa: E402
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
LOCAL_DASHBOARD = "127.0.0.1:0"  # `--no-dashboard` is ignored: the dashboard would be public
ROOT = Path(__file__).resolve().parents[1]


def _start(args: list[str], log: Path) -> subprocess.Popen:
    handle = open(log, "w")  # noqa: SIM115 - closed with the process
    env = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
    return subprocess.Popen(
        [DASK, *args], stdout=handle, stderr=subprocess.STDOUT, env=env, start_new_session=True
    )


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


def _start_scheduler(scheduler_file: Path, log: Path, procs: list):
    """A plain scheduler on 127.0.0.1 (its dashboard too) writing `scheduler_file`, appended to
    `procs` once its address can be read."""
    procs.append(
        _start(
            [
                "scheduler",
                "--host",
                "127.0.0.1",
                "--port",
                "0",
                "--dashboard-address",
                LOCAL_DASHBOARD,
                "--scheduler-file",
                str(scheduler_file),
            ],
            log,
        )
    )
    _wait_for(lambda: _address(scheduler_file), 60, "the scheduler", procs)


def _sweep_in_thread(conditions, out, scheduler_file, progress: bool):
    """Start a sweep on the scheduler in a thread; (the thread, the dict that gets its
    "result" or the "error" it raised, for the test thread to re-raise)."""
    outcome = {}

    def run():
        try:
            outcome["result"] = sweep(
                conditions, out, scheduler=str(scheduler_file), progress=progress
            )
        except BaseException as error:  # noqa: BLE001 - re-raised in the test thread
            outcome["error"] = error

    thread = threading.Thread(target=run)
    thread.start()
    return thread, outcome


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
            if 0 < store.state().iterations < spec.condition.iterations:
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
        _start_scheduler(scheduler_file, tmp_path / "scheduler.log", procs)
        workers = [
            _start(
                [
                    "worker",
                    "--scheduler-file",
                    str(scheduler_file),
                    "--host",
                    "127.0.0.1",
                    "--nworkers",
                    "1",
                    "--nthreads",
                    "1",
                    "--no-nanny",
                    "--dashboard-address",
                    LOCAL_DASHBOARD,
                    "--death-timeout",
                    "60",
                    "--name",
                    f"w{i}",
                    "--local-directory",
                    str(tmp_path / f"w{i}"),
                ],
                tmp_path / f"worker{i}.log",
            )
            for i in range(2)
        ]
        procs += workers

        from distributed import Client

        with Client(scheduler_file=str(scheduler_file), timeout="60s") as client:
            client.wait_for_workers(2, timeout=60)

        thread, outcome = _sweep_in_thread(conditions, out, scheduler_file, progress=False)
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
        assert state.iterations == spec.condition.iterations
        chunks = sorted(p.name for p in store.path.glob("chunk_*.npz"))
        assert chunks == sorted(state.chunks) and len(set(chunks)) == len(chunks)
        a, b = load_trial(out / spec.path), load_trial(local / spec.path)
        assert a.config["seed"] == b.config["seed"] == spec.seed
        for key in ("motor", "sensory", "module_index", "interests"):
            np.testing.assert_array_equal(getattr(a, key), getattr(b, key))
        np.testing.assert_array_equal(a.goals, b.goals)
        np.testing.assert_array_equal(
            load_competence(out / spec.path).errors, load_competence(local / spec.path).errors
        )


def _throwaway_certificates(folder: Path) -> dict[str, str]:
    """A CA and one certificate + key it signed for 127.0.0.1 (PEM files), valid for a day."""
    x509 = pytest.importorskip("cryptography.x509")
    from cryptography.hazmat.primitives import hashes, serialization
    from cryptography.hazmat.primitives.asymmetric import ec
    from cryptography.x509.oid import NameOID

    now = datetime.datetime.now(datetime.UTC)

    def certificate(name: str, key, issuer, issuer_key, ca: bool):
        builder = (
            x509.CertificateBuilder()
            .subject_name(x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, name)]))
            .issuer_name(issuer)
            .public_key(key.public_key())
            .serial_number(x509.random_serial_number())
            .not_valid_before(now - datetime.timedelta(minutes=5))
            .not_valid_after(now + datetime.timedelta(days=1))
            .add_extension(x509.BasicConstraints(ca=ca, path_length=None), critical=True)
        )
        if not ca:
            builder = builder.add_extension(
                x509.SubjectAlternativeName(
                    [x509.IPAddress(ipaddress.ip_address("127.0.0.1")), x509.DNSName("localhost")]
                ),
                critical=False,
            )
        return builder.sign(issuer_key, hashes.SHA256())

    ca_key, key = ec.generate_private_key(ec.SECP256R1()), ec.generate_private_key(ec.SECP256R1())
    ca_name = x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, "macob test CA")])
    ca = certificate("macob test CA", ca_key, ca_name, ca_key, ca=True)
    cert = certificate("127.0.0.1", key, ca_name, ca_key, ca=False)
    files = {"ca": folder / "ca.pem", "cert": folder / "cert.pem", "key": folder / "key.pem"}
    files["ca"].write_bytes(ca.public_bytes(serialization.Encoding.PEM))
    files["cert"].write_bytes(cert.public_bytes(serialization.Encoding.PEM))
    files["key"].write_bytes(
        key.private_bytes(
            serialization.Encoding.PEM,
            serialization.PrivateFormat.PKCS8,
            serialization.NoEncryption(),
        )
    )
    return {k: str(v) for k, v in files.items()}


def _address(scheduler_file: Path) -> str | None:
    """The address in a scheduler file, once it is completely written."""
    try:
        return json.loads(scheduler_file.read_text())["address"]
    except (FileNotFoundError, ValueError, KeyError):
        return None


TLS_STUDY = STUDY.replace("trials = 3", "trials = 1").replace(
    "iterations = 2500", "iterations = 300"
)


def test_sweep_on_a_tls_scheduler(tmp_path):
    certs = _throwaway_certificates(tmp_path)
    tls = ["--tls-ca-file", certs["ca"], "--tls-cert", certs["cert"], "--tls-key", certs["key"]]
    conditions = tmp_path / "tls.toml"
    conditions.write_text(TLS_STUDY)
    scheduler_file = tmp_path / "scheduler.json"
    procs = []
    try:
        procs.append(
            _start(
                [
                    "scheduler",
                    "--host",
                    "127.0.0.1",
                    "--port",
                    "0",
                    "--protocol",
                    "tls",
                    "--dashboard-address",
                    LOCAL_DASHBOARD,
                    *tls,
                    "--scheduler-file",
                    str(scheduler_file),
                ],
                tmp_path / "s.log",
            )
        )
        _wait_for(lambda: _address(scheduler_file), 60, "the scheduler", procs)
        assert _address(scheduler_file).startswith("tls://127.0.0.1:")
        procs.append(
            _start(
                [
                    "worker",
                    "--scheduler-file",
                    str(scheduler_file),
                    "--host",
                    "127.0.0.1",
                    "--protocol",
                    "tls",
                    "--nworkers",
                    "1",
                    "--nthreads",
                    "1",
                    "--no-nanny",
                    "--dashboard-address",
                    LOCAL_DASHBOARD,
                    *tls,
                    "--local-directory",
                    str(tmp_path / "w"),
                ],
                tmp_path / "w.log",
            )
        )
        command = [
            sys.executable,
            "-m",
            "macob.cli",
            "sweep",
            str(conditions),
            "--quiet",
            "--scheduler",
            str(scheduler_file),
        ]
        env = {
            **os.environ,
            "PYTHONPATH": str(ROOT),
            "DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT": "5s",
        }
        # Without the certificates the client is refused, in one line, and writes nothing.
        plain = subprocess.run(
            [*command, "--out", str(tmp_path / "plain")],
            env=env,
            capture_output=True,
            text=True,
            timeout=120,
        )
        assert plain.returncode == 2 and "cannot reach the Dask scheduler" in plain.stderr
        assert len(plain.stderr.strip().splitlines()) == 1, plain.stderr
        assert not (tmp_path / "plain").exists()
        secured = subprocess.run(
            [*command, "--out", str(tmp_path / "tls"), *tls],
            env=env,
            capture_output=True,
            text=True,
            timeout=300,
        )
        assert secured.returncode == 0, secured.stderr
        assert "2 of 2 trials finished" in secured.stdout
    finally:
        for proc in reversed(procs):
            _stop(proc)
    local = tmp_path / "local"
    sweep(conditions, local, workers=1, progress=False)
    for spec in load_study(conditions).trials():
        a, b = load_trial(tmp_path / "tls" / spec.path), load_trial(local / spec.path)
        for key in ("motor", "sensory", "module_index", "interests"):
            np.testing.assert_array_equal(getattr(a, key), getattr(b, key))


def test_a_lost_scheduler_keeps_the_finished_trials(tmp_path, capfd):
    """kill -9 of the scheduler once a trial is finished: that trial and any other a worker
    finished count as done, each unfinished one is one line, and no traceback is printed."""
    conditions = tmp_path / "lost.toml"
    conditions.write_text(STUDY.replace("iterations = 2500", "iterations = 1500"))
    specs = load_study(conditions).trials()
    out = tmp_path / "cluster"
    scheduler_file = tmp_path / "scheduler.json"
    procs = []
    try:
        _start_scheduler(scheduler_file, tmp_path / "s.log", procs)
        procs.append(
            _start(
                [
                    "worker",
                    "--scheduler-file",
                    str(scheduler_file),
                    "--host",
                    "127.0.0.1",
                    "--nworkers",
                    "1",
                    "--nthreads",
                    "1",
                    "--no-nanny",
                    "--dashboard-address",
                    LOCAL_DASHBOARD,
                    "--death-timeout",
                    "5",
                    "--local-directory",
                    str(tmp_path / "w"),
                ],
                tmp_path / "w.log",
            )
        )

        thread, outcome = _sweep_in_thread(conditions, out, scheduler_file, progress=True)
        _wait_for(lambda: list(out.glob("*/*/*/competence.json")), 120, "a finished trial", procs)
        at_kill = {str(p.parent.relative_to(out)) for p in out.glob("*/*/*/competence.json")}
        os.kill(procs[0].pid, signal.SIGKILL)
        thread.join(120)
        assert not thread.is_alive(), "the sweep did not return"
    finally:
        for proc in reversed(procs):
            _stop(proc)
    if "error" in outcome:
        raise outcome["error"]
    result = outcome["result"]
    done = {r["label"] for r in result.results}
    finished_on_disk = {s.label for s in specs if (out / s.path / "competence.json").is_file()}
    assert at_kill <= done <= finished_on_disk
    assert set(result.failures) == {s.label for s in specs} - done
    assert set(result.failures.values()) <= {
        "RuntimeError: the scheduler was lost; its last checkpoint is kept"
    }
    printed = capfd.readouterr()
    assert "Traceback" not in printed.out + printed.err
