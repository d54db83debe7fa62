"""The exact replica of the paper's Table I distributions (macob.evaluate.replica)."""

import math

import numpy as np
import pytest

from macob.evaluate import paper
from macob.evaluate.replica import PROBABILITIES, paper_quantile, replica_median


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
    assert found.low == pytest.approx(2 ** 0.2, rel=0.02)
    assert found.high == pytest.approx(2 ** 3.8, rel=0.02)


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
