"""The claims a study tests: the smallest p at n, verdicts, the central claim's rows."""

from __future__ import annotations

from itertools import combinations
from math import comb

import numpy as np
import pytest
from scipy import stats

from macob.conditions import Condition
from macob.evaluate import paper
from macob.evaluate.claim_summary import summarise
from macob.evaluate.claims import (
    FULL_LENGTH_RESULTS,
    central_claim_rows,
    paper_claim_rows,
    passing_p,
    verdict,
)
from macob.evaluate.paper import ACROSS_MODELS, ACROSS_NOISE, FLAT, MODULAR
from macob.evaluate.replica import replica_pass_shares
from macob.evaluate.samples import ConditionSample
from macob.evaluate.stats import (
    MONTE_CARLO,
    exact_mann_whitney,
    format_p,
    mann_whitney,
    p_at_n,
    rank_sum_distribution,
    smallest_p,
)


@pytest.mark.parametrize("n1, n2", [(1, 1), (3, 4), (6, 6), (7, 5), (10, 10), (20, 20)])
def test_the_exact_floor_is_one_over_the_orderings(n1, n2):
    assert smallest_p(n1, n2, exact=True) == 1 / comb(n1 + n2, n1)
    separated = exact_mann_whitney(np.arange(n1), n1 + np.arange(n2))
    assert separated.method == "exact"
    assert separated.p == pytest.approx(1 / comb(n1 + n2, n1), rel=1e-9)


def test_the_floors_of_ten_and_twenty_trials():
    """10 against 10: 5.4e-6 exact, where scipy's normal approximation gives 9.1e-5; 20
    against 20: 7.3e-12 exact, 3.4e-8 approximated."""
    assert f"{smallest_p(10, 10, exact=True):.1e}" == "5.4e-06"
    assert f"{smallest_p(10, 10):.1e}" == "9.1e-05"
    assert f"{smallest_p(20, 20, exact=True):.1e}" == "7.3e-12"
    assert f"{smallest_p(20, 20):.1e}" == "3.4e-08"


def brute_force(lower, higher) -> float:
    """The exact one-sided p by enumerating every labelling of the pooled values."""
    pooled = np.concatenate([lower, higher])
    ranks = stats.rankdata(pooled)
    observed = ranks[: len(lower)].sum()
    sums = [ranks[list(c)].sum() for c in combinations(range(len(pooled)), len(lower))]
    return float(np.mean(np.array(sums) <= observed + 1e-9))


@pytest.mark.parametrize("seed", range(12))
def test_the_exact_test_is_the_enumeration_ties_included(seed):
    rng = np.random.default_rng(seed)
    lower = rng.integers(0, 4, rng.integers(1, 7)).astype(float)  # many ties
    higher = rng.integers(1, 6, rng.integers(1, 7)).astype(float)
    test = exact_mann_whitney(lower, higher)
    assert test.method == "exact" and test.p_error == 0.0
    assert test.p == pytest.approx(brute_force(lower, higher), abs=1e-12)
    assert test.statistic == stats.mannwhitneyu(lower, higher).statistic


def test_the_exact_test_is_scipys_exact_test_without_ties():
    rng = np.random.default_rng(5)
    for _ in range(10):
        x, y = rng.normal(size=10), rng.normal(size=10) + 0.7
        assert exact_mann_whitney(x, y).p == pytest.approx(
            stats.mannwhitneyu(x, y, alternative="less", method="exact").pvalue, rel=1e-9
        )


def test_rank_sum_distribution_counts_every_labelling():
    doubled = np.rint(2 * stats.rankdata([1, 1, 2, 3, 3, 3, 5])).astype(np.int64)
    ways = rank_sum_distribution(doubled, 3)
    assert ways.sum() == comb(7, 3)
    sums = [doubled[list(c)].sum() for c in combinations(range(7), 3)]
    assert ways.tolist() == np.bincount(sums, minlength=len(ways)).tolist()


def test_beyond_the_enumeration_a_monte_carlo_p_with_its_error():
    rng = np.random.default_rng(9)
    x, y = rng.integers(0, 20, 30).astype(float), rng.integers(3, 23, 30).astype(float)
    exact = exact_mann_whitney(x, y)
    sampled = exact_mann_whitney(x, y, exact_cells=0)
    assert sampled.method == "monte-carlo" and sampled.p_error > 0
    assert abs(sampled.p - exact.p) < 4 * sampled.p_error
    assert sampled.statistic == exact.statistic
    separated = exact_mann_whitney(np.arange(30), 30 + np.arange(30), exact_cells=0)
    assert separated.p == pytest.approx(1 / (1 + MONTE_CARLO))  # never below 1 / draws


def test_verdicts():
    assert verdict(1e-30, 1e-23, 1e-40) == "yes"
    assert verdict(1e-3, 1e-23, 1e-3) == "yes at this n"  # the bound is out of reach
    assert verdict(0.2, 1e-23, 1e-3) == "no"  # out of reach, and no direction
    assert verdict(1e-3, 1e-5, 1e-8) == "no"  # reachable and not reached
    assert verdict(0.049, 0.05, 1e-8) == "yes" and verdict(0.05, 0.05, 1e-8) == "no"


def result(
    arch: str, noise: float, cells, errors, iterations: int = 100_000, committed: bool = True
):
    """A condition of n trials: cells (n * 2,) and errors (n * k,), in trial order, the same
    errors for both models; committed=False: without per-goal errors (trials.csv only)."""
    n = len(cells) // 2
    condition = Condition(
        name=f"{arch}/{noise}", arch=arch, noise=noise, trials=n, iterations=iterations
    )
    by_trial = np.asarray(errors, float).reshape(n, -1)
    medians = np.median(by_trial, axis=1)
    return ConditionSample(
        condition,
        np.asarray(cells, float).reshape(n, 2),
        {"NN": medians, "LWLR": medians},
        {"NN": by_trial, "LWLR": by_trial} if committed else None,
    )


def study(better: float, iterations: int = 100_000, committed: bool = True, trials: int = 4):
    """Modular conditions `better` times the non-modular ones (cells up, errors down), `trials`
    trials each (4: a floor of 1 / 70 with the trials as units)."""
    rng = np.random.default_rng(0)
    rows = []
    for noise in (0.0, 0.1):
        for arch in FLAT + MODULAR:
            gain = better if arch in MODULAR else 1.0
            rows.append(
                result(
                    arch,
                    noise,
                    rng.uniform(10, 20, 2 * trials) * gain,
                    rng.uniform(0.1, 0.2, 20 * trials) / gain,
                    iterations,
                    committed,
                )
            )
    return rows


def test_per_trial_values_are_a_trials_mean_cells_or_median_error():
    sample = result(
        "RmB", 0.0, [1.0, 3.0, 10.0, 20.0, 5.0, 5.0], [0.1, 0.5, 0.2, 0.9, 0.8, 0.3, 0.4, 0.4, 0.6]
    )
    assert sample.per_trial(None).tolist() == [2.0, 15.0, 5.0]
    assert sample.per_trial("NN").tolist() == [0.2, 0.8, 0.4]
    assert sample.pooled(None).tolist() == [1.0, 3.0, 10.0, 20.0, 5.0, 5.0]


def test_the_trial_test_decides_and_the_pooled_test_is_secondary():
    conditions = study(better=3.0, trials=3)
    rows = central_claim_rows(conditions, models=("NN",))
    row = next(
        r
        for r in rows
        if r["table"] == "I"
        and r["higher"] == "M-NN-AMB"
        and r["lower"] == "RmB"
        and r["noise"] == "No"
    )
    by_name = {c.condition.arch: c for c in conditions if c.condition.noise == 0}
    lower, higher = by_name["RmB"].trial_cells(), by_name["M-NN-AMB"].trial_cells()
    assert row["p_trials"] == pytest.approx(brute_force(lower, higher))
    assert row["p_trials_method"] == "exact"
    assert (row["trials_lower"], row["trials_higher"]) == (3, 3)
    assert row["smallest_p_trials"] == 1 / comb(6, 3)  # 0.05: 3 trials
    assert row["verdict"] == verdict(row["p_trials"], 0.05, 1 / comb(6, 3))
    assert row["p_pooled"] == pytest.approx(
        stats.mannwhitneyu(
            by_name["RmB"].pooled_cells(), by_name["M-NN-AMB"].pooled_cells(), alternative="less"
        ).pvalue
    )
    pooled = next(r for r in rows if r["claim"].startswith("modular pooled"))
    assert (pooled["trials_lower"], pooled["trials_higher"]) == (9, 12)
    assert pooled["p_trials"] == pytest.approx(1 / comb(21, 9))  # fully separated
    assert summarise(rows)[0].trials_p == format_p(1 / comb(21, 9))


def test_without_per_goal_errors_table_ii_is_tested_on_the_trials_only():
    rows = paper_claim_rows(study(better=3.0, committed=False), models=("NN", "LWLR"))
    table_ii = [r for r in rows if r["table"] == "II"]
    assert table_ii and {r["p_pooled"] for r in table_ii} == {None}
    assert all(r["p_trials"] is not None for r in table_ii)
    assert all(r["p_pooled"] is not None for r in rows if r["table"] == "I")
    assert {g.pooled_p for g in summarise(table_ii)} == {"no per-goal errors"}


def test_the_paper_claims_are_tested_whole():
    """Table I's flat-below-modular across noise levels, Table II's claims across exploitation
    models, each pair once, beside the pairs within one noise level and model."""
    rows = paper_claim_rows(study(better=3.0), models=("NN", "LWLR"))
    across = [r for r in rows if r["scope"] == ACROSS_NOISE]
    assert len(across) == 2 * 3 * 4 and {r["table"] for r in across} == {"I"}
    assert any(r["lower"] == "F-LWLR-RGB/0.1" and r["higher"] == "M-NN-RMB/0.0" for r in across)
    models = [r for r in rows if r["scope"] == ACROSS_MODELS]
    flat = [r for r in models if r["claim"].startswith("every flat")]
    amb = [r for r in models if r["claim"].startswith("every RMB")]
    assert len(flat) == 2 * 2 * 3 * 4 and len(amb) == 2 * 2 * 2
    assert any(
        r["lower"] == "M-NN-AMB/0.0 (LWLR)" and r["higher"] == "M-LWLR-RMB/0.0 (NN)" for r in amb
    )
    pairs = [(r["claim"], r["model"], r["lower"], r["higher"]) for r in rows]
    assert len(pairs) == len(set(pairs))
    assert all(r["verdict"].startswith("yes") for r in across + flat)  # modular 3x better


def test_a_claim_that_fails_in_a_short_study_points_to_the_full_length():
    short = summarise(central_claim_rows(study(better=1 / 3, iterations=10_000), ("NN",)))
    assert {g.at_this_length for g in short} == {
        f"{v} at 10,000 iterations (at 100,000: {FULL_LENGTH_RESULTS})"
        for v in ("no", "0 of 4 pairs")
    }
    full = summarise(central_claim_rows(study(better=1 / 3), ("NN",)))
    assert {g.at_this_length for g in full} == {"no", "0 of 4 pairs"}
    holds = summarise(central_claim_rows(study(better=3.0, iterations=10_000), ("NN",)))
    assert {g.at_this_length for g in holds} == {"yes"}


def test_the_central_claim_holds_when_modular_is_better():
    rows = central_claim_rows(study(better=3.0), models=("NN", "LWLR"))
    # per noise and table: 1 pooled + 4 modular x 2 baselines
    assert len(rows) == 2 * 2 * (1 + 8)
    assert {r["model"] for r in rows} == {"", "NN"}
    assert all(r["verdict"] == "yes" for r in rows)
    pooled = next(r for r in rows if r["claim"].startswith("modular pooled"))
    assert (pooled["n_lower"], pooled["n_higher"]) == (24, 32)  # 3 x 8 against 4 x 8 cells
    assert (pooled["trials_lower"], pooled["trials_higher"]) == (12, 16)
    assert {r["iterations"] for r in rows} == {100_000}
    assert pooled["threshold"] == 0.01
    groups = summarise(rows)
    assert len(groups) == 2 * 2 * 3 and all(g.verdict == "yes" for g in groups)


def test_the_central_claim_fails_when_modular_is_worse():
    rows = central_claim_rows(study(better=1 / 3), models=("NN",))
    assert all(r["verdict"] == "no" for r in rows)
    assert {g.verdict for g in summarise(rows)} == {"no", "0 of 4 pairs"}


def test_paper_claims_are_judged_against_the_floor_at_this_n():
    rows = paper_claim_rows(study(better=3.0), models=("NN", "LWLR"))
    amb = [r for r in rows if r["claim"] == "M-NN-RMB < M-NN-AMB"]
    assert len(amb) == 1 and amb[0]["smallest_p_trials"] == 1 / comb(8, 4)
    # 4 trials against 4 cannot reach 1e-23: the direction is what is asked
    assert passing_p(1e-23, amb[0]["smallest_p_trials"], amb[0]["threshold_at_n"]) == 0.05
    flat = [
        r
        for r in rows
        if r["table"] == "I" and r["claim"].startswith("every flat") and r["scope"] == paper.SAME
    ]
    assert len(flat) == 2 * 3 * 4 and all(r["verdict"] == "yes" for r in flat)
    table_ii = [r for r in rows if r["table"] == "II" and r["claim"].startswith("every flat")]
    assert table_ii and all(r["verdict"] == "yes at this n" for r in table_ii)


def test_the_exact_test_keeps_tied_small_samples_above_their_floor():
    tied, higher = [1.0, 1.0, 1.0, 1.0], [2.0, 3.0, 4.0, 5.0]  # F-NN-RGB's cells: all 1
    floor = smallest_p(4, 4, exact=True)
    assert floor == pytest.approx(1 / 70)
    assert mann_whitney(tied, higher).p < floor  # the normal approximation
    assert exact_mann_whitney(tied, higher).p == pytest.approx(1 / 70)
    half = exact_mann_whitney([1.0, 1.0, 3.0, 4.0], [1.0, 1.0, 3.0, 4.0]).p
    assert 0.5 < half < 0.75  # identical samples
    assert exact_mann_whitney([1.0], [2.0]).p == pytest.approx(0.5)  # one trial


def test_too_few_values_are_untestable_not_a_failure():
    from macob.evaluate.claims import UNTESTABLE, verdict

    assert verdict(1 / 6, 0.05, 1 / 6) == UNTESTABLE  # 2 against 2, completely separated
    assert verdict(0.9, 0.05, 1 / 6) == UNTESTABLE  # the other way: still too few
    assert verdict(0.05, 0.05, 0.05) == UNTESTABLE  # 3 trials as units: floor 0.05
    assert verdict(0.014, 0.05, 0.014) == "yes"
    assert verdict(0.2, 0.05, 0.014) == "no"
    assert verdict(0.01, 1e-23, 7.8e-5) == "yes at this n"


def test_table_i_claims_at_the_paper_length_carry_the_exact_replica():
    """Each Table I row at 100,000 iterations says how often the paper's own distributions,
    drawn with its sample sizes, pass its pair, and its claim how often every pair passes at
    once; Table II (only medians in the paper) and shorter studies have none."""
    rows = paper_claim_rows(study(better=3.0), models=("NN",))
    flat = [
        r
        for r in rows
        if r["table"] == "I" and r["claim"].startswith("every flat") and r["noise"] == "Yes"
    ]
    names = [f"{a}/0.1" for a in FLAT + MODULAR]
    expected = replica_pass_shares(
        {f"{a}/0.1": paper.TABLE_I[(a, True)] for a in FLAT + MODULAR},
        dict.fromkeys(names, 4),
        [((r["lower"],), (r["higher"],), 0.05) for r in flat],
        values_per_trial=2,
    )
    assert tuple(r["replica_passes"] for r in flat) == expected.pairs
    assert {r["replica_every"] for r in flat} == {expected.every}
    assert 0 < expected.every < 1
    # 4 trials against 4 cannot reach 1e-23: a replica passes on the direction, p < 0.05
    amb = next(r for r in rows if r["claim"] == "M-NN-RMB < M-NN-AMB")
    assert (
        amb["replica_passes"]
        == replica_pass_shares(
            {f"{a}/0.0": paper.TABLE_I[(a, False)] for a in ("M-NN-RMB", "M-NN-AMB")},
            {"M-NN-RMB/0.0": 4, "M-NN-AMB/0.0": 4},
            [(("M-NN-RMB/0.0",), ("M-NN-AMB/0.0",), 0.05)],
            values_per_trial=2,
        ).every
    )
    assert all(r["replica_passes"] is None for r in rows if r["table"] == "II")
    pooled = next(
        r
        for r in central_claim_rows(study(better=3.0), ("NN",))
        if r["claim"].startswith("modular pooled") and r["table"] == "I"
    )
    names = {a: f"{a}/0.0" for a in FLAT + MODULAR}
    assert (
        pooled["replica_every"]
        == replica_pass_shares(
            {names[a]: paper.TABLE_I[(a, False)] for a in FLAT + MODULAR},
            dict.fromkeys(names.values(), 4),
            [(tuple(names[a] for a in FLAT), tuple(names[a] for a in MODULAR), 0.01)],
            values_per_trial=2,
        ).every
    )
    groups = summarise(rows)
    assert {g.replica_every for g in groups if g.table == "II"} == {None}
    short = paper_claim_rows(study(better=3.0, iterations=10_000), models=("NN",))
    assert {r["replica_passes"] for r in short} == {None}


def test_a_bound_carried_to_fewer_values_is_the_same_effect():
    """Twenty values against twenty, each blown up to 10 copies (jittered by less than any gap,
    so every pair keeps its order): the same probability of superiority at 200 values. scipy's
    p at 200 carried to 20 by p_at_n is scipy's p at 20 (normal approximation, no ties, no
    continuity correction)."""
    rng = np.random.default_rng(3)
    x, y = rng.normal(size=20), rng.normal(size=20) + 0.8
    jitter = np.arange(10) * 1e-9
    big_x, big_y = (x[:, None] + jitter).ravel(), (y[:, None] + jitter).ravel()

    def p(a, b):
        return stats.mannwhitneyu(
            a, b, alternative="less", method="asymptotic", use_continuity=False
        ).pvalue

    assert p_at_n(p(big_x, big_y), 200, 20, 20) == pytest.approx(p(x, y), rel=1e-9)
    assert p_at_n(1e-23, 200, 200, 200) == pytest.approx(1e-23, rel=1e-9)
    assert p_at_n(1e-100, 200_000, 16_000, 16_000) > p_at_n(1e-100, 200_000, 80_000, 80_000)
    with pytest.raises(ValueError, match="p in \\(0, 1\\)"):
        p_at_n(0.0, 200, 20, 20)


def test_verdicts_against_the_bound_carried_to_this_n():
    carried = p_at_n(1e-100, 200_000, 16_000, 16_000)  # about 9e-10
    assert passing_p(1e-100, 0.0, carried) == carried
    assert verdict(1e-15, 1e-100, 0.0, carried) == "yes at this n"  # at least the effect
    assert verdict(1e-9, 1e-100, 0.0, carried) == "no"  # a smaller effect
    assert verdict(1e-101, 1e-100, 0.0, carried) == "yes"
    # 1e-23 over 200 values is out of reach with 20 (floor 3.4e-8): the direction, and the
    # carried bound (about 9e-4) does not tighten it
    carried = p_at_n(1e-23, 200, 20, 20)
    assert passing_p(1e-23, 3.4e-8, carried) == 0.05
    assert verdict(0.01, 1e-23, 3.4e-8, carried) == "yes at this n"
    assert verdict(0.06, 1e-23, 3.4e-8, carried) == "no"
    assert verdict(1e-10, 1e-23, 1e-67) == "no"  # the paper's own n: the bound as it is
    carried = p_at_n(0.05, 200, 20, 20)  # 0.3: 0.05 still asked
    assert passing_p(0.05, 3.4e-8, carried) == 0.05
    assert verdict(0.04, 0.05, 3.4e-8, carried) == "yes"
    assert verdict(0.1, 0.05, 3.4e-8, carried) == "no"
    carried = p_at_n(1e-100, 200_000, 800, 800)  # 0.09: at most 0.05
    assert passing_p(1e-100, 1e-260, carried) == 0.05


def test_paper_claims_carry_their_bound_to_the_study_and_central_claims_do_not():
    rows = paper_claim_rows(study(better=3.0), models=("NN",))
    amb = next(r for r in rows if r["claim"] == "M-NN-RMB < M-NN-AMB")
    assert amb["threshold_at_n"] == p_at_n(1e-23, 200, 4, 4)
    flat_ii = next(r for r in rows if r["table"] == "II" and r["claim"].startswith("every flat"))
    assert flat_ii["threshold_at_n"] == p_at_n(1e-100, 200_000, 4, 4)
    assert all(r["threshold_at_n"] is None for r in central_claim_rows(study(better=3.0), ("NN",)))


def test_the_paired_permutation_test_enumerates_the_sign_flips():
    from macob.evaluate.stats import paired_permutation

    lower, higher = np.array([1.0, 2.0, 3.0]), np.array([2.0, 4.0, 2.5])  # d = 1, 2, -0.5
    flips = [
        np.dot(s, [1.0, 2.0, -0.5])
        for s in [(a, b, c) for a in (1, -1) for b in (1, -1) for c in (1, -1)]
    ]
    test = paired_permutation(lower, higher)
    assert test.p == np.mean(np.array(flips) >= 2.5) == 2 / 8
    assert test.statistic == pytest.approx(2.5 / 3)
    assert paired_permutation(np.zeros(10), np.ones(10)).p == 1 / 1024  # the floor
    assert paired_permutation(np.ones(4), np.ones(4)).p == 1.0  # no difference
    with pytest.raises(ValueError, match="same size <= 20"):
        paired_permutation(np.zeros(3), np.zeros(4))
