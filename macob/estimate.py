"""Estimated CPU time of a trial of a sweep, to start the longest trials first and to show an
honest time left from the start.

The per-iteration costs are those measured on one core in docs/results/speed.md (2026-12-15,
one 100,000-iteration trial per architecture, two such trials at a time on the 2 cores and
nothing else; the flat architectures' on 2026-12-24, after their interest left the critical
path, and the 3-D worlds' movements after their arm met the table, scaled by the same-run ratio
of the compiled servo ramp, 2026-12-24, second sitting; the modular NN architectures' by the
same-run ratio of the compiled k-d tree, 0.73x, third sitting). An architecture's cost per
iteration is the least-squares line through the cost of its 50 windows of 2,000 iterations, given
here at 10,000 and 100,000 points of its database on the reference environment (the line's average
over the trial is the trial's measured average); a movement's extra cost in each physics
backend; the cost of one inverse of each exploitation model in the evaluation (none at
checkpoint 0, where the model is empty). Between and beyond the two sizes the cost per
iteration is taken as linear in the number of points; an architecture registered outside the
paper's seven costs what the paper's of the same kind does. A busier machine makes every trial
slower, F-LWLR-RGB most, and a learning architecture's movements in the 3-D worlds, which use the
tools, cost more than the one movement cost per world says (docs/results/speed.md: how far the
estimate is off).
"""

from __future__ import annotations

from macob.conditions import TrialSpec
from macob.exploration.registry import architecture

# ms per iteration at 10k and at 100k points, reference environment
ARCH_MS = {
    "RmB": (0.075, 0.075),
    "F-NN-RGB": (0.52, 2.08),
    "F-LWLR-RGB": (2.81, 4.53),
    "M-NN-RMB": (0.22, 0.26),
    "M-NN-AMB": (0.28, 0.41),
    "M-LWLR-RMB": (1.62, 2.31),
    "M-LWLR-AMB": (3.44, 3.68),
}
# ms added to a movement by the backend, on top of the reference environment's
ENV_MS = {
    "reference": 0.0,
    "mujoco": 0.7,
    "mujoco-3d": 3.3,
    "mujoco-contact": 2.5,
    "mujoco-3d-contact": 3.1,
}
# ms of one inverse of an exploitation model (an evaluated goal), and of executing its command
# in the reference environment
MODEL_MS = {"NN": 0.1, "LWLR": 3.0}
EXECUTE_MS = 0.05
SPACES = 2


def measured_like(arch: str) -> str:
    """The measured architecture whose costs stand for `arch`: itself, or for a registered one
    (macob.exploration.registry) the paper's with the same modules, model and use of interest."""
    if arch in ARCH_MS:
        return arch
    a = architecture(arch)
    return next(
        name
        for name in ARCH_MS
        if (b := architecture(name)).modular == a.modular
        and b.model == a.model
        and b.reads_interest == a.reads_interest
    )


def _line(arch: str) -> tuple[float, float]:
    """The cost per iteration as intercept (ms, at 0 points) and slope (ms per point)."""
    at_10k, at_100k = ARCH_MS[measured_like(arch)]
    slope = (at_100k - at_10k) / 90_000
    return at_10k - slope * 10_000, slope


def per_iteration_ms(arch: str, points: float) -> float:
    """The cost of one iteration (ms) of `arch` with `points` points in its database."""
    intercept, slope = _line(arch)
    return max(0.0, intercept + slope * points)


def trial_seconds(spec: TrialSpec) -> float:
    """Estimated CPU seconds of one trial: its exploration (the integral of the cost per
    iteration over its database sizes), then its competence evaluation."""
    c, e = spec.condition, spec.evaluation
    n, env = c.iterations, ENV_MS[c.env]
    intercept, slope = _line(c.arch)
    explore_ms = n * (intercept + env) + slope * n * n / 2
    # every checkpoint executes a command per goal; at 0 % the model is empty (random commands)
    per_checkpoint = e.goals * SPACES * len(e.models)
    inverted = sum(f > 0 for f in e.checkpoints)
    evaluate_ms = per_checkpoint * len(e.checkpoints) * (
        EXECUTE_MS + env
    ) + e.goals * SPACES * inverted * sum(MODEL_MS[m] for m in e.models)
    return (max(explore_ms, 0.0) + evaluate_ms) / 1000
