"""Local sweeps: layout, seeds, identical results to single trials, resume, refusals."""

from __future__ import annotations

import json
import os

import numpy as np
import pytest

from macob import sweep as sweep_module
from macob import sweep_plan
from macob.cli import main
from macob.conditions import load_study
from macob.envs.reference import ReferenceEnv
from macob.evaluate.competence import load_competence
from macob.exploration.store import load_trial
from macob.exploration.trial import TrialInterrupted, explore
from macob.sweep import sweep
from macob.sweep_record import read_sweep

STUDY = """
[study]
name = "small"
env = "reference"
trials = 2
iterations = 300
checkpoint_every = 100

[evaluation]
goals = 10
models = ["NN", "LWLR"]

[grid]
architectures = ["RmB", "M-NN-AMB"]
noise = [0.0, 0.1]
"""


@pytest.fixture
def conditions(tmp_path):
    path = tmp_path / "small.toml"
    path.write_text(STUDY)
    return path


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """The small study, run once on a pool of 2 workers."""
    root = tmp_path_factory.mktemp("pool")
    path = root / "small.toml"
    path.write_text(STUDY)
    result = sweep(path, root / "out", workers=2, progress=False)
    return path, root / "out", result


def direct(spec, out):
    c = spec.condition
    return explore(
        c.arch,
        c.env,
        c.iterations,
        spec.seed,
        out,
        noise=c.noise,
        dmp=c.dmp,
        checkpoint_every=c.checkpoint_every,
    )


def assert_same_trial(a, b):
    for key in ("motor", "sensory", "module_index", "goals", "interests"):
        np.testing.assert_array_equal(getattr(a, key), getattr(b, key))


def test_pool_sweep_layout_seeds_and_results(finished, tmp_path):
    path, out, result = finished
    study = load_study(path)
    specs = study.trials()
    assert result.total == 8 and result.skipped == 0 and not result.failures
    assert sorted(r["label"] for r in result.results) == sorted(s.label for s in specs)
    recorded = json.loads((out / "sweep.json").read_text())
    assert recorded["study"] == "small" and len(recorded["trials"]) == 8
    assert (out / "conditions.toml").read_text() == STUDY
    assert read_sweep(out)[1] == specs
    assert (out / "M-NN-AMB" / "noise-0.1" / "trial-001" / "config.json").is_file()
    for spec, entry in zip(specs, recorded["trials"], strict=True):
        assert entry == {
            "condition": spec.condition.name,
            "index": spec.index,
            "seed": spec.seed,
            "path": str(spec.path),
        }
        trial = load_trial(out / spec.path)
        assert trial.finished and trial.config["seed"] == spec.seed
        assert trial.config["env"]["noise"] == spec.condition.noise
        record = json.loads((out / spec.path / "sweep.json").read_text())
        assert (record["condition"], record["index"], record["seed"]) == (
            spec.condition.name,
            spec.index,
            spec.seed,
        )
        assert load_competence(out / spec.path).errors.shape == (5, 2, 2, 10)
    # A sweep trial is the trial `explore` gives for the same seed.
    spec = specs[-1]
    assert_same_trial(load_trial(out / spec.path), direct(spec, tmp_path / "direct"))


def test_rerun_skips_finished_trials(finished, monkeypatch, capsys):
    path, out, _ = finished
    stamps = {
        p: os.stat(p).st_mtime_ns
        for p in out.rglob("*")
        if p.is_file() and p.name not in ("sweep.json", "conditions.toml")
    }

    def fail(*args):
        raise AssertionError("ran a finished trial")

    monkeypatch.setattr(sweep_module, "run_trial", fail)
    result = sweep(path, out, workers=1, progress=False)
    assert (result.total, result.skipped, result.results) == (8, 8, [])
    assert main(["sweep", str(path), "--out", str(out), "--quiet"]) == 0
    assert "8 of 8 trials finished" in capsys.readouterr().out
    for p, stamp in stamps.items():
        assert os.stat(p).st_mtime_ns == stamp, p


class InterruptedEnv(ReferenceEnv):
    """The reference world, with a Ctrl-C after a number of movements."""

    def __init__(self, after: int, **kwargs):
        super().__init__(**kwargs)
        self.left = after

    def execute(self, m):
        self.left -= 1
        if self.left < 0:
            raise KeyboardInterrupt
        return super().execute(m)


def test_unfinished_trials_are_resumed_bit_identically(conditions, tmp_path, capsys):
    study = load_study(conditions)
    out = tmp_path / "out"
    spec = next(s for s in study.trials() if s.condition.arch == "M-NN-AMB")
    c = spec.condition
    with pytest.raises(TrialInterrupted):
        explore(
            c.arch,
            InterruptedEnv(250, noise=c.noise, dmp=c.dmp),
            c.iterations,
            spec.seed,
            out / spec.path,
            checkpoint_every=c.checkpoint_every,
        )
    saved = load_trial(out / spec.path).iterations
    assert saved == 250  # Ctrl-C commits the iterations done
    result = sweep(conditions, out, workers=1, progress=True)
    assert result.skipped == 0 and len(result.results) == 8
    printed = capsys.readouterr()
    assert "8/8" in printed.err and f"done {spec.label}" in printed.out
    record = json.loads((out / spec.path / "sweep.json").read_text())
    assert [r["from_iteration"] for r in record["runs"]] == [saved]
    assert_same_trial(load_trial(out / spec.path), direct(spec, tmp_path / "direct"))


def test_a_directory_of_another_study_is_refused_before_running(conditions, tmp_path):
    out = tmp_path / "out"
    spec = load_study(conditions).trials()[0]
    explore("RmB", "reference", 50, 123, out / spec.path)
    with pytest.raises(
        ValueError,
        match=r"holds trials of another study: RmB/noise-0/trial-000:"
        r" seed 123 \(wanted \d+\); use another",
    ):
        sweep(conditions, out, workers=1, progress=False)
    assert not (out / "sweep.json").exists()


def test_a_longer_study_extends_the_finished_trials_bit_identically(conditions, tmp_path):
    out = tmp_path / "out"
    sweep(conditions, out, workers=1, progress=False)
    longer = tmp_path / "longer.toml"
    longer.write_text(STUDY.replace("iterations = 300", "iterations = 400"))
    result = sweep(longer, out, workers=1, progress=False)
    assert result.skipped == 0 and not result.failures
    for spec in load_study(longer).trials():
        assert_same_trial(load_trial(out / spec.path), direct(spec, tmp_path / spec.path))


def test_failures_are_reported_not_fatal(conditions, tmp_path, monkeypatch, capsys):
    real = sweep_module.run_trial

    def flaky(spec, out):
        if spec.index == 1:
            raise RuntimeError("disk full")
        return real(spec, out)

    monkeypatch.setattr(sweep_module, "run_trial", flaky)
    result = sweep(conditions, tmp_path / "out", workers=1, progress=False)
    assert len(result.results) == 4 and len(result.failures) == 4
    assert result.failures["RmB/noise-0/trial-001"] == "RuntimeError: disk full"
    assert (
        main(
            ["sweep", str(conditions), "--out", str(tmp_path / "out"), "--workers", "1", "--quiet"]
        )
        == 2
    )
    err = capsys.readouterr().err  # the longest trials run first
    assert "4 trial(s) failed, first M-NN-AMB/noise-0/trial-001: RuntimeError: disk full" in err


def test_ctrl_c_stops_a_pool_sweep_quickly_and_it_resumes(tmp_path):
    import signal
    import subprocess
    import sys
    import time

    conditions = tmp_path / "slow.toml"
    conditions.write_text(
        STUDY.replace('["RmB", "M-NN-AMB"]', '["F-LWLR-RGB"]').replace(
            "iterations = 300", "iterations = 2000"
        )
    )
    out = tmp_path / "out"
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
    proc = subprocess.Popen(
        command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True
    )
    try:
        end = time.monotonic() + 120
        while not list(out.glob("*/*/*/state.json")):
            assert time.monotonic() < end and proc.poll() is None, proc.communicate()
            time.sleep(0.05)
        os.killpg(proc.pid, signal.SIGINT)  # what Ctrl-C in a terminal does
        start = time.monotonic()
        _, err = proc.communicate(timeout=60)
        assert time.monotonic() - start < 20
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == 130
    assert "interrupted: 0 of 4 trials finished" in err and "run the same command again" in err
    assert "Traceback" not in err
    saved = {
        p.parent.name: json.loads(p.read_text())["iterations"] for p in out.glob("*/*/*/state.json")
    }
    assert saved and all(0 < n < 2000 for n in saved.values())


def test_trials_run_round_by_round_longest_first_within_a_round(conditions):
    order = [
        spec.label for spec in sorted(load_study(conditions).trials(), key=sweep_plan.run_order)
    ]
    assert [label.rsplit("/", 1)[1] for label in order] == ["trial-000"] * 4 + ["trial-001"] * 4
    assert [label.split("/")[0] for label in order[:4]] == ["M-NN-AMB"] * 2 + ["RmB"] * 2
    assert order[4:] == [label.replace("trial-000", "trial-001") for label in order[:4]]
