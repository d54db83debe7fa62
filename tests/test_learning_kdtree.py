"""The compiled k-d tree with insertion (`macob.learning.knn.kdtree`) and the "tree" backend of
`GrowingIndex`, against brute force: the definition (`BruteIndex`, and a lexicographic sort of
the fixed-formula distances) is the oracle."""

from __future__ import annotations

import pickle
from pathlib import Path

import numpy as np
import pytest

from macob.learning.knn import BruteIndex, GrowingIndex
from macob.learning.knn.kdtree import LEAF, KdTree, box_bound, depth_limit
from macob.learning.knn.nearest import distances_between, fixed_distance

DATA = Path(__file__).parent / "data"


def brute_uniques(points: np.ndarray, q: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
    """The k nearest rows of points (n, dim) of each query q (r, dim), by (distance, row)."""
    d = distances_between(points, 0, len(points), q)
    order = np.lexsort((np.broadcast_to(np.arange(len(points)), d.shape), d))[:, :k]
    return np.take_along_axis(d, order, axis=1), order


def assert_tree_exact(tree: KdTree, points: np.ndarray, q: np.ndarray, k: int) -> None:
    d, u = tree.knn(points, q, k)
    ref_d, ref_u = brute_uniques(points[: tree.size], q, k)
    np.testing.assert_array_equal(u, ref_u)
    np.testing.assert_array_equal(d, ref_d)


def assert_same(engine: GrowingIndex, reference: BruteIndex, q: np.ndarray, ks: list[int]) -> None:
    for k in ks:
        dist, idx = engine.query(q, k)
        ref_dist, ref_idx = reference.query(q, k)
        np.testing.assert_array_equal(idx, ref_idx)
        np.testing.assert_array_equal(dist, ref_dist)


@pytest.mark.parametrize("dim", [1, 2, 3, 6, 12, 32])
def test_tree_equals_brute_force_while_it_grows(dim):
    rng = np.random.default_rng(dim)
    points = np.unique(
        rng.normal(size=(2500, dim)) * rng.choice([1e-6, 1.0, 1e4], 2500)[:, None], axis=0
    )
    points = points[rng.permutation(len(points))]
    tree = KdTree(dim)
    for hi in [1, 2, 3, 15, 16, 17, 40, 200, 201, 1000, len(points)]:
        tree.extend(points, hi)
        q = np.vstack([rng.normal(size=(6, dim)), points[rng.integers(0, hi, 3)]])
        for k in sorted({1, min(hi, 5), min(hi, 33), hi}):
            assert_tree_exact(tree, points, q, k)
    assert tree.depth <= depth_limit(tree.size)
    assert tree.fill[: tree.n_nodes][tree.child[: tree.n_nodes, 0] < 0].max() < LEAF


@pytest.mark.parametrize("dim", [1, 2, 4, 9])
def test_ties_on_a_grid_go_to_the_lowest_unique(dim):
    rng = np.random.default_rng(40 + dim)
    side = 6 if dim <= 4 else 3
    grid = np.stack(np.meshgrid(*[np.arange(side)] * dim), axis=-1).reshape(-1, dim) * 0.5
    points = np.ascontiguousarray(grid[rng.permutation(len(grid))], dtype=float)
    tree = KdTree(dim)
    tree.extend(points, len(points))
    # grid points and cell centres: many points at exactly equal distances
    q = np.vstack([points[:10], points[:10] + 0.25, np.full((1, dim), 0.25)])
    for k in (1, 2, 2 * dim + 1, 50):
        assert_tree_exact(tree, points, q, min(k, len(points)))


def test_a_sorted_stream_is_rebuilt_and_stays_exact():
    rng = np.random.default_rng(7)
    points = np.zeros((3000, 2))
    points[:, 0] = np.arange(3000.0)  # every new point beyond the last: the tree degenerates
    points[:, 1] = rng.uniform(0, 1e-3, 3000)
    tree = KdTree(2)
    for hi in range(100, 3001, 100):
        tree.extend(points, hi)
        assert_tree_exact(tree, points, rng.uniform(0, hi, (4, 2)), 3)
    assert tree.rebuilt_at >= 1500  # rebuilt at most once per doubling of the size, the last
    tree.rebuild(points)  # time at least at half the final size; a shuffled order is shallow
    assert tree.depth <= depth_limit(3000)
    assert_tree_exact(tree, points, rng.uniform(0, 3000, (4, 2)), 3)


def test_box_bound_never_exceeds_the_fixed_formula():
    rng = np.random.default_rng(8)
    for dim in (1, 2, 5, 12, 32):
        for _ in range(200):
            scale = 10.0 ** rng.integers(-8, 8)
            p = rng.normal(size=(5, dim)) * scale
            lo, hi = p.min(axis=0), p.max(axis=0)
            q = rng.normal(size=dim) * scale * rng.choice([0.1, 1.0, 3.0])
            bound = box_bound(lo, hi, q)
            assert bound == box_bound.py_func(lo, hi, q)
            assert all(bound <= fixed_distance(row, q) for row in p)
            assert box_bound(lo, hi, p[0]) == 0.0


@pytest.mark.parametrize("dim", [1, 3, 6, 12, 32])
def test_index_from_empty_to_thousands_with_copies(dim):
    """Queried between insertions, with exact copies (one unique supplies several answers) and
    k above the count."""
    rng = np.random.default_rng(60 + dim)
    points = np.where(rng.random((4000, 1)) < 0.3, 0.5, rng.integers(-2, 3, (4000, dim)) * 0.25)
    points[::5] = rng.uniform(-1, 1, (800, dim))
    engine, reference = GrowingIndex(dim), BruteIndex(dim)
    assert engine.backend == ("tree" if dim <= 9 else "scipy")
    for part in np.split(points, [1, 2, 9, 10, 300, 301, 2000]):
        engine.add_many(part)
        reference.add_many(part)
        q = np.vstack([rng.uniform(-1.2, 1.2, (5, dim)), np.full((1, dim), 0.5), part[:2]])
        big = [len(reference) + 5] if len(reference) <= 301 else [150]  # k above the count
        assert_same(engine, reference, q, [1, 2, 7, 40, *big])
    assert engine.n_unique < len(engine)


def test_pickling_mid_growth_then_growing_both():
    rng = np.random.default_rng(9)
    dim = 6
    points = np.vstack([rng.normal(size=(1500, dim)), np.zeros((300, dim))])[rng.permutation(1800)]
    index, reference = GrowingIndex(dim), BruteIndex(dim)
    index.add(points[:900])
    reference.add_many(points[:900])
    clone = pickle.loads(pickle.dumps(index))
    assert clone._tree is None  # rebuilt on first use
    q = rng.normal(size=(8, dim))
    assert_same(clone, reference, q, [1, 5, 33])
    for p in points[900:]:
        index.add(p)
        clone.add(p)
        reference.add(p)
    assert_same(clone, reference, q, [1, 5, 33, 400])
    assert_same(index, reference, q, [1, 5, 33, 400])
    assert clone.nbytes() > 0 and clone._tree is not None and clone._tree.size == clone.n_unique


def test_an_index_pickled_by_main_5ea817f_loads_and_answers_exactly():
    """tests/data/index_main_5ea817f.pkl: a GrowingIndex of main 5ea817f (backend "scipy", a big
    and a mid tree and a buffer; 400 points of 4 coordinates with exact copies, added one by
    one: rng 2026, integers -3..3 times 0.25, every third row uniform in [-1, 1))."""
    with open(DATA / "index_main_5ea817f.pkl", "rb") as f:
        index = pickle.load(f)
    rng = np.random.default_rng(2026)
    points = rng.integers(-3, 4, (400, 4)) * 0.25
    points[::3] = rng.uniform(-1, 1, (len(points[::3]), 4))
    assert index.backend == "tree" and index._tree is None and index._trees is None
    reference = BruteIndex(4)
    reference.add_many(points)
    np.testing.assert_array_equal(index.points(np.arange(400)), points)
    q = np.vstack([rng.uniform(-1, 1, (6, 4)), points[:3]])
    assert_same(index, reference, q, [1, 4, 30, 400])
    more = rng.uniform(-1, 1, (50, 4))
    index.add_many(more)
    reference.add_many(more)
    assert_same(index, reference, q, [1, 4, 30])
    nb = index.neighbourhood(q[0], 32)
    dist, idx, ok = nb.query(q[:1] + 1e-9, 5)
    ref_dist, ref_idx = reference.query(q[:1] + 1e-9, 5)
    assert ok.all()
    np.testing.assert_array_equal(idx, ref_idx)
    np.testing.assert_array_equal(dist, ref_dist)


def test_neighbourhood_members_are_the_nearest_and_bound_is_true():
    rng = np.random.default_rng(11)
    dim = 12
    points = rng.normal(size=(3000, dim))
    index = GrowingIndex(dim)
    index.add(points)
    for size in (1, 10, 32, 3000):
        c = rng.normal(size=dim)
        nb = index.neighbourhood(c, size)
        d = distances_between(points, 0, 3000, c[None])[0]
        outside = np.setdiff1d(np.arange(3000), nb.members)
        assert len(nb.members) == min(size, 3000)  # no ties: the size nearest
        assert (d[outside] >= nb.bound).all() and (d[nb.members] < nb.bound).all()
