"""The NN errors split into coverage and noise-free replay (macob.evaluate.replay)."""

import numpy as np
import pytest

from macob import explore
from macob.evaluate.competence import SPACES, evaluate_competence
from macob.evaluate.replay import nn_replay


@pytest.fixture(scope="module", params=[0.0, 0.1], ids=["no-noise", "noise"])
def evaluated(request, tmp_path_factory):
    trial = explore(
        arch="M-NN-RMB",
        iterations=1500,
        seed=2,
        noise=request.param,
        out=tmp_path_factory.mktemp("replay") / "t",
    )
    return (
        request.param,
        trial,
        evaluate_competence(trial, n_goals=60, models=("NN",), checkpoints=(0.5, 1.0)),
    )


def test_coverage_and_replay_against_brute_force(evaluated):
    noise, trial, competence = evaluated
    found = nn_replay(trial, competence)
    assert found.coverage.shape == found.replay.shape == (len(SPACES), 60)
    size = int(competence.iterations[-1])
    for si, space in enumerate(SPACES):
        stored = trial.sensory[:size][:, trial.layout.final_position(space)]
        for gi, goal in enumerate(competence.goals):
            d = np.sqrt(((stored - goal) ** 2).sum(axis=1))
            nearest = int(np.flatnonzero(d == d.min())[0])  # ties: the first stored
            np.testing.assert_array_equal(trial.motor[nearest], competence.motor[-1, 0, si, gi])
            reached = competence.reached[-1, 0, si, gi]
            assert found.coverage[si, gi] == pytest.approx(d.min(), rel=1e-12, abs=1e-15)
            assert found.replay[si, gi] == pytest.approx(
                np.linalg.norm(stored[nearest] - reached), rel=1e-12, abs=1e-15
            )
    # the error is at most coverage + replay (triangle inequality)
    assert (competence.errors[-1, 0] <= found.coverage + found.replay + 1e-12).all()
    if noise == 0:
        assert (found.replay < 1e-12).all()  # a noise-free replay lands where it did (rounding)
        np.testing.assert_allclose(found.coverage, competence.errors[-1, 0], rtol=1e-6)
    else:
        assert (found.replay > 0.01).any()  # some noisy outcomes do not replay


def test_a_random_command_has_no_coverage(evaluated):
    _, trial, competence = evaluated
    changed = competence.motor.copy()
    changed[-1, 0, 0, 0] = 0.123  # not a stored command
    found = nn_replay(trial, type(competence)(**{**competence.__dict__, "motor": changed}))
    assert np.isnan(found.coverage[0, 0]) and np.isnan(found.replay[0, 0])
    assert not np.isnan(found.coverage[0, 1:]).any()


def test_without_nn_exploitation_it_refuses(evaluated):
    _, trial, competence = evaluated
    with pytest.raises(ValueError, match="no NN exploitation"):
        nn_replay(trial, type(competence)(**{**competence.__dict__, "models": ("LWLR",)}))
