"""The exact replica of the paper's Table I distributions (macob.evaluate.replica)."""

import math

import numpy as np
import pytest
from scipy import stats

from macob.evaluate import paper, replica
from macob.evaluate.replica import (
    PROBABILITIES,
    paper_quantile,
    replica_median,
    replica_pass_shares,
)


@pytest.mark.parametrize("five", sorted(paper.TABLE_I.values()))
def test_the_quantile_function_passes_through_the_five_numbers(five):
    np.testing.assert_allclose(paper_quantile(five, np.array(PROBABILITIES)), five, rtol=1e-12)


def test_a_repeated_number_is_a_point_mass():
    """F-NN-RGB: min = Q1 = 1, so a quarter of the values are exactly 1 cell."""
    five = paper.TABLE_I[("F-NN-RGB", False)]
    u = np.linspace(0.0, 0.25, 101)
    assert (paper_quantile(five, u) == 1.0).all()
    assert (paper_quantile(five, np.linspace(0.2501, 1.0, 101)) > 1.0).all()


def test_one_value_of_a_log_uniform_distribution():
    """Five numbers 1, 2, 4, 8, 16: log2(cells) is uniform on [0, 4]. One value (n = 1) lies
    within +-25% of the median 4, in [3, 5], with probability (log2 5 - log2 3) / 4."""
    found = replica_median((1, 2, 4, 8, 16), 1, 0.25)
    assert found.within == pytest.approx((math.log2(5) - math.log2(3)) / 4, abs=0.01)
    assert found.low == pytest.approx(2**0.2, rel=0.02)
    assert found.high == pytest.approx(2**3.8, rel=0.02)


def test_more_values_narrow_the_median():
    five = paper.TABLE_I[("M-NN-AMB", False)]
    few, many = replica_median(five, 6, 0.25), replica_median(five, 200, 0.25)
    assert few.within < many.within
    assert few.low < many.low < five[2] < many.high < few.high
    assert replica_median(five, 6, 0.25) == few  # a fixed seed: the same answer


def test_a_point_distribution():
    found = replica_median((7, 7, 7, 7, 7), 4, 1e-12)
    assert found.within == 1.0
    assert found.low == pytest.approx(7.0, rel=1e-12)
    assert found.high == pytest.approx(7.0, rel=1e-12)


@pytest.mark.parametrize("five", [(1, 2, 3, 4), (0, 1, 2, 3, 4), (1, 3, 2, 4, 5)])
def test_bad_numbers_are_refused(five):
    with pytest.raises(ValueError, match="five increasing numbers >= 1"):
        paper_quantile(five, np.array([0.5]))


@pytest.mark.parametrize("n", [0, 2.5])
def test_bad_n_is_refused(n):
    with pytest.raises(ValueError, match="n must be a positive integer"):
        replica_median((1, 2, 3, 4, 5), n, 0.25)


def brute_force_passes(fives, sizes, pairs, draws):
    """replica_pass_shares the slow way: the same draws, one scipy test per replica study."""
    rng = np.random.default_rng(replica.SEED)
    cells = {
        name: np.floor(paper_quantile(fives[name], rng.random((draws, sizes[name]))))
        for name in sorted(fives)
    }
    passed = np.zeros((len(pairs), draws), dtype=bool)
    for i, (lower, higher, threshold) in enumerate(pairs):
        for d in range(draws):
            x = np.concatenate([cells[name][d] for name in lower])
            y = np.concatenate([cells[name][d] for name in higher])
            passed[i, d] = (
                stats.mannwhitneyu(x, y, alternative="less", method="asymptotic").pvalue < threshold
            )
    return passed.mean(axis=1), passed.all(axis=0).mean()


def test_pass_shares_equal_one_test_per_replica_study(monkeypatch):
    monkeypatch.setattr(replica, "PASS_DRAWS", 300)
    fives = {
        arch: paper.TABLE_I[(arch, True)]
        for arch in ("F-LWLR-RGB", "M-NN-RMB", "M-NN-AMB", "F-NN-RGB")
    }
    sizes = {"F-LWLR-RGB": 20, "M-NN-RMB": 20, "M-NN-AMB": 14, "F-NN-RGB": 6}
    pairs = [
        (("F-LWLR-RGB",), ("M-NN-RMB",), 0.05),
        (("F-LWLR-RGB",), ("M-NN-AMB",), 0.05),
        (("F-NN-RGB", "F-LWLR-RGB"), ("M-NN-RMB", "M-NN-AMB"), 0.01),
    ]
    found = replica_pass_shares(fives, sizes, pairs)
    shares, every = brute_force_passes(fives, sizes, pairs, 300)
    assert found.pairs == tuple(shares) and found.every == every
    assert 0 < every < min(found.pairs) < 1  # two uncertain pairs fail in different studies
    assert replica_pass_shares(fives, sizes, pairs) == found  # a fixed seed: the same answer


def test_the_paper_passes_its_claims_with_its_own_numbers_of_values():
    """With 200 values per condition, as the paper, its own distributions pass every
    flat-below-modular comparison with noise; with 20 (10 trials), its weakest pair,
    F-LWLR-RGB (median 387) below M-NN-AMB (517, a wide distribution), often fails."""
    fives = {arch: paper.TABLE_I[(arch, True)] for arch in ("F-LWLR-RGB", "M-NN-AMB")}
    pair = [(("F-LWLR-RGB",), ("M-NN-AMB",), 0.05)]
    assert replica_pass_shares(fives, dict.fromkeys(fives, 200), pair).every == 1.0
    assert 0.5 < replica_pass_shares(fives, dict.fromkeys(fives, 20), pair).every < 0.85


def test_identical_distributions_pass_at_about_the_threshold():
    five = paper.TABLE_I[("M-NN-RMB", False)]
    found = replica_pass_shares(
        {"a": five, "b": five}, {"a": 40, "b": 40}, [(("a",), ("b",), 0.05)]
    )
    assert found.every == pytest.approx(0.05, abs=0.015)


def test_bad_sizes_and_no_pairs_are_refused():
    with pytest.raises(ValueError, match="the size of a must be a positive integer"):
        replica_pass_shares({"a": (1, 2, 3, 4, 5)}, {"a": 0}, [(("a",), ("a",), 0.05)])
    with pytest.raises(ValueError, match="no pairs"):
        replica_pass_shares({"a": (1, 2, 3, 4, 5)}, {"a": 3}, [])
