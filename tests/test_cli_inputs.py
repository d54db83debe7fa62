"""Every bad input to the CLI: exit code 2, one line on stderr, no traceback, nothing changed."""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import dask
import numpy as np
import pytest

from macob.cli import main
from macob.sweep import sweep

ROOT = Path(__file__).resolve().parents[1]
STUDY = """
[study]
name = "tiny"
env = "reference"
trials = 1
iterations = 200
checkpoint_every = 100

[evaluation]
goals = 5
models = ["NN"]

[grid]
architectures = ["RmB", "M-NN-AMB"]
noise = [0.0]
"""
TRIAL = "RmB/noise-0/trial-000"


@pytest.fixture(scope="module")
def made(tmp_path_factory) -> Path:
    """A finished tiny sweep (2 conditions x 1 trial x 200 iterations) and bad files beside it."""
    root = tmp_path_factory.mktemp("inputs")
    (root / "tiny.toml").write_text(STUDY)
    sweep(root / "tiny.toml", root / "sw", workers=1, progress=False)
    (root / "afile").write_text("not a directory\n")
    (root / "binary.toml").write_bytes(bytes(range(256)))
    (root / "garbage.npy").write_bytes(np.random.default_rng(0).bytes(300))
    (root / "garbage.npz").write_bytes(np.random.default_rng(1).bytes(300))
    np.save(root / "m34.npy", np.zeros((3, 4)))
    np.save(root / "complex.npy", np.full(12, 0.5 + 0.5j))
    (root / "adir").mkdir()
    (root / "adir" / "notes.txt").write_text("not a trial\n")
    np.save(root / "objects.npy", np.array([{}], dtype=object), allow_pickle=True)
    for name, file in (
        ("bad-state", "state.json"),
        ("bad-config", "config.json"),
        ("bad-record", "sweep.json"),
        ("bad-competence", "competence.npz"),
    ):
        shutil.copytree(root / "sw", root / name)
        damaged = root / name / (file if file == "sweep.json" else f"{TRIAL}/{file}")
        damaged.write_bytes(damaged.read_bytes()[:9])
    shutil.copytree(root / "sw", root / "shape-state")
    state = root / "shape-state" / TRIAL / "state.json"
    state.write_text(json.dumps({**json.loads(state.read_text()), "iterations": "twenty"}))
    return root


def _hashes(root: Path) -> dict[str, str]:
    return {
        str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(root.rglob("*"))
        if p.is_file()
    }


def _macob(args, cwd: Path, env=None, **kwargs) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(ROOT), **(env or {})}
    return subprocess.run(
        [sys.executable, "-m", "macob.cli", *args],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
        **kwargs,
    )


MOTOR_OUT = "0.5,0,0,0,0,0,0,0,0,0,0,1.5"
CASES = {
    "out is a file": (["sweep", "tiny.toml", "--out", "afile"], "afile is a file"),
    "out under a file": (["sweep", "tiny.toml", "--out", "afile/sub"], "afile is a file"),
    "out is a trial": (["sweep", "tiny.toml", "--out", f"sw/{TRIAL}"], "a single trial"),
    "report a trial": (["report", f"sw/{TRIAL}"], "is not a sweep directory"),
    "report a file": (["report", "afile"], "is not a sweep directory"),
    "broken state.json (evaluate)": (
        ["evaluate", f"bad-state/{TRIAL}", "--goals", "5"],
        f"bad-state/{TRIAL}/state.json is damaged",
    ),
    "broken state.json (report)": (
        ["report", "bad-state", "--no-video"],
        f"bad-state/{TRIAL}/state.json is damaged",
    ),
    "broken config.json (evaluate)": (
        ["evaluate", f"bad-config/{TRIAL}"],
        f"bad-config/{TRIAL}/config.json is damaged",
    ),
    "broken sweep.json (report)": (["report", "bad-record"], "bad-record/sweep.json is damaged"),
    "garbage competence.npz": (
        ["report", "bad-competence", "--no-video"],
        f"bad-competence/{TRIAL}/competence.npz is damaged",
    ),
    "wrong-shaped state.json (evaluate)": (
        ["evaluate", f"shape-state/{TRIAL}", "--goals", "5"],
        f"shape-state/{TRIAL}/state.json is damaged: 'iterations' must be an integer >= 0, got "
        "'twenty'",
    ),
    "explore 26-digit iterations": (
        ["explore", "--arch", "RmB", "--iterations", "12345678901234567890123456", "--out", "new"],
        "iterations must be an integer in 1..10,000,000, got 12,345,678,901,234,567",
    ),
    "explore noise 1e308": (
        ["explore", "--arch", "RmB", "--iterations", "10", "--noise", "1e308", "--out", "new"],
        "noise must be a number in [0, 10] (stick-angle std, units of pi)",
    ),
    "explore checkpoint 0": (
        [
            "explore",
            "--arch",
            "RmB",
            "--iterations",
            "10",
            "--checkpoint-every",
            "0",
            "--out",
            "new",
        ],
        "checkpoint_every must be an integer in 1..10,000,000, got 0",
    ),
    "explore out empty": (
        ["explore", "--arch", "RmB", "--iterations", "10", "--out", ""],
        "argument --out: must name a file or directory, got ''",
    ),
    "sweep out empty": (
        ["sweep", "tiny.toml", "--out", ""],
        "argument --out: must name a file or directory, got ''",
    ),
    "explore dmp empty": (
        ["explore", "--arch", "RmB", "--iterations", "10", "--dmp", "", "--out", "new"],
        "unknown DMP variant ''; valid variants: A, B, G",
    ),
    "explore a non-trial directory": (
        ["explore", "--arch", "RmB", "--iterations", "10", "--out", "adir"],
        "adir exists and is not a trial directory",
    ),
    "conditions file a directory": (
        ["sweep", "adir", "--out", "new"],
        "adir is a directory, not a conditions file",
    ),
    "render size 100000": (
        ["render", "--random", "0", "--size", "100000", "--out", "x.png"],
        "--size must be an integer in 2..4,096, got 100,000",
    ),
    "render fps 0": (
        ["render", "--random", "0", "--fps", "0", "--out", "x.mp4"],
        "--fps must be an integer in 1..240, got 0",
    ),
    "complex .npy": (
        ["render", "--motor", "complex.npy", "--out", "x.png"],
        "complex.npy holds complex128 values, expected real numbers",
    ),
    "models comma": (
        ["evaluate", f"sw/{TRIAL}", "--models", ","],
        "--models must name at least one of NN, LWLR",
    ),
    "garbage .npy": (
        ["render", "--motor", "garbage.npy", "--out", "x.png"],
        "garbage.npy is not a .npy file of numbers",
    ),
    "object .npy": (
        ["render", "--motor", "objects.npy", "--out", "x.png"],
        "objects.npy is not a .npy file of numbers",
    ),
    "garbage .npz": (
        ["render", "--motor", "garbage.npz", "--out", "x.png"],
        "--motor takes a .npy file",
    ),
    "motor (3, 4)": (
        ["render", "--motor", "m34.npy", "--out", "x.png"],
        "--motor must hold 12 values, shape (12,); got shape (3, 4)",
    ),
    "motor 3 values": (["render", "--motor", "1,2,3", "--out", "x.png"], "got shape (3,)"),
    "motor out of range": (
        ["render", "--motor", MOTOR_OUT, "--out", "x.png"],
        "--motor values must be in [-1, 1], got 1.5 at index 11",
    ),
    "motor not numbers": (
        ["render", "--motor", "a,b", "--out", "x.png"],
        "--motor must be comma-separated numbers",
    ),
    "binary TOML": (["sweep", "binary.toml", "--out", "new"], "binary.toml: not a TOML text"),
    "missing TOML": (["sweep", "missing.toml", "--out", "new"], "conditions file not found"),
    "explore seed -1": (
        ["explore", "--arch", "RmB", "--iterations", "10", "--seed", "-1", "--out", "new"],
        "--seed is a random seed: it must be a non-negative",
    ),
    "render random -1": (
        ["render", "--random", "-1", "--out", "x.png"],
        "--random is a random seed",
    ),
    "workers not a number": (
        ["sweep", "tiny.toml", "--out", "new", "--workers", "x"],
        "argument --workers: invalid int value",
    ),
    "workers 0": (
        ["sweep", "tiny.toml", "--out", "new", "--workers", "0"],
        "--workers must be >= 1",
    ),
    "TLS key without scheduler": (
        ["sweep", "tiny.toml", "--out", "new", "--tls-cert", "afile"],
        "are for --scheduler",
    ),
    "not a scheduler file": (
        ["sweep", "tiny.toml", "--out", "new", "--scheduler", "afile"],
        "afile is not a Dask scheduler file",
    ),
    "unreachable scheduler": (
        ["sweep", "tiny.toml", "--out", "new", "--scheduler", "tcp://127.0.0.1:9"],
        "cannot reach the Dask scheduler",
    ),
}


@pytest.mark.parametrize("case", list(CASES))
def test_a_bad_input_is_one_line_and_changes_nothing(made, case, monkeypatch, capsys):
    """In-process (`main`), so that 30 cases take seconds; the subprocess tests below check
    the real command line."""
    args, expected = CASES[case]
    monkeypatch.chdir(made)
    before = _hashes(made)
    try:
        with dask.config.set({"distributed.comm.timeouts.connect": "1s"}):
            code = main(args)
    except SystemExit as exit:  # argparse
        code = exit.code
    err = capsys.readouterr().err
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    assert expected in lines[0]
    assert _hashes(made) == before
    assert not (made / "new").exists() and not (made / "x.png").exists()
    assert not (made / "x.mp4").exists() and not list(made.glob("*.lock"))


@pytest.mark.parametrize(
    "case",
    [
        "out is a trial",
        "broken state.json (evaluate)",
        "garbage .npy",
        "unreachable scheduler",
        "explore a non-trial directory",
    ],
)
def test_the_real_command_line(made, case):
    args, expected = CASES[case]
    before = _hashes(made)
    done = _macob(args, made, env={"DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT": "1s"})
    assert done.returncode == 2
    assert done.stderr.strip().splitlines() == [done.stderr.strip()]
    assert expected in done.stderr and "Traceback" not in done.stderr
    assert _hashes(made) == before and not (made / "new").exists()


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only directories")
def test_a_read_only_out_is_refused(made):
    locked = made / "locked"
    locked.mkdir(mode=0o555, exist_ok=True)
    done = _macob(["sweep", "tiny.toml", "--out", "locked"], made)
    assert done.returncode == 2 and "locked is not writable" in done.stderr
    assert len(done.stderr.strip().splitlines()) == 1 and not any(locked.iterdir())


def test_an_interrupt_before_the_work_is_one_line(made):
    """SIGINT once the package is imported (command imports, checks): one line, exit 130."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    code = (
        "import sys, os, signal, threading, macob, macob.cli\n"
        "threading.Timer(0.05, os.kill, (os.getpid(), signal.SIGINT)).start()\n"
        "sys.exit(macob.cli.main(['report', 'sw', '--no-video']))\n"
    )
    done = subprocess.run(
        [sys.executable, "-c", code], cwd=made, env=env, capture_output=True, text=True, timeout=120
    )
    assert done.returncode == 130, done.stderr
    assert done.stderr.strip() == "macob: interrupted"
