"""Estimated CPU time of a trial of a sweep, to start the longest trials first and to show an
honest time left from the start.

The per-iteration costs are those measured on one core in docs/results/speed.md (2026-12-15):
an architecture's cost per iteration at 10,000 and 100,000 points of its database on the
reference environment, a movement's extra cost in each physics backend, and the cost of one
inverse of each exploitation model in the evaluation. Between and beyond the two sizes the cost
per iteration is taken as linear in the number of points.
"""

from __future__ import annotations

from macob.conditions import TrialSpec

# ms per iteration at 10k and at 100k points, reference environment
ARCH_MS = {
    "RmB": (0.07, 0.075),
    "F-NN-RGB": (1.1, 4.2),
    "F-LWLR-RGB": (5.9, 10.0),
    "M-NN-RMB": (0.25, 0.34),
    "M-NN-AMB": (0.33, 0.55),
    "M-LWLR-RMB": (2.2, 2.7),
    "M-LWLR-AMB": (4.0, 4.4),
}
# ms added to a movement by the backend, on top of the reference environment's
ENV_MS = {"reference": 0.0, "mujoco": 0.7, "mujoco-3d": 0.9, "mujoco-contact": 2.5,
          "mujoco-3d-contact": 3.0}
# ms of one inverse of an exploitation model (an evaluated goal), and of executing it
MODEL_MS = {"NN": 0.1, "LWLR": 3.0}
SPACES = 2


def per_iteration_ms(arch: str, points: float) -> float:
    """The cost of one iteration (ms) of `arch` with `points` points in its database."""
    at_10k, at_100k = ARCH_MS[arch]
    return max(0.0, at_10k + (at_100k - at_10k) * (points - 10_000) / 90_000)


def trial_seconds(spec: TrialSpec) -> float:
    """Estimated CPU seconds of one trial: its exploration, then its competence evaluation."""
    c, e = spec.condition, spec.evaluation
    n = c.iterations
    at_10k, at_100k = ARCH_MS.get(c.arch, ARCH_MS["M-LWLR-AMB"])
    slope = (at_100k - at_10k) / 90_000
    env = ENV_MS.get(c.env, max(ENV_MS.values()))
    explore_ms = n * (at_10k - slope * 10_000 + env) + slope * n * n / 2
    goals = e.goals * len(e.checkpoints) * SPACES
    evaluate_ms = goals * sum(MODEL_MS.get(m, MODEL_MS["LWLR"]) + 0.05 + env for m in e.models)
    return (max(explore_ms, 0.0) + evaluate_ms) / 1000
