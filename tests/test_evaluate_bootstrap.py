"""Cluster-bootstrap intervals over trials: the resampled medians are numpy's medians of the
pooled resampled trials."""

from __future__ import annotations

import numpy as np
import pytest

from macob.evaluate.bootstrap import DRAWS, median_interval, resampled_medians


@pytest.mark.parametrize("shape", [(7, 3), (1, 5), (4, 1), (10, 2), (5, 200)])
def test_each_draw_is_the_median_of_the_pooled_resampled_trials(shape):
    values = np.random.default_rng(1).integers(0, 6, size=shape).astype(float)  # with ties
    medians = resampled_medians(values, draws=300, seed=4)
    counts = np.random.default_rng(4).multinomial(
        shape[0], np.full(shape[0], 1 / shape[0]), size=300
    )
    expected = [np.median(np.repeat(values, c, axis=0)) for c in counts]
    assert np.array_equal(medians, expected)


def test_the_interval_is_the_percentile_interval_and_is_reproducible():
    values = np.random.default_rng(2).normal(size=(10, 2000)).astype(np.float32)
    low, high = median_interval(values)
    medians = resampled_medians(values)
    assert medians.shape == (DRAWS,)
    assert (low, high) == tuple(np.percentile(medians, [2.5, 97.5]))
    assert low < np.median(values) < high
    assert median_interval(values) == (low, high)


def test_trials_not_values_are_resampled():
    """Two trials, one all 0 and one all 1: the interval spans both, whatever the number of
    values per trial (pooled values resampled alone would pin the median near 0.5)."""
    values = np.array([[0.0] * 500, [1.0] * 500])
    low, high = median_interval(values)
    assert (low, high) == (0.0, 1.0)
    assert median_interval([[3.0, 4.0]]) == (3.5, 3.5)


def test_bad_shapes_are_refused():
    with pytest.raises(ValueError, match="\\(trials, k\\) values expected"):
        resampled_medians(np.zeros(5))
    with pytest.raises(ValueError, match="got shape \\(0, 3\\)"):
        resampled_medians(np.zeros((0, 3)))
