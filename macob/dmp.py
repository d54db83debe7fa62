"""Dynamical Movement Primitives of the IROS 2016 setup (spec section 1), precomputed.

A motor vector m of n_dofs x 3 values holds, per DOF d, two basis weights m[2d], m[2d + 1]
(scaled by 500) and, after all the weights, one goal per DOF, m[2 n_dofs + d]. The initial
position is 0. Each DOF is a discrete DMP with a_y = 25, b_y = 6.25, dt = 0.04, tau = 1,
integrated by semi-implicit Euler for 50 steps; the phase used at step t is 0.96^t.

With y0 = 0 the trajectory is linear in the goal and in the forcing term, so it is computed as
y = alpha * g + front * (beta @ w), with alpha (50,) and beta (50, 2) integrated once per
variant. Variant "B" scales the forcing term by the goal (front = x * g, or x when g == 0).

The three basis variants of spec 1.5 differ in the centres c = -ln(linspace(first, last, 2))
and widths h = 2^1.5 / c:
    "A"  first = 0.4, last = 0.8,                 front x      (Explauto's copy of the fork)
    "B"  first = e^-1, last = 1.05 - e^-1,        front x * g  (upstream pydmps, run_time 1)
    "G"  first = e^-2, last = 1.05 - e^-2,        front x      (run_time 2; the default)
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

VARIANTS = ("A", "B", "G")
DEFAULT_VARIANT = "G"
N_STEPS = 50
N_BASES = 2
WEIGHT_SCALE = 500.0
A_Y = 25.0
B_Y = A_Y / 4.0
A_X = 1.0
DT = 2.0 / N_STEPS


@dataclass(frozen=True)
class Basis:
    """Basis centres and widths of one variant, and whether the goal scales the forcing."""

    centres: np.ndarray
    widths: np.ndarray
    goal_scaled: bool


def check_variant(variant: str) -> str:
    if variant not in VARIANTS:
        raise ValueError(f"unknown DMP variant {variant!r}; valid variants: {', '.join(VARIANTS)}")
    return variant


@functools.cache
def basis(variant: str) -> Basis:
    """Centres, widths and front term of a DMP variant (spec 1.5)."""
    check_variant(variant)
    first, last = {
        "A": (0.4, 0.8),
        "B": (np.exp(-1.0), 1.05 - np.exp(-1.0)),
        "G": (np.exp(-2.0), 1.05 - np.exp(-2.0)),
    }[variant]
    centres = -np.log(np.linspace(first, last, N_BASES))
    widths = N_BASES**1.5 / centres
    return Basis(centres=centres, widths=widths, goal_scaled=variant == "B")


def phase() -> np.ndarray:
    """Canonical phase x_t used at steps t = 1..50, (50,), updated before use as in pydmps."""
    x, values = 1.0, []
    for _ in range(N_STEPS):
        x = x - A_X * x * DT
        values.append(x)
    return np.array(values)


def _integrate(forcing: np.ndarray, goal: float) -> np.ndarray:
    """Semi-implicit Euler of one DOF from y = dy = 0, (50,) forcing -> (50,) positions."""
    y = dy = 0.0
    out = np.empty(N_STEPS)
    for t in range(N_STEPS):
        ddy = A_Y * (B_Y * (goal - y) - dy) + forcing[t]
        dy = dy + ddy * DT
        y = y + dy * DT
        out[t] = y
    return out


@functools.cache
def response(variant: str) -> tuple[np.ndarray, np.ndarray]:
    """The linear response of one DOF: alpha (50,) to a unit goal, beta (50, 2) to unit weights.

    beta is the response with front term x; variant B multiplies it by the goal.
    """
    b = basis(variant)
    x = phase()
    psi = np.exp(-b.widths * (x[:, None] - b.centres) ** 2)
    per_weight = x[:, None] * psi / psi.sum(axis=1, keepdims=True)
    alpha = _integrate(np.zeros(N_STEPS), 1.0)
    beta = np.stack([_integrate(per_weight[:, i], 0.0) for i in range(N_BASES)], axis=1)
    alpha.setflags(write=False)
    beta.setflags(write=False)
    return alpha, beta


def n_dofs(motor_dim: int) -> int:
    """Number of DOFs driven by a motor vector of this size (3 values per DOF)."""
    if motor_dim % (N_BASES + 1) or motor_dim == 0:
        raise ValueError(f"a DMP motor vector has 3 values per DOF; got size {motor_dim}")
    return motor_dim // (N_BASES + 1)


@functools.cache
def linear_map(variant: str, dofs: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Matrices turning weights (n, 2 d) and goals (n, d) into flat trajectories (n, 50 d).

    The weight matrix includes the 500 scaling and the front term x; variant B then scales
    each DOF's weight part by its goal. The third matrix stacks both, for the variants whose
    rollout is linear in the whole motor vector.
    """
    alpha, beta = response(variant)
    eye = np.eye(dofs)
    weights = WEIGHT_SCALE * np.einsum("tb,de->dbte", beta, eye).reshape(N_BASES * dofs, -1)
    goals = np.einsum("t,de->dte", alpha, eye).reshape(dofs, -1)
    both = np.vstack([weights, goals])
    for matrix in (weights, goals, both):
        matrix.setflags(write=False)
    return weights, goals, both


def rollout_many(motor: np.ndarray, variant: str = DEFAULT_VARIANT) -> np.ndarray:
    """Batched rollout: motor (n, 3 d) -> DOF positions (n, 50, d), before any clipping."""
    motor = np.asarray(motor, dtype=float)
    d = n_dofs(motor.shape[-1])
    weight_map, goal_map, motor_map = linear_map(check_variant(variant), d)
    if not basis(variant).goal_scaled:
        return (motor @ motor_map).reshape(len(motor), N_STEPS, d)
    weights, goals = motor[:, : N_BASES * d], motor[:, N_BASES * d :]
    forcing = (weights @ weight_map).reshape(-1, N_STEPS, d)
    forcing *= np.where(goals == 0.0, 1.0, goals)[:, None, :]
    return forcing + (goals @ goal_map).reshape(-1, N_STEPS, d)


def rollout(m: np.ndarray, variant: str = DEFAULT_VARIANT) -> np.ndarray:
    """One rollout: m (3 d,) -> DOF positions (50, d), before any clipping."""
    return rollout_many(np.asarray(m, dtype=float)[None], variant)[0]
