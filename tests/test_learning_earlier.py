"""nearest_earlier: the nearest earlier point of every point, equal to brute force; the interest
model's batch of updates equal to one update at a time."""

import numpy as np
import pytest

import macob.learning.knn.earlier as earlier
from macob.learning.interest import InterestModel
from macob.learning.knn.earlier import nearest_earlier, nearest_earlier_brute
from macob.learning.knn.index import GrowingIndex


@pytest.fixture
def small_blocks(monkeypatch):
    """Blocks and tiles of a few points, so that small inputs cross every boundary."""
    monkeypatch.setattr(earlier, "QUERY_BLOCK", 7)
    monkeypatch.setattr(earlier, "POINT_TILE", 11)


@pytest.mark.parametrize(
    "n, dim, start",
    [(1, 3, 0), (2, 3, 0), (2, 3, 1), (90, 2, 0), (120, 93, 0), (150, 93, 60), (80, 6, 79)],
)
def test_equals_brute_force(n, dim, start, small_blocks):
    points = np.random.default_rng(n + dim).uniform(-1.5, 1.5, (n, dim))
    found = nearest_earlier(points, start)
    np.testing.assert_array_equal(found, nearest_earlier_brute(points, start))
    assert found.dtype == np.int64 and found.shape == (n - start,)


def test_default_blocks_equal_brute_force():
    points = np.random.default_rng(0).uniform(-1, 1, (700, 20))
    np.testing.assert_array_equal(nearest_earlier(points), nearest_earlier_brute(points))


def test_ties_and_duplicates_go_to_the_earliest(small_blocks):
    """A coarse grid: many equal distances and exact copies."""
    points = np.random.default_rng(1).integers(0, 3, (200, 4)).astype(float)
    found = nearest_earlier(points)
    np.testing.assert_array_equal(found, nearest_earlier_brute(points))
    first_copy = {}
    for i, row in enumerate(map(tuple, points)):
        if row in first_copy:
            assert found[i] == first_copy[row]
        first_copy.setdefault(row, i)


def test_near_ties_far_from_the_origin(small_blocks):
    """Points offset by 1e3 with neighbours 1e-6 apart: the float32 product cannot tell them
    apart, the bound keeps both, the fixed formula decides."""
    rng = np.random.default_rng(2)
    base = 1e3 + rng.uniform(0, 1, (60, 5))
    points = np.concatenate([base, base + rng.normal(0, 1e-6, base.shape)])
    rng.shuffle(points)
    np.testing.assert_array_equal(nearest_earlier(points), nearest_earlier_brute(points))


def test_equals_the_growing_index():
    """What the interest model asked per update: the index's k = 1 answer over the goals before."""
    points = np.random.default_rng(3).uniform(-1, 1, (400, 93))
    index = GrowingIndex(93)
    expected = [-1]
    for i in range(1, len(points)):
        index.add(points[i - 1])
        expected.append(int(index.query(points[i], 1)[1][0]))
    np.testing.assert_array_equal(nearest_earlier(points), expected)


@pytest.mark.parametrize("form", ["code", "paper"])
@pytest.mark.parametrize("dim", [6, 93])
def test_update_many_equals_update(form, dim):
    rng = np.random.default_rng(dim)
    low, high = -np.ones(dim), np.ones(dim)
    goals = rng.uniform(-1, 1, (900, dim))
    outcomes = np.clip(goals + rng.normal(0, 0.3, goals.shape), -1, 1)
    outcomes[::5] = 0.0  # an outcome that repeats
    one = InterestModel(low, high, form=form)
    each = np.array([one.update(g, s) for g, s in zip(goals, outcomes, strict=True)])
    batch = InterestModel(low, high, form=form)
    mixed = np.concatenate(
        [
            batch.update_many(goals[:300], outcomes[:300]),
            [batch.update(goals[300], outcomes[300])],
            batch.update_many(goals[301:], outcomes[301:]),
        ]
    )
    np.testing.assert_array_equal(mixed, each)
    assert batch.progress == one.progress and each[-1] > 0
