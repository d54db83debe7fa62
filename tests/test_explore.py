import copy
import json
import os
import platform
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from interrupts import interrupt_at

from macob import ARCHITECTURES, explore, load_trial, make_env
from macob.exploration.architectures import Explorer
from macob.exploration.config import TrialConfig
from macob.exploration.trial import TrialConfigError, TrialInterrupted, config_conflicts
from macob.learning import explore_noise

ARRAYS = ("motor", "sensory", "module_index", "goals", "interests")
CONSTANT = [
    "magnetic2",
    "magnetic3",
    "hookloop2",
    "hookloop3",
    "static1",
    "static2",
    "static3",
    "static4",
]


def assert_same(a, b):
    for name in ARRAYS:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)


@pytest.mark.parametrize("arch", list(ARCHITECTURES))
def test_each_architecture_writes_a_loadable_trial(arch, tmp_path):
    trial = explore(arch=arch, iterations=120, seed=1, out=tmp_path / arch, checkpoint_every=50)
    loaded = load_trial(tmp_path / arch)
    assert_same(trial, loaded)
    n_modules = 15 if arch.startswith("M-") else 1
    assert loaded.motor.shape == (120, 12) and loaded.sensory.shape == (120, 93)
    assert loaded.interests.shape == (120, n_modules)
    assert loaded.goals.shape == (120, 93)
    assert loaded.finished and loaded.config["arch"] == arch
    assert loaded.config["versions"]["numpy"] == np.__version__
    assert list(loaded.layout.names)[0] == "hand"
    assert (np.abs(loaded.motor) <= 1).all()
    # The first 10 iterations are random motor babbling: no goal.
    assert np.isnan(loaded.goals[:10]).all()
    if arch == "RmB":
        assert np.isnan(loaded.goals).all() and (loaded.interests == 0).all()
    else:
        assert not np.isnan(loaded.goals[10:]).all(axis=1).any()
    # The database is what the environment returns for the stored commands.
    env = make_env("reference")
    rest = ~np.isin(np.arange(93), np.r_[57:69])
    np.testing.assert_allclose(
        env.execute_many(loaded.motor)[:, rest], loaded.sensory[:, rest], atol=1e-12
    )


def test_same_seed_same_trial_different_seeds_differ(tmp_path):
    a = explore(arch="M-NN-AMB", iterations=300, seed=4, out=tmp_path / "a")
    b = explore(arch="M-NN-AMB", iterations=300, seed=4, out=tmp_path / "b")
    c = explore(arch="M-NN-AMB", iterations=300, seed=5, out=tmp_path / "c")
    assert_same(a, b)
    assert not np.array_equal(a.motor, c.motor)


@pytest.mark.parametrize("arch", ["M-LWLR-AMB", "F-NN-RGB", "M-NN-RMB"])
def test_interrupt_and_resume_is_bit_identical(arch, tmp_path, monkeypatch):
    """Also for the architectures whose interest updates wait for the chunk's commit."""
    whole = explore(
        arch=arch, iterations=260, seed=2, out=tmp_path / "whole", checkpoint_every=100, noise=0.1
    )
    env = make_env("reference", noise=0.1)
    interrupt_at(env, 151, monkeypatch)
    with pytest.raises(TrialInterrupted, match="150 iterations saved"):
        explore(
            arch=arch, iterations=260, seed=2, out=tmp_path / "cut", env=env, checkpoint_every=100
        )
    partial = load_trial(tmp_path / "cut")
    assert partial.iterations == 150 and not partial.finished
    resumed = explore(
        arch=arch, iterations=260, seed=2, out=tmp_path / "cut", noise=0.1, checkpoint_every=100
    )
    assert_same(whole, resumed)


@pytest.mark.parametrize("arch", ["M-NN-AMB", "F-NN-RGB"])
def test_resume_after_kill_is_bit_identical(arch, tmp_path):
    """SIGKILL a running `macob explore`, run the same command again: same arrays."""
    args = [
        sys.executable,
        "-m",
        "macob.cli",
        "explore",
        "--arch",
        arch,
        "--iterations",
        "6000",
        "--seed",
        "3",
        "--checkpoint-every",
        "500",
        "--quiet",
    ]
    killed = tmp_path / "killed"
    process = subprocess.Popen(args + ["--out", str(killed)])
    state = killed / "state.json"
    deadline = time.time() + 120
    while time.time() < deadline:
        if state.is_file() and json.loads(state.read_text())["iterations"] >= 1000:
            break
        time.sleep(0.05)
    os.kill(process.pid, signal.SIGKILL)
    process.wait()
    done = json.loads(state.read_text())["iterations"]
    assert 1000 <= done < 6000
    subprocess.run(args + ["--out", str(killed)], check=True, capture_output=True)
    subprocess.run(args + ["--out", str(tmp_path / "whole")], check=True, capture_output=True)
    assert_same(load_trial(killed), load_trial(tmp_path / "whole"))


def test_finished_trial_is_left_alone_and_other_config_refused(tmp_path):
    out = tmp_path / "t"
    explore(arch="M-NN-RMB", iterations=50, seed=0, out=out)
    stamps = {p.name: p.stat().st_mtime_ns for p in out.iterdir()}
    again = explore(arch="M-NN-RMB", iterations=50, seed=0, out=out)
    assert again.finished
    assert {p.name: p.stat().st_mtime_ns for p in out.iterdir()} == stamps
    with pytest.raises(TrialConfigError, match="differs in: seed"):
        explore(arch="M-NN-RMB", iterations=50, seed=1, out=out)
    with pytest.raises(TrialConfigError, match="differs in: arch"):
        explore(arch="M-NN-AMB", iterations=50, seed=0, out=out)
    assert {p.name: p.stat().st_mtime_ns for p in out.iterdir()} == stamps


def test_config_conflicts_name_each_key_with_both_values():
    stored = {
        "arch": "RmB",
        "seed": 1,
        "iterations": 500,
        "versions": {"numpy": "1"},
        "modules": ["flat"],
        "env": {"env": "reference", "noise": 0.0, "dmp": "G"},
    }
    wanted = {
        **stored,
        "seed": 2,
        "iterations": 900,
        "versions": {"numpy": "2"},
        "env": {"env": "reference", "noise": 0.1, "dmp": "G"},
    }
    assert config_conflicts(stored, wanted) == ["noise 0.0 (wanted 0.1)", "seed 1 (wanted 2)"]
    assert config_conflicts(stored, stored) == []
    # what a sweep knows before it builds an environment is a TrialConfig (its own conflicts)
    partial = {"seed": 1, "env": {"env": "mujoco"}}
    assert TrialConfig.from_json(stored).conflicts(TrialConfig("RmB", env="mujoco", seed=1)) == [
        "env 'reference' (wanted 'mujoco')"
    ]
    assert "modules ['flat'] (wanted None)" in config_conflicts(stored, partial)
    # a record older than the regression setting means "gram"
    assert config_conflicts(stored, {**stored, "regression": "gram"}) == []
    assert config_conflicts(stored, {**stored, "regression": "pinv"}) == [
        "regression 'gram' (wanted 'pinv')"
    ]


def test_constant_modules_keep_zero_interest(tmp_path):
    trial = explore(arch="M-NN-AMB", iterations=3000, seed=0, out=tmp_path / "t")
    names = trial.module_names
    for name in CONSTANT:
        assert (trial.interests[:, names.index(name)] == 0).all(), name
    assert trial.interests[-1, names.index("hand")] > 0
    counts = {name: (trial.modules == name).sum() for name in names}
    # Active babbling prefers a learnable module over a constant one.
    assert counts["hand"] > 3 * max(counts[name] for name in CONSTANT)


def test_bootstrap_rule_and_exploration_noise(tmp_path):
    """A never-bootstrapped module babbles uniformly without noise; a bootstrapped one uses
    its inverse model plus N(0, 0.02^2) noise, clipped."""
    env = make_env("reference", seed=0)
    explorer = Explorer("M-NN-RMB", env.layout, 12, np.random.default_rng(0))
    for _ in range(50):
        proposal = explorer.propose()
        explorer.observe(proposal, env.execute(proposal.motor))
    static = explorer.module_names.index("static1")
    hand = explorer.module_names.index("hand")
    assert not explorer.modules[static].bootstrapped
    assert explorer.modules[hand].bootstrapped
    for index in (static, hand):
        explorer.choose = lambda interests, index=index: index
        twin = copy.deepcopy(explorer.rng)
        proposal = explorer.propose()
        module = explorer.modules[index]
        goal = twin.uniform(module.low, module.high)
        np.testing.assert_array_equal(proposal.goal, goal)
        if index == static:
            expected = twin.uniform(-1, 1, 12)
        else:
            expected = explore_noise(module.model.inverse(goal), twin, 0.01)
        np.testing.assert_array_equal(proposal.motor, expected)


class ImmediateInterest(Explorer):
    """An explorer that updates every interest at once, as the paper's loop does."""

    reads_interest = True


@pytest.mark.parametrize("arch", ["F-NN-RGB", "F-LWLR-RGB", "M-NN-RMB", "M-NN-AMB", "RmB"])
def test_settled_interests_equal_immediate_updates(arch):
    """The interests `settle` gives for a chunk (deferred updates done in one batch) are, bit
    for bit, those read at the start of each iteration of an explorer that updates at once; and
    the choices are the same (only active model babbling reads them)."""
    runs = []
    for kind in (Explorer, ImmediateInterest):
        env = make_env("reference", seed=0)
        explorer = kind(arch, env.layout, 12, np.random.default_rng(5))
        recorded, settled = [], []
        for t in range(700):
            recorded.append(explorer.interests())
            proposal = explorer.propose()
            explorer.observe(proposal, env.execute(proposal.motor))
            if t in (0, 249, 250, 699):  # chunks of 1, 249, 1 and 449 iterations
                settled.append(explorer.settle(t + 1 - sum(map(len, settled))))
        runs.append((np.array(recorded), np.concatenate(settled), explorer.motor.array.copy()))
    (_, deferred, motor), (immediate, settled_at_once, motor_at_once) = runs
    np.testing.assert_array_equal(deferred, immediate)
    np.testing.assert_array_equal(settled_at_once, immediate)
    np.testing.assert_array_equal(motor, motor_at_once)
    if arch != "RmB":
        assert deferred[-1].max() > 0


def test_modular_architectures_move_objects(tmp_path):
    trial = explore(arch="M-NN-AMB", iterations=4000, seed=1, out=tmp_path / "t")
    rest = make_env("reference").execute(np.zeros(12))
    stick_moved = (trial.sensory[:, 9:21] != rest[9:21]).any(axis=1).mean()
    assert stick_moved > 0.02  # random babbling grasps a stick in ~1.2% of movements


def run_cli(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "macob.cli", *args], capture_output=True, text=True, cwd=cwd
    )


@pytest.mark.parametrize(
    "args, message",
    [
        (["--arch", "M-XX", "--iterations", "10"], "unknown architecture 'M-XX'; valid"),
        (["--arch", "RmB", "--env", "gazebo", "--iterations", "10"], "unknown environment"),
        (["--arch", "RmB", "--iterations", "0"], "iterations must be an integer in 1..10,000,000"),
        (["--arch", "RmB", "--iterations", "10", "--noise", "-1"], "noise must be"),
    ],
)
def test_cli_bad_input(tmp_path, args, message):
    out = tmp_path / "out"
    result = run_cli("explore", *args, "--out", str(out))
    assert result.returncode != 0
    assert message in result.stderr
    assert "Traceback" not in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1
    assert not out.exists()


def test_cli_unwritable_dir(tmp_path):
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    try:
        if os.access(locked, os.W_OK):
            pytest.skip("running as a user who can write anywhere")
        result = run_cli(
            "explore", "--arch", "RmB", "--iterations", "10", "--out", str(locked / "t")
        )
        assert result.returncode != 0 and "cannot write" in result.stderr
    finally:
        locked.chmod(0o700)


def test_cli_unwritable_path_is_a_file(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    result = run_cli("explore", "--arch", "RmB", "--iterations", "10", "--out", str(blocker / "t"))
    assert result.returncode != 0 and "cannot write" in result.stderr
    assert "Traceback" not in result.stderr


def test_cli_explore_summary(tmp_path):
    result = run_cli(
        "explore",
        "--arch",
        "RmB",
        "--iterations",
        "200",
        "--seed",
        "0",
        "--out",
        str(tmp_path / "t"),
        "--quiet",
    )
    assert result.returncode == 0, result.stderr
    assert "cells reached: magnetic1" in result.stdout
    again = run_cli(
        "explore",
        "--arch",
        "RmB",
        "--iterations",
        "200",
        "--seed",
        "0",
        "--out",
        str(tmp_path / "t"),
        "--quiet",
    )
    assert again.returncode == 0 and "200 iterations" in again.stdout


def test_versions_name_a_source_tree_macob_by_its_version(monkeypatch):
    from importlib import metadata

    import macob
    from macob.exploration import trial as trial_module

    def missing(package):
        raise metadata.PackageNotFoundError(package)

    monkeypatch.setattr(trial_module.metadata, "version", missing)
    found = trial_module.versions()
    assert found["macob"] == f"{macob.__version__} (source tree)"
    assert found["numpy"] == "not installed"


def test_versions_name_the_blas_kernels_that_run_the_trial():
    """OpenBLAS picks its kernels by processor or OPENBLAS_CORETYPE, and LWLR trials differ in
    rounding between kernels: the trial records the kernels it ran on."""
    import threadpoolctl

    if not any(i.get("internal_api") == "openblas" for i in threadpoolctl.threadpool_info()):
        pytest.skip("numpy does not run on OpenBLAS here")
    if platform.machine() not in ("x86_64", "AMD64"):
        pytest.skip("OPENBLAS_CORETYPE names x86-64 kernels")
    code = "from macob.exploration.trial import versions; print(versions()['blas'])"
    for kernel in ("Haswell", "Sandybridge"):
        env = {**os.environ, "OPENBLAS_CORETYPE": kernel}
        done = subprocess.run(
            [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
        )
        names = done.stdout.strip().split(" / ")
        assert names and all(n.startswith("openblas ") and n.endswith(f" {kernel}") for n in names)
