"""The baselines experiment (macob.gym.baselines, macob.gym.baselines_report): the competence
protocol, the run order and resumption, the table and the CPU times, bad input."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from macob import make_env  # noqa: E402
from macob.evaluate.competence import competence_goals  # noqa: E402
from macob.evaluate.stats import exact_mann_whitney  # noqa: E402
from macob.gym import baselines, baselines_report  # noqa: E402

CATCH = [
    0.363538,
    -0.027745,
    -0.519518,
    -0.603115,
    -0.226084,
    -0.637467,
    0.872314,
    -0.9599,
    0.05893,
    0.849147,
    0.122423,
    -0.627551,
]
CAUGHT = np.array([-1.04109582, 0.53914184])


def test_errors_are_the_distances_to_where_the_target_ends():
    env = make_env("reference")
    goals = np.array([CAUGHT, CAUGHT + [0.3, 0.4], [-0.3, 1.1]])
    motor = np.array([CATCH, CATCH, np.zeros(12)])
    errors = baselines.errors_of("magnetic1", motor, goals, env)
    np.testing.assert_allclose(errors, [0.0, 0.5, 0.0], atol=1e-6)  # rest is (-0.3, 1.1)
    hand = env.execute(np.zeros(12))[env.layout.final_position("hand")]
    assert baselines.errors_of("hand", np.zeros((1, 12)), hand[None], env)[0] == 0.0
    # commands outside [-1, 1] are clipped, as the explorers' are
    np.testing.assert_array_equal(
        baselines.errors_of("hand", np.full((1, 12), 5.0), goals[:1], env),
        baselines.errors_of("hand", np.ones((1, 12)), goals[:1], env),
    )


def test_plan_runs_explorers_first_then_each_seed_in_full():
    runs = baselines.plan([0, 1])
    assert runs[:6] == [(arch, None, s) for s in (0, 1) for arch in baselines.EXPLORERS]
    seed0 = [(agent, target, 0) for agent in baselines.AGENTS for target in baselines.TARGETS]
    assert runs[6:14] == seed0 and len(runs) == 6 + 16
    assert (
        baselines.run_file(baselines.Path("d"), "PPO", "hand", 3).as_posix()
        == "d/runs/PPO/hand-seed3.json"
    )


def test_explorer_run_measures_every_target_at_every_checkpoint():
    goals = competence_goals(5)
    result = baselines.explorer_run("RmB", seed=0, movements=40, goals=goals)
    assert result["sizes"] == [0, 10, 20, 30, 40]
    assert set(result["errors"]) == set(baselines.TARGETS)
    errors = np.array(result["errors"]["hand"])
    assert errors.shape == (5, 5) and (errors >= 0).all()
    # RmB's NN inverse can only get closer as its database grows, on the goals it reaches
    assert np.median(errors[-1]) <= np.median(errors[0])


def _run(method, target, seed, sizes, errors, cpu=1.0):
    return {
        "method": method,
        "seed": seed,
        "movements": sizes[-1],
        "goals": len(errors[0]),
        "sizes": sizes,
        "errors": {target: errors} if target else {t: errors for t in baselines.TARGETS},
        "cpu_seconds": cpu,
        "settings": {},
    }


def test_table_reads_the_budget_checkpoint_and_names_the_runs_in_it():
    runs = [
        _run("RmB", None, 0, [0, 50, 100], [[2.0, 2.0], [0.05, 1.0], [0.05, 0.05]]),
        _run("RmB", None, 1, [0, 50, 100], [[2.0, 2.0], [0.3, 0.3], [0.0, 0.0]]),
        _run("PPO", "hand", 0, [0, 51.2, 102.4], [[1.0, 1.0], [0.5, 0.02], [0, 0]], cpu=7),
    ]
    text = baselines_report.table(runs, 50)
    rows = {
        line.split(" | ")[0].lstrip("| "): line
        for line in text.splitlines()
        if line.startswith("| ")
    }
    # RmB at 50: per-seed medians 0.525 and 0.3 -> median 0.4125; success (1/2 + 0/2) / 2
    assert "0.412 [0.300 - 0.525], success 25%, n=2 (seeds 0, 1)" in rows["RmB"]
    assert (
        rows["PPO"].count("not run") == 3
        and "0.260 [0.260 - 0.260], success 50%, n=1" in rows["PPO"]
    )
    assert rows["SAC+HER"].count("not run") == 4
    cpu = baselines_report.cpu_table(runs)
    assert "| PPO | hand | 0 | 102.4 | 7 |" in cpu or "| PPO | hand | 0 | 102 | 7 |" in cpu
    assert "| all | | | | 9 (0.00 core-hours) |" in cpu


def test_moved_fraction_counts_random_movements_that_move_the_target():
    assert baselines_report.moved_fraction("hand", n=200) == 1.0
    assert baselines_report.moved_fraction("magnetic1", n=200) < 0.05


def test_bad_budget_is_one_line_and_exit_2(tmp_path):
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    result = subprocess.run(
        [sys.executable, "-m", "macob.gym.baselines", "--out", str(tmp_path), "--movements", "2"],
        capture_output=True,
        text=True,
        env=env,
    )
    assert result.returncode == 2 and not list(tmp_path.iterdir())
    assert result.stderr.strip().splitlines() == [
        "error: --movements and --rl-movements must be >= 4 (got 2, 2), --goals in 1..1000 "
        "(got 200), --seeds >= 0 (got [0, 1, 2, 3, 4])"
    ]
    report = subprocess.run(
        [sys.executable, "-m", "macob.gym.baselines_report", str(tmp_path)],
        capture_output=True,
        text=True,
        env=env,
    )
    assert report.returncode == 2 and "no finished runs" in report.stderr


@pytest.mark.slow
def test_a_tiny_experiment_runs_every_method_and_resumes(tmp_path):
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    command = [
        sys.executable,
        "-m",
        "macob.gym.baselines",
        "--out",
        str(tmp_path),
        "--movements",
        "8",
        "--seeds",
        "0",
        "--goals",
        "3",
    ]
    first = subprocess.run(command, capture_output=True, text=True, env=env, check=True)
    files = sorted(tmp_path.glob("runs/*/*.json"))
    assert len(files) == 3 + 8 and len(first.stdout.splitlines()) == 11
    stored = {f: f.read_bytes() for f in files}
    again = subprocess.run(command, capture_output=True, text=True, env=env, check=True)
    assert again.stdout == "" and {f: f.read_bytes() for f in files} == stored
    ppo = json.loads((tmp_path / "runs" / "PPO" / "hand-seed0.json").read_text())
    assert ppo["sizes"][0] == 0 and ppo["sizes"][-1] >= 8 and ppo["cpu_seconds"] > 0


def test_committed_results_are_what_the_committed_runs_give():
    out = baselines.Path(__file__).resolve().parent.parent / "docs" / "results" / "rl-baselines"
    runs = baselines_report.load_runs(out)
    table = baselines_report.table(runs, 5000)
    assert (out / "table.md").read_text() == table
    assert (out / "table-10000.md").read_text() == baselines_report.table(runs, 10_000)
    assert (out / "cpu.md").read_text() == baselines_report.cpu_table(runs)
    readme = (out / "README.md").read_text()
    assert table in readme and baselines_report.cpu_table(runs) in readme


def test_the_committed_seed_level_tests_of_sac_her_against_the_explorers():
    """The README's tests with the seed as the unit: SAC + HER's per-seed median error above the
    explorers' at 5,000 movements, exact one-sided Mann-Whitney, as its Reading states."""
    out = baselines.Path(__file__).resolve().parent.parent / "docs" / "results" / "rl-baselines"
    runs = baselines_report.load_runs(out)
    stated = {"hand": 1 / 252, "stick1": 1 / 252, "magnetic1": 1 / 252, "hookloop1": 1 / 252}
    for target, floor in stated.items():
        sac = baselines_report.at_budget(runs, "SAC+HER", target, 5000)[0]
        for method in ("RmB", "M-NN-AMB", "M-LWLR-AMB"):
            explorer = baselines_report.at_budget(runs, method, target, 5000)[0]
            p = exact_mann_whitney(explorer, sac).p
            expected = 6 / 252 if (target, method) == ("hookloop1", "M-NN-AMB") else floor
            assert p == pytest.approx(expected, rel=1e-12), (target, method)
    readme = " ".join((out / "README.md").read_text().split())
    assert "p = 0.004 is the floor of that test" in readme and "(p = 0.024:" in readme


def test_the_committed_seed_level_tests_of_ppo():
    """The README's tests of PPO with the seed as the unit: above every explorer at 5,000
    movements (one tie on hookloop1), below SAC + HER on stick1 and the hand, level on the
    objects; exact one-sided Mann-Whitney, 5 seeds against 5."""
    out = baselines.Path(__file__).resolve().parent.parent / "docs" / "results" / "rl-baselines"
    runs = baselines_report.load_runs(out)
    for target in ("hand", "stick1", "magnetic1", "hookloop1"):
        ppo, _, seeds = baselines_report.at_budget(runs, "PPO", target, 5000)
        assert sorted(seeds) == [0, 1, 2, 3, 4]
        for method in ("RmB", "M-NN-AMB", "M-LWLR-AMB"):
            explorer = baselines_report.at_budget(runs, method, target, 5000)[0]
            p = exact_mann_whitney(explorer, ppo).p
            expected = 5 / 252 if (target, method) == ("hookloop1", "M-NN-AMB") else 1 / 252
            assert p == pytest.approx(expected, rel=1e-12), (target, method)
        sac = baselines_report.at_budget(runs, "SAC+HER", target, 5000)[0]
        p = exact_mann_whitney(ppo, sac).p
        expected = {"hand": 12 / 252, "stick1": 1 / 252}.get(target)
        if expected is None:  # both at the rest distance: PPO not below
            assert p > 0.4, target
        else:
            assert p == pytest.approx(expected, rel=1e-12), target
    readme = " ".join((out / "README.md").read_text().split())
    assert "except hookloop1 against M-NN-AMB (p = 0.020, the same tie)" in readme
    assert "PPO is below SAC + HER on stick1 (p = 0.004) and on the hand (p = 0.048)" in readme


def test_a_run_another_process_holds_is_left_to_it_and_done_once_it_is_free(tmp_path):
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    seed0 = baselines.run_file(tmp_path, "RmB", None, 0)
    seed0.parent.mkdir(parents=True)
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import sys, time\n"
            "from macob.exploration.lock import trial_lock\n"
            f"with trial_lock({str(seed0)!r}, wait=False):\n"
            "    print('held', flush=True)\n"
            "    time.sleep(600)\n",
        ],
        stdout=subprocess.PIPE,
        text=True,
        env=env,
    )
    try:
        assert holder.stdout.readline() == "held\n"
        command = [sys.executable, "-m", "macob.gym.baselines", "--out", str(tmp_path)]
        command += ["--movements", "8", "--seeds", "0", "1", "--goals", "3", "--methods", "RmB"]
        first = subprocess.run(command, capture_output=True, text=True, env=env, check=True)
        lines = first.stdout.splitlines()
        assert lines[0].startswith("RmB all seed 0: left to host ")
        assert lines[0].endswith(f", PID {holder.pid}") and lines[1].startswith("RmB all seed 1: ")
        assert not seed0.exists() and baselines.run_file(tmp_path, "RmB", None, 1).is_file()
    finally:
        holder.kill()
        holder.wait()
    again = subprocess.run(command, capture_output=True, text=True, env=env, check=True)
    assert (
        again.stdout.splitlines()[0].startswith("RmB all seed 0: ")
        and len(again.stdout.splitlines()) == 1
    )
    assert json.loads(seed0.read_text())["seed"] == 0
