"""When a trial first moves the hand, a stick and an object, from its database."""

from __future__ import annotations

import numpy as np

from macob import explore
from macob.evaluate.competence import evaluation_env
from macob.evaluate.discoveries import first_moves, interest_crossing, trial_discoveries
from macob.exploration.store import TrialStore, load_trial
from macob.layout import layout_of
from macob.scene import load_scene


def test_first_moves_on_known_outcomes():
    scene = load_scene()
    layout = layout_of(scene)
    rest = np.zeros(layout.dim)
    sensory = np.zeros((6, layout.dim))
    sensory[2:, layout.final_position("hand")] = 0.3  # the hand moves at iteration 3
    sensory[4, layout.final_position("stick2")[0]] = 1e-3  # stick2 at 5
    assert first_moves(sensory, rest, layout, scene) == {"hand": 3, "stick": 5, "object": None}
    sensory[5, layout.final_position("hookloop1")[1]] = 0.5
    assert first_moves(sensory, rest, layout, scene)["object"] == 6


def test_interest_crossing():
    scene = load_scene()
    modules = ["hand", "stick1", "stick2", "magnetic1"]
    interest = np.zeros((5, 4))
    interest[:, 0] = 0.5
    interest[3:, 2] = 0.6
    assert interest_crossing(interest, modules, scene) == 4
    assert interest_crossing(interest[:3], modules, scene) is None
    assert interest_crossing(interest, ["magnetic1"], scene) is None


def test_a_trials_discoveries_are_read_from_its_database(tmp_path):
    path = tmp_path / "trial"
    explore("M-NN-AMB", iterations=300, seed=3, out=path, checkpoint_every=300)
    found = trial_discoveries(path)
    trial = load_trial(path)
    env = evaluation_env(TrialStore(path).config(), path)
    rest = env.execute(np.zeros(env.motor_dim))
    layout = trial.layout
    sticks = [i for s in ("stick1", "stick2") for i in layout.final_position(s)]
    moved = np.any(np.abs(trial.sensory[:, sticks] - rest[sticks]) > 1e-6, axis=1)
    assert found["stick"] == (int(np.argmax(moved)) + 1 if moved.any() else None)
    assert found["hand"] == 1  # every movement ends away from rest
    assert "interest" in found
