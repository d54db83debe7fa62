"""The k-NN package: the engine (`GrowingIndex`) equals the brute-force reference (`BruteIndex`)
through the `KnnIndex` protocol, the reference equals the definition, and a `Neighbourhood`
works from a read-only `IndexSnapshot`."""

import numpy as np
import pytest

from macob.learning.knn import (
    BruteIndex,
    GrowingIndex,
    IndexSnapshot,
    KnnIndex,
    Neighbourhood,
    distances_to,
)

BACKENDS = ("auto", "tree", "scipy", "sklearn", "brute", "scan")


def grow_both(engine: KnnIndex, reference: KnnIndex, batches) -> None:
    """Add every batch (n, dim) to both: one point at a time for a batch of one, else at once."""
    for batch in batches:
        for index in (engine, reference):
            if len(batch) == 1:
                index.add(batch[0])
            else:
                index.add_many(batch)


def assert_same_answers(engine: KnnIndex, reference: KnnIndex, queries, ks) -> None:
    """Bit-identical answers to the queries (q, dim), as a batch and one by one, and the same
    stored points."""
    assert len(engine) == len(reference)
    every = np.arange(len(reference))
    np.testing.assert_array_equal(engine.points(every), reference.points(every))
    for k in ks:
        dist, idx = engine.query(queries, k)
        ref_dist, ref_idx = reference.query(queries, k)
        assert dist.shape == idx.shape == ref_idx.shape == (len(queries), min(k, len(reference)))
        assert dist.dtype == np.float64 and idx.dtype == np.int64
        np.testing.assert_array_equal(idx, ref_idx)
        np.testing.assert_array_equal(dist, ref_dist)
        one_dist, one_idx = engine.query(queries[-1], k)
        np.testing.assert_array_equal(one_idx, ref_idx[-1])
        np.testing.assert_array_equal(one_dist, ref_dist[-1])


def tied_points(rng, n, dim):
    """A third copies of a few points, a third on a coarse grid (many equal distances), a third
    continuous: duplicates, ties and ordinary points mixed."""
    few = rng.uniform(-1, 1, (3, dim))
    parts = [
        few[rng.integers(0, 3, n // 3)],
        rng.integers(-2, 3, (n // 3, dim)) * 0.5,
        rng.normal(size=(n - 2 * (n // 3), dim)),
    ]
    return np.vstack(parts)[rng.permutation(n)]


def tied_queries(rng, points, dim):
    """Grid points (equal distances to many stored ones), stored points, random points."""
    return np.vstack(
        [
            rng.integers(-2, 3, (6, dim)) * 0.5 + 0.25 * rng.integers(0, 2, (6, dim)),
            points[rng.integers(0, len(points), 4)],
            rng.normal(size=(6, dim)),
        ]
    )


def test_both_indexes_implement_the_protocol():
    assert isinstance(GrowingIndex(3), KnnIndex)
    assert isinstance(BruteIndex(3), KnnIndex)


def test_the_reference_is_the_definition():
    """Hand-computed: distances from (0, 0) to the points, equal ones in insertion order."""
    reference = BruteIndex(2)
    reference.add(np.array([3.0, 4.0]))
    reference.add_many(np.array([[0.0, 1.0], [1.0, 0.0], [-3.0, -4.0], [0.0, 1.0]]))
    dist, idx = reference.query(np.zeros(2), 4)
    np.testing.assert_array_equal(idx, [1, 2, 4, 0])
    np.testing.assert_array_equal(dist, [1.0, 1.0, 1.0, 5.0])
    dist, idx = reference.query(np.array([[3.0, 4.0], [0.0, 0.0]]), 10)  # k above the count
    np.testing.assert_array_equal(idx, [[0, 1, 4, 2, 3], [1, 2, 4, 0, 3]])
    np.testing.assert_array_equal(dist[0], [0.0, np.sqrt(18.0), np.sqrt(18.0), np.sqrt(20.0), 10.0])
    np.testing.assert_array_equal(reference.points([3, 0]), [[-3.0, -4.0], [3.0, 4.0]])
    assert BruteIndex(2).query(np.zeros((3, 2)), 2)[1].shape == (3, 0)


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("dim", [1, 3, 12, 40])
def test_engine_equals_reference_on_random_data(dim, backend):
    rng = np.random.default_rng(100 + dim)
    points = rng.uniform(-1, 1, (700, dim))
    engine, reference = GrowingIndex(dim, buffer_size=16, backend=backend), BruteIndex(dim)
    grow_both(engine, reference, np.split(points, [1, 2, 40, 41, 300]))
    queries = np.vstack([rng.uniform(-1.2, 1.2, (12, dim)), points[rng.integers(0, 700, 4)]])
    assert_same_answers(engine, reference, queries, [1, 2, 9, 60])


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("dim", [2, 6, 93])
def test_engine_equals_reference_with_duplicates_and_ties(dim, backend):
    rng = np.random.default_rng(200 + dim)
    points = tied_points(rng, 900, dim)
    engine, reference = GrowingIndex(dim, buffer_size=8, backend=backend), BruteIndex(dim)
    grow_both(engine, reference, np.split(points, [1, 5, 6, 200, 201, 202, 600]))
    assert engine.n_unique < 700
    assert_same_answers(engine, reference, tied_queries(rng, points, dim), [1, 3, 17, 400])


@pytest.mark.parametrize("backend", ["auto", "scipy", "brute", "scan"])
def test_engine_equals_reference_at_every_growth_step(backend):
    """Queried after every insertion while the trees (or the scan's copy) are rebuilt."""
    rng = np.random.default_rng(300)
    dim = 4
    points = tied_points(rng, 240, dim)
    engine, reference = GrowingIndex(dim, buffer_size=4, backend=backend), BruteIndex(dim)
    for i, batch in enumerate(np.split(points, np.arange(1, 240))):
        grow_both(engine, reference, [batch])
        ks = [1, 5, 300] if i % 20 == 0 else [1, 5]  # k up to above the count
        assert_same_answers(engine, reference, tied_queries(rng, points[: i + 1], dim)[::4], ks)


def test_an_empty_engine_answers_as_the_reference():
    engine, reference = GrowingIndex(5), BruteIndex(5)
    q = np.zeros((2, 5))
    for k in (1, 4):
        for a, b in zip(engine.query(q, k), reference.query(q, k), strict=True):
            assert a.shape == b.shape == (2, 0)


def test_add_many_takes_batches_only():
    engine = GrowingIndex(3)
    with pytest.raises(ValueError, match=r"add_many: points must have shape \(n, 3\)"):
        engine.add_many(np.zeros(3))
    engine.add_many(np.zeros((0, 3)))
    assert len(engine) == 0


def test_snapshot_is_a_read_only_view_of_the_stored_points():
    engine = GrowingIndex(2)
    engine.add_many(np.array([[1.0, 0.0], [0.0, 1.0], [1.0, 0.0], [-0.0, 1.0], [1.0, 0.0]]))
    snap = engine.snapshot()
    assert isinstance(snap, IndexSnapshot)
    assert snap.size == 5 and snap.n_unique == 2 and snap.max_count == 3
    np.testing.assert_array_equal(snap.points, [[1.0, 0.0], [0.0, 1.0]])
    np.testing.assert_array_equal(snap.first, [0, 1])
    np.testing.assert_array_equal(snap.count, [3, 2])
    np.testing.assert_array_equal(snap.nxt, [2, 3, 4, -1, -1])  # each insertion's next copy
    for array in (snap.points, snap.first, snap.count, snap.nxt):
        with pytest.raises(ValueError, match="read-only"):
            array[0] = 7
    with pytest.raises(AttributeError):
        snap.size = 6


def test_neighbourhood_answers_from_its_snapshot_and_refuses_after_growth():
    rng = np.random.default_rng(400)
    dim = 3
    points = tied_points(rng, 600, dim)
    engine, reference = GrowingIndex(dim, buffer_size=16), BruteIndex(dim)
    grow_both(engine, reference, [points])
    centre = points[7]
    nb = engine.neighbourhood(centre, 40)
    assert isinstance(nb, Neighbourhood) and nb.snapshot.size == 600
    ys = centre + rng.normal(0, 1e-3, (30, dim))
    for k in (1, 8):
        d, i, ok = nb.query(ys, k)
        ref_d, ref_i = reference.query(ys, k)
        assert ok.sum() > 20
        np.testing.assert_array_equal(d[ok], ref_d[ok])
        np.testing.assert_array_equal(i[ok], ref_i[ok])
    distinct = GrowingIndex(dim)
    distinct.add_many(points[np.unique(points, axis=0, return_index=True)[1]])
    found = distinct.neighbourhood(points[3], 40).nearest(points[3] + 1e-9, 5)
    assert found is not None
    d, i, gap = found
    others = np.delete(
        distances_to(distinct.points(np.arange(len(distinct))) - points[3] - 1e-9), i
    )
    assert d[-1] < gap <= others.min()
    engine.add(np.zeros(dim))
    with pytest.raises(RuntimeError, match="changed"):
        nb.query(ys, 1)
    with pytest.raises(RuntimeError, match="changed"):
        nb.nearest(ys[0], 1)
