"""The claims a study tests: the smallest p at n, verdicts, the central claim's rows."""

from __future__ import annotations

from math import comb
from types import SimpleNamespace

import numpy as np
import pytest
from scipy import stats

from macob.conditions import Condition
from macob.evaluate import paper
from macob.evaluate.claims import (
    FULL_LENGTH_RESULTS,
    central_claim_rows,
    paper_claim_rows,
    passing_p,
    per_trial,
    summarise,
    verdict,
)
from macob.evaluate.paper import FLAT, MODULAR
from macob.evaluate.replica import replica_pass_shares
from macob.evaluate.stats import mann_whitney, p_at_n, smallest_p


@pytest.mark.parametrize("n1, n2", [(1, 1), (3, 4), (6, 6), (7, 5)])
def test_smallest_p_is_one_over_the_orderings_where_the_test_is_exact(n1, n2):
    assert smallest_p(n1, n2) == pytest.approx(1 / comb(n1 + n2, n1), rel=1e-12)


@pytest.mark.parametrize("n", [8, 20, 200])
def test_smallest_p_is_the_floor_of_real_samples(n):
    rng = np.random.default_rng(n)
    for _ in range(20):
        x, y = rng.normal(size=n), rng.normal(size=n) + rng.uniform(0, 5)
        assert stats.mannwhitneyu(x, y, alternative="less").pvalue >= smallest_p(n, n) * (
            1 - 1e-12)
    assert smallest_p(n, n) == pytest.approx(
        stats.mannwhitneyu(np.arange(n), np.arange(n) + n, alternative="less").pvalue)


def test_verdicts():
    assert verdict(1e-30, 1e-23, 1e-40) == "yes"
    assert verdict(1e-3, 1e-23, 1e-3) == "yes at this n"      # the bound is out of reach
    assert verdict(0.2, 1e-23, 1e-3) == "no"                   # out of reach, and no direction
    assert verdict(1e-3, 1e-5, 1e-8) == "no"                   # reachable and not reached
    assert verdict(0.049, 0.05, 1e-8) == "yes" and verdict(0.05, 0.05, 1e-8) == "no"


def result(arch: str, noise: float, cells, errors, iterations: int = 100_000):
    """A condition of 3 trials: cells (3 * 2,) and errors (3 * k,), in trial order."""
    condition = Condition(name=f"{arch}/{noise}", arch=arch, noise=noise, trials=3,
                          iterations=iterations)
    return SimpleNamespace(condition=condition, trials=[object()] * 3,
                           pooled_cells=lambda: np.asarray(cells, float),
                           pooled_errors=lambda model: np.asarray(errors, float))


def study(better: float, iterations: int = 100_000):
    """Modular conditions `better` times the non-modular ones (cells up, errors down)."""
    rng = np.random.default_rng(0)
    rows = []
    for noise in (0.0, 0.1):
        for arch in FLAT + MODULAR:
            gain = better if arch in MODULAR else 1.0
            rows.append(result(arch, noise, rng.uniform(10, 20, 6) * gain,
                               rng.uniform(0.1, 0.2, 60) / gain, iterations))
    return rows


def test_per_trial_values_are_a_trials_mean_cells_or_median_error():
    pooled = np.array([1.0, 3.0, 10.0, 20.0, 5.0, 5.0])          # 3 trials x 2 spaces
    assert per_trial(pooled, 3, None).tolist() == [2.0, 15.0, 5.0]
    errors = np.array([0.1, 0.5, 0.2, 0.9, 0.8, 0.3])            # 2 trials x 3 goals
    assert per_trial(errors, 2, "NN").tolist() == [0.2, 0.8]
    with pytest.raises(ValueError):
        per_trial(pooled, 4, None)                               # 6 values are not 4 trials


def test_rows_test_the_trials_as_units_too():
    conditions = study(better=3.0)
    rows = central_claim_rows(conditions, models=("NN",))
    row = next(r for r in rows if r["table"] == "I" and r["higher"] == "M-NN-AMB"
               and r["lower"] == "RmB" and r["noise"] == "No")
    by_name = {c.condition.arch: c for c in conditions if c.condition.noise == 0}
    lower = by_name["RmB"].pooled_cells().reshape(3, 2).mean(axis=1)
    higher = by_name["M-NN-AMB"].pooled_cells().reshape(3, 2).mean(axis=1)
    assert row["p_trials"] == pytest.approx(
        stats.mannwhitneyu(lower, higher, alternative="less").pvalue)
    assert (row["trials_lower"], row["trials_higher"]) == (3, 3)
    assert row["smallest_p_trials"] == pytest.approx(1 / comb(6, 3))   # 0.05: 3 trials
    pooled = next(r for r in rows if r["claim"].startswith("modular pooled"))
    assert (pooled["trials_lower"], pooled["trials_higher"]) == (9, 12)
    group = summarise(rows)[0]                  # the pooled claim: 1 pair, fully separated
    assert pooled["p_trials"] == pytest.approx(pooled["smallest_p_trials"])
    assert group.trials_p == "7.2e-05 (floor 7.2e-05)"    # normal approximation at 9 and 12


def test_a_claim_that_fails_in_a_short_study_points_to_the_full_length():
    short = summarise(central_claim_rows(study(better=1 / 3, iterations=10_000), ("NN",)))
    assert {g.at_this_length for g in short} == {
        f"{v} at 10,000 iterations (at 100,000: {FULL_LENGTH_RESULTS})"
        for v in ("no", "0 of 4 pairs")}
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
    assert (pooled["n_lower"], pooled["n_higher"]) == (18, 24)  # 3 x 6 against 4 x 6 cells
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
    assert len(amb) == 1 and amb[0]["smallest_p"] == pytest.approx(1 / comb(12, 6))
    flat = [r for r in rows if r["table"] == "I" and r["claim"].startswith("every flat")]
    assert len(flat) == 2 * 3 * 4 and all(r["verdict"] == "yes" for r in flat)
    table_ii = [r for r in rows if r["table"] == "II" and r["claim"].startswith("every flat")]
    # 60 against 60 errors cannot reach the paper's 1e-100: the direction is what reproduces
    assert table_ii and all(r["verdict"] == "yes at this n" for r in table_ii)


def test_the_exact_test_keeps_tied_small_samples_above_their_floor():
    tied, higher = [1.0, 1.0, 1.0, 1.0], [2.0, 3.0, 4.0, 5.0]     # F-NN-RGB's cells: all 1
    floor = smallest_p(4, 4, exact_up_to=70)
    assert floor == pytest.approx(1 / 70)
    assert mann_whitney(tied, higher).p < floor                    # the normal approximation
    assert mann_whitney(tied, higher, exact_up_to=70).p == pytest.approx(1 / 70)
    assert mann_whitney(tied, higher, exact_up_to=69).p == mann_whitney(tied, higher).p
    half = mann_whitney([1.0, 1.0, 3.0, 4.0], [1.0, 1.0, 3.0, 4.0], exact_up_to=70).p
    assert 0.5 < half < 0.75                                       # identical samples
    assert mann_whitney([1.0], [2.0], exact_up_to=70).p == pytest.approx(0.5)   # one trial


def test_too_few_values_are_untestable_not_a_failure():
    from macob.evaluate.claims import UNTESTABLE, verdict

    assert verdict(1 / 6, 0.05, 1 / 6) == UNTESTABLE       # 2 against 2, completely separated
    assert verdict(0.9, 0.05, 1 / 6) == UNTESTABLE         # the other way: still too few
    assert verdict(0.05, 0.05, 0.05) == UNTESTABLE         # 3 trials as units: floor 0.05
    assert verdict(0.014, 0.05, 0.014) == "yes"
    assert verdict(0.2, 0.05, 0.014) == "no"
    assert verdict(0.01, 1e-23, 7.8e-5) == "yes at this n"


def test_table_i_claims_at_the_paper_length_carry_the_exact_replica():
    """Each Table I row at 100,000 iterations says how often the paper's own distributions,
    drawn with its sample sizes, pass its pair, and its claim how often every pair passes at
    once; Table II (only medians in the paper) and shorter studies have none."""
    rows = paper_claim_rows(study(better=3.0), models=("NN",))
    flat = [r for r in rows if r["table"] == "I" and r["claim"].startswith("every flat")
            and r["noise"] == "Yes"]
    expected = replica_pass_shares(
        {a: paper.TABLE_I[(a, True)] for a in FLAT + MODULAR}, dict.fromkeys(FLAT + MODULAR, 6),
        [((r["lower"].split("/")[0],), (r["higher"].split("/")[0],), 0.05) for r in flat])
    assert tuple(r["replica_passes"] for r in flat) == expected.pairs
    assert {r["replica_every"] for r in flat} == {expected.every}
    assert 0 < expected.every < 1
    # 6 against 6 values cannot reach 1e-23: a replica passes on the direction, p < 0.05
    amb = next(r for r in rows if r["claim"] == "M-NN-RMB < M-NN-AMB")
    assert amb["replica_passes"] == replica_pass_shares(
        {a: paper.TABLE_I[(a, False)] for a in ("M-NN-RMB", "M-NN-AMB")},
        {"M-NN-RMB": 6, "M-NN-AMB": 6}, [(("M-NN-RMB",), ("M-NN-AMB",), 0.05)]).every
    assert all(r["replica_passes"] is None for r in rows if r["table"] == "II")
    pooled = next(r for r in central_claim_rows(study(better=3.0), ("NN",))
                  if r["claim"].startswith("modular pooled") and r["table"] == "I")
    assert pooled["replica_every"] == replica_pass_shares(
        {a: paper.TABLE_I[(a, False)] for a in FLAT + MODULAR},
        dict.fromkeys(FLAT + MODULAR, 6), [(FLAT, MODULAR, 0.01)]).every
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
        return stats.mannwhitneyu(a, b, alternative="less", method="asymptotic",
                                  use_continuity=False).pvalue

    assert p_at_n(p(big_x, big_y), 200, 20, 20) == pytest.approx(p(x, y), rel=1e-9)
    assert p_at_n(1e-23, 200, 200, 200) == pytest.approx(1e-23, rel=1e-9)
    assert p_at_n(1e-100, 200_000, 16_000, 16_000) > p_at_n(1e-100, 200_000, 80_000, 80_000)
    with pytest.raises(ValueError, match="p in \\(0, 1\\)"):
        p_at_n(0.0, 200, 20, 20)


def test_verdicts_against_the_bound_carried_to_this_n():
    carried = p_at_n(1e-100, 200_000, 16_000, 16_000)                 # about 9e-10
    assert passing_p(1e-100, 0.0, carried) == carried
    assert verdict(1e-15, 1e-100, 0.0, carried) == "yes at this n"      # at least the effect
    assert verdict(1e-9, 1e-100, 0.0, carried) == "no"                 # a smaller effect
    assert verdict(1e-101, 1e-100, 0.0, carried) == "yes"
    # 1e-23 over 200 values is out of reach with 20 (floor 3.4e-8): the direction, and the
    # carried bound (about 9e-4) does not tighten it
    carried = p_at_n(1e-23, 200, 20, 20)
    assert passing_p(1e-23, 3.4e-8, carried) == 0.05
    assert verdict(0.01, 1e-23, 3.4e-8, carried) == "yes at this n"
    assert verdict(0.06, 1e-23, 3.4e-8, carried) == "no"
    assert verdict(1e-10, 1e-23, 1e-67) == "no"        # the paper's own n: the bound as it is
    carried = p_at_n(0.05, 200, 20, 20)                               # 0.3: 0.05 still asked
    assert passing_p(0.05, 3.4e-8, carried) == 0.05
    assert verdict(0.04, 0.05, 3.4e-8, carried) == "yes"
    assert verdict(0.1, 0.05, 3.4e-8, carried) == "no"
    carried = p_at_n(1e-100, 200_000, 800, 800)                       # 0.09: at most 0.05
    assert passing_p(1e-100, 1e-260, carried) == 0.05


def test_paper_claims_carry_their_bound_to_the_study_and_central_claims_do_not():
    rows = paper_claim_rows(study(better=3.0), models=("NN",))
    amb = next(r for r in rows if r["claim"] == "M-NN-RMB < M-NN-AMB")
    assert amb["threshold_at_n"] == p_at_n(1e-23, 200, 6, 6)
    flat_ii = next(r for r in rows if r["table"] == "II" and r["claim"].startswith("every flat"))
    assert flat_ii["threshold_at_n"] == p_at_n(1e-100, 200_000, 60, 60)
    assert all(r["threshold_at_n"] is None for r in central_claim_rows(study(better=3.0),
                                                                       ("NN",)))
