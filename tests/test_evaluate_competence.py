"""Competence evaluation (spec 5.2) on hand-made databases whose answers are known."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from macob.cli import main
from macob.envs import make_env
from macob.evaluate import competence as comp
from macob.evaluate.competence import (
    competence_goals,
    evaluate_competence,
    evaluate_trial,
    goals_csv,
    load_competence,
    read_goals_csv,
)
from macob.exploration.state import TrialState
from macob.exploration.store import TrialStore, load_trial

SHIPPED_GOALS = Path(__file__).parents[1] / "experiments" / "competence_goals.csv"


def make_trial(
    path: Path,
    motor: np.ndarray,
    sensory: np.ndarray,
    noise: float = 0.0,
    iterations: int | None = None,
    seed: int = 5,
):
    """A trial directory holding exactly the given database (as the trial runner writes it)."""
    env = make_env("reference", noise=noise)
    n = len(motor)
    store = TrialStore(path)
    store.create(
        {
            "arch": "RmB",
            "env": env.config(),
            "iterations": iterations or n,
            "seed": seed,
            "modules": ["flat"],
            "motor_dim": 12,
            "sensory_dim": 93,
        }
    )
    store.write_chunk(
        {
            "motor": motor,
            "sensory": sensory,
            "module": np.zeros(n, dtype=np.int16),
            "goal": np.full((n, 93), np.nan),
            "interest": np.zeros((n, 1)),
        },
        TrialState(),
        None,
    )
    return load_trial(path)


@pytest.fixture(scope="module")
def babbling():
    """4,000 random movements of the noise-free reference world and their outcomes."""
    env = make_env("reference")
    motor = np.random.default_rng(0).uniform(-1, 1, (4000, 12))
    return env, motor, env.execute_many(motor)


def test_shipped_goals_file_is_the_regenerated_set():
    shipped = read_goals_csv(SHIPPED_GOALS)
    goals = competence_goals()
    assert shipped.shape == goals.shape == (1000, 2)
    np.testing.assert_array_equal(shipped, goals)  # bit-identical
    assert SHIPPED_GOALS.read_text() == goals_csv(goals)
    assert (np.abs(goals) <= 1.5).all() and goals.min() < -1.4 and goals.max() > 1.4
    np.testing.assert_array_equal(competence_goals(10), goals[:10])
    with pytest.raises(ValueError, match="1000 goals"):
        competence_goals(1001)


def test_a_database_holding_the_exact_solutions_gives_zero_nn_error(tmp_path, babbling):
    env, motor, sensory = babbling
    ends = {s: np.unique(sensory[:, env.layout.final_position(s)], axis=0) for s in comp.SPACES}
    assert all(len(e) >= 2 for e in ends.values())  # the objects did move sometimes
    goals = np.vstack([ends["magnetic1"], ends["hookloop1"]])
    n_mag = len(ends["magnetic1"])
    trial = make_trial(tmp_path / "t", motor, sensory)
    result = evaluate_competence(trial, goals=goals, models=("NN",))
    assert result.errors.shape == (5, 1, 2, len(goals))
    np.testing.assert_array_equal(result.iterations, [0, 1000, 2000, 3000, 4000])
    final = result.errors[-1, 0]
    assert final[0, :n_mag].max() < 1e-12  # magnetic1 goals, magnetic1 space
    assert final[1, n_mag:].max() < 1e-12  # hookloop1 goals, hookloop1 space

    # A database without the moving movements cannot reach the moved positions.
    rest = env.execute(np.zeros(12))
    still = np.all(sensory[:, 21:45] == rest[21:45], axis=1)
    trial = make_trial(tmp_path / "still", motor[still], sensory[still])
    result = evaluate_competence(trial, goals=goals, models=("NN",))
    rest_mag = rest[env.layout.final_position("magnetic1")]
    np.testing.assert_allclose(
        result.errors[-1, 0, 0], np.linalg.norm(goals - rest_mag, axis=1), atol=1e-12
    )


def test_stored_results_recompute_from_their_commands(tmp_path, babbling):
    env, motor, sensory = babbling
    trial = make_trial(tmp_path / "t", motor[:400], sensory[:400], noise=0.1)
    result = evaluate_competence(trial, n_goals=30)
    assert result.settings["env"]["noise"] == 0.0  # noisy trial, noise-free evaluation
    np.testing.assert_array_equal(result.goals, competence_goals(30))
    assert np.abs(result.motor).max() <= 1.0
    flat = result.motor.reshape(-1, 12)
    reached = np.empty(result.reached.shape)
    for si, space in enumerate(result.spaces):
        dims = env.layout.final_position(space)
        s = env.execute_many(flat)[:, dims].reshape(result.reached.shape)
        reached[:, :, si] = s[:, :, si]
    np.testing.assert_array_equal(reached, result.reached)
    np.testing.assert_allclose(
        result.errors, np.linalg.norm(result.reached - result.goals, axis=-1)
    )
    # Checkpoint 0: an empty database, so uniform random commands, different per goal.
    assert len(np.unique(result.motor[0, 0, 0], axis=0)) == 30
    # Reproducible.
    again = evaluate_competence(trial, n_goals=30)
    np.testing.assert_array_equal(again.errors, result.errors)
    np.testing.assert_array_equal(again.motor, result.motor)
    # Medians pool the two spaces and the goals.
    np.testing.assert_allclose(result.medians()[-1, 1], np.median(result.errors[-1, 1].ravel()))


def test_evaluate_trial_stores_once_and_recomputes_on_new_settings(tmp_path, babbling, monkeypatch):
    _, motor, sensory = babbling
    path = tmp_path / "t"
    make_trial(path, motor[:200], sensory[:200])
    first = evaluate_trial(path, n_goals=10, models=("NN",))
    assert (path / "competence.npz").is_file() and (path / "competence.json").is_file()
    assert not list(path.glob(".*.tmp"))
    stamp = os.stat(path / "competence.npz").st_mtime_ns

    def fail(*args, **kwargs):
        raise AssertionError("recomputed a stored evaluation")

    monkeypatch.setattr(comp, "evaluate_competence", fail)
    again = evaluate_trial(path, n_goals=10, models=("NN",))
    np.testing.assert_array_equal(again.errors, first.errors)
    assert os.stat(path / "competence.npz").st_mtime_ns == stamp
    monkeypatch.undo()
    other = evaluate_trial(path, n_goals=12, models=("NN",))
    assert other.errors.shape[-1] == 12
    assert load_competence(path).errors.shape[-1] == 12


def test_unfinished_trials_and_bad_models_are_refused(tmp_path, babbling):
    _, motor, sensory = babbling
    trial = make_trial(tmp_path / "t", motor[:100], sensory[:100], iterations=400)
    with pytest.raises(ValueError, match="100 of its 400 iterations"):
        evaluate_competence(trial, n_goals=5)
    with pytest.raises(ValueError, match="valid models: NN, LWLR"):
        evaluate_competence(trial, n_goals=5, models=("GP",))


def test_cli_evaluate_prints_the_medians(tmp_path, babbling, capsys):
    _, motor, sensory = babbling
    path = tmp_path / "t"
    make_trial(path, motor[:100], sensory[:100])
    assert main(["evaluate", str(path), "--goals", "8", "--models", "NN", "--quiet"]) == 0
    printed = capsys.readouterr().out
    medians = load_competence(path).medians()[:, 0]
    assert f"{medians[-1]:8.4f}" in printed and "iterations" in printed
    assert main(["evaluate", str(tmp_path / "missing")]) == 2
    assert "not a trial directory" in capsys.readouterr().err
