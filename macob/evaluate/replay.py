"""Where an NN-exploitation error comes from: the database's coverage, and the noise-free replay.

For a goal g of a space (an object's final position), the NN inverse (spec 5.2) returns the
command m_i of the stored pair (m_i, s_i) whose outcome s_i (the object's stored final position)
is nearest g; the evaluation executes m_i once in the noise-free environment and reaches r. Then

    coverage = |g - s_i|   how near the database came to the goal during exploration
    replay   = |s_i - r|   how far the noise-free replay lands from what was stored

and the error |g - r| is at most coverage + replay. In a noise-free trial the replay is 0 up to
rounding (about 1e-16: the environment is deterministic), so the error is the coverage. In a
noisy trial s_i is one draw of a noisy movement (stick-angle noise while a stick is held), and
the replay of a command that once moved an object near g need not even catch it: an
architecture whose database covers the goals better can still have the larger error (the
paper: "the noise affects only the exploration data, since exploitation is evaluated
noise-free").

    nn_replay(trial, competence)  -> NNReplay: coverage, replay (spaces, goals) at the last
                                     checkpoint
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from macob.evaluate.competence import SPACES, Competence
from macob.exploration.store import Trial


@dataclass(frozen=True)
class NNReplay:
    """coverage, replay: (spaces, goals) float64 distances in arm lengths, NaN where the NN
    command is not a stored one (a database too small to infer: a random command)."""

    coverage: np.ndarray
    replay: np.ndarray


def nn_replay(trial: Trial, competence: Competence) -> NNReplay:
    """`NNReplay` of a loaded trial (`macob.load_trial`) and its NN competence at the last
    checkpoint (`evaluate_competence` with "NN" among its models)."""
    if "NN" not in competence.models:
        raise ValueError("nn_replay: the competence has no NN exploitation")
    size = int(competence.iterations[-1])
    motor = trial.motor[:size]
    rows: dict[bytes, list[int]] = {}
    for i, m in enumerate(motor):
        rows.setdefault(m.tobytes(), []).append(i)
    mi = competence.models.index("NN")
    coverage = np.full((len(SPACES), len(competence.goals)), np.nan)
    replay = np.full_like(coverage, np.nan)
    for si, space in enumerate(SPACES):
        stored = trial.sensory[:size][:, trial.layout.final_position(space)]
        for gi, (goal, command) in enumerate(
            zip(competence.goals, competence.motor[-1, mi, si], strict=True)
        ):
            same = rows.get(np.ascontiguousarray(command).tobytes())
            if same is None:
                continue
            # a command stored more than once (noise: several outcomes): the NN took the nearest
            outcome = stored[min(same, key=lambda i: np.linalg.norm(stored[i] - goal))]
            coverage[si, gi] = np.linalg.norm(goal - outcome)
            replay[si, gi] = np.linalg.norm(outcome - competence.reached[-1, mi, si, gi])
    return NNReplay(coverage=coverage, replay=replay)
