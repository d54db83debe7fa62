"""Estimated trial costs: linear cost per iteration in the database size, its integral."""

from __future__ import annotations

import pytest

from macob.conditions import Condition, Evaluation, TrialSpec
from macob.estimate import ARCH_MS, per_iteration_ms, trial_seconds


def spec(arch="M-NN-AMB", iterations=100_000, env="reference", goals=0, models=("NN",)):
    return TrialSpec(
        study="s",
        condition=Condition(name="c", arch=arch, env=env, iterations=iterations),
        index=0,
        seed=0,
        evaluation=Evaluation(goals=goals, models=models),
    )


def test_per_iteration_cost_meets_the_measured_points():
    for arch, (at_10k, at_100k) in ARCH_MS.items():
        assert per_iteration_ms(arch, 10_000) == pytest.approx(at_10k)
        assert per_iteration_ms(arch, 100_000) == pytest.approx(at_100k)


def test_a_trial_is_the_sum_of_its_iterations():
    for arch in ARCH_MS:
        for n in (2_000, 20_000, 100_000):
            brute = sum(per_iteration_ms(arch, k) for k in range(0, n, 10)) * 10 / 1000
            assert trial_seconds(spec(arch, n)) == pytest.approx(brute, rel=2e-3)


def test_physics_and_evaluation_add_to_the_cost():
    base = trial_seconds(spec())
    assert trial_seconds(spec(env="mujoco")) == pytest.approx(base + 100_000 * 0.7 / 1000)
    # 1,000 goals x 4 checkpoints with a model (0 % has none) x 2 spaces x 3 ms of LWLR
    assert trial_seconds(spec(goals=1000, models=("NN", "LWLR"))) > base + 1000 * 4 * 2 * 3e-3
    # the flat LWLR architecture is the most expensive, RmB the cheapest
    costs = {arch: trial_seconds(spec(arch)) for arch in ARCH_MS}
    assert max(costs, key=costs.get) == "F-LWLR-RGB" and min(costs, key=costs.get) == "RmB"


def test_the_empty_model_of_checkpoint_0_costs_no_inverse():
    def evaluation(checkpoints):
        return TrialSpec(
            study="s",
            condition=Condition(name="c", arch="RmB", iterations=1000),
            index=0,
            seed=0,
            evaluation=Evaluation(goals=100, models=("LWLR",), checkpoints=checkpoints),
        )

    execute = 100 * 2 * 0.05 / 1000  # 100 goals x 2 spaces, 0.05 ms each
    inverse = 100 * 2 * 3.0 / 1000  # one LWLR inverse per goal and space
    with_zero = trial_seconds(evaluation((0.0, 0.5, 1.0)))
    assert with_zero - trial_seconds(evaluation((0.5, 1.0))) == pytest.approx(execute)
    assert trial_seconds(evaluation((0.5, 1.0))) - trial_seconds(
        evaluation((1.0,))
    ) == pytest.approx(execute + inverse)
