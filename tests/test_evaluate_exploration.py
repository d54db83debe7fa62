import numpy as np
import pytest

from macob import exploration_cells, exploration_curve
from macob.evaluate.exploration import cell_codes


def test_bins_follow_the_original_grid():
    # [-2, 2] with 10 bins of 0.4: -1.5 -> bin 1, 1.5 -> bin 8, the rest pose of magnetic1 in
    # bins 4 (x) and 7 (y).
    codes = cell_codes(np.array([[-1.5], [1.5], [-0.3], [1.1], [-2.5], [2.5]]))
    assert codes.tolist() == [1, 8, 4, 7, 0, 9]


def test_an_object_that_never_moves_scores_one():
    rest = np.tile([-0.3] * 3 + [1.1] * 3, (1000, 1))
    assert exploration_cells(rest) == 1
    assert exploration_cells(np.empty((0, 6))) == 0


def test_counts_distinct_cells_and_curve():
    rng = np.random.default_rng(0)
    points = rng.uniform(-1.5, 1.5, (5000, 6))
    index = np.clip(((points + 2.0) / 0.4).astype(int), 0, 9)
    expected = len({tuple(row) for row in index})
    assert exploration_cells(points) == expected
    curve = exploration_curve(points)
    assert curve[-1] == expected and curve[0] == 1
    assert (np.diff(curve) >= 0).all() and (np.diff(curve) <= 1).all()
    assert exploration_cells(points[:100]) == curve[99]


def test_paper_grid_option():
    points = np.array([[-1.5, -1.5], [1.49, 1.49], [0.0, 0.0]])
    assert cell_codes(points, low=-1.5, high=1.5).tolist() == [0, 99, 55]


def test_bad_points():
    with pytest.raises(ValueError, match=r"shape \(n, d\)"):
        exploration_cells(np.zeros(5))
