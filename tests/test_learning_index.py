"""GrowingIndex: exact k-NN equal to the brute-force reference, deterministic, history-independent;
its kernels equal their plain bodies."""

import pickle

import numpy as np
import pytest

from macob.learning.knn import BruteIndex, GrowingIndex
from macob.learning.knn.distance import distances_coord_major, distances_to
from macob.learning.knn.nearest import distances_between, distances_of, fixed_distance, nearest_of
from macob.learning.knn.rows import add_rows, rehash, table_size
from macob.learning.knn.scan import VaryingScan, sq_distances32


def assert_brute(index, points, queries, ks):
    """`index` answers the queries as the brute-force reference holding `points` (n, dim)."""
    reference = BruteIndex(index.dim)
    reference.add_many(points)
    for k in ks:
        dist, idx = index.query(queries, k)
        kk = min(k, len(points))
        assert dist.shape == idx.shape == (len(queries), kk)
        assert dist.dtype == np.float64 and idx.dtype == np.int64
        ref_dist, ref_idx = reference.query(queries, k)
        np.testing.assert_array_equal(idx, ref_idx)
        np.testing.assert_array_equal(dist, ref_dist)
        d1, i1 = index.query(queries[0], k)  # a single query gives the batch's first row
        np.testing.assert_array_equal(d1, dist[0])
        np.testing.assert_array_equal(i1, idx[0])


def duplicate_heavy(rng, n, dim):
    """Half copies of one 'object at rest' point, a quarter from a coarse grid (many equal
    distances), a quarter continuous."""
    rest = np.full(dim, 0.3)
    grid = rng.integers(-2, 3, (n // 4, dim)) * 0.5
    cont = rng.normal(size=(n - n // 2 - n // 4, dim))
    pts = np.vstack([np.repeat(rest[None], n // 2, axis=0), grid, cont])
    return pts[rng.permutation(n)]


@pytest.mark.parametrize(
    "dim, backend",
    [(1, "auto"), (2, "auto"), (6, "auto"), (6, "scipy"), (12, "auto"), (6, "brute"), (40, "auto")],
)
def test_random_data_equals_brute_force(dim, backend):
    rng = np.random.default_rng(dim)
    pts = rng.uniform(-1, 1, (3000, dim))
    index = GrowingIndex(dim, buffer_size=64, backend=backend)
    index.add(pts[:1000])
    for p in pts[1000:]:
        index.add(p)
    queries = np.vstack([rng.uniform(-1.2, 1.2, (15, dim)), pts[rng.integers(0, 3000, 5)]])
    assert_brute(index, pts, queries, [1, 2, 10, 40])
    assert len(index) == 3000 and index.n_unique == 3000


@pytest.mark.parametrize(
    "dim, backend", [(2, "auto"), (6, "auto"), (6, "scipy"), (6, "brute"), (6, "sklearn")]
)
def test_duplicate_heavy_data_equals_brute_force(dim, backend):
    rng = np.random.default_rng(10 + dim)
    pts = duplicate_heavy(rng, 2000, dim)
    index = GrowingIndex(dim, buffer_size=32, backend=backend)
    for p in pts:
        index.add(p)
    assert index.n_unique < 1000
    queries = np.vstack(
        [
            np.full((1, dim), 0.3),
            rng.integers(-2, 3, (10, dim)) * 0.5,
            rng.uniform(-1, 1, (10, dim)),
            np.full((1, dim), 0.3 + 1e-9),
        ]
    )
    assert_brute(index, pts, queries, [1, 3, 10, 60, 1500])
    # the 1000 copies of the rest point come out in insertion order
    _, idx = index.query(np.full(dim, 0.3), 1000)
    np.testing.assert_array_equal(idx, np.flatnonzero((pts == 0.3).all(axis=1)))


def test_every_insertion_across_rebuilds():
    rng = np.random.default_rng(3)
    dim = 3
    pts = duplicate_heavy(rng, 1200, dim)
    pts[::7] = rng.uniform(-1, 1, (len(pts[::7]), dim))
    index = GrowingIndex(dim, buffer_size=8, backend="scipy")  # a rebuild every few uniques
    rebuilds = set()
    for i, p in enumerate(pts):
        index.add(p)
        rebuilds.add((index._trees.a, index._trees.b))
        q = np.vstack([rng.uniform(-1, 1, (2, dim)), rng.integers(-2, 3, (1, dim)) * 0.5])
        assert_brute(index, pts[: i + 1], q, [1, 4] if i % 10 else [1, 4, 25])
    assert len(rebuilds) > 20  # the big and the mid tree were rebuilt many times


def test_insertion_history_does_not_matter():
    rng = np.random.default_rng(4)
    dim = 6
    pts = duplicate_heavy(rng, 1500, dim)
    one_by_one = GrowingIndex(dim, buffer_size=16)
    for p in pts:
        one_by_one.add(p)
    batch = GrowingIndex(dim, buffer_size=16)
    batch.add(pts)
    chunks = GrowingIndex(dim)
    for part in np.array_split(pts, [3, 10, 100, 101, 700]):
        chunks.add(part)
    backends = [GrowingIndex(dim, backend=b) for b in ("tree", "scipy", "sklearn", "brute")]
    for index in backends:
        index.add(pts)
    queries = np.vstack([rng.normal(size=(40, dim)), pts[:5]])
    for k in (1, 10, 100):
        ref = one_by_one.query(queries, k)
        for index in (batch, chunks, *backends):
            out = index.query(queries, k)
            np.testing.assert_array_equal(out[0], ref[0])
            np.testing.assert_array_equal(out[1], ref[1])


def test_fixed_distance_formula_does_not_depend_on_the_batch():
    rng = np.random.default_rng(20)
    for dim in (1, 2, 7, 8, 12, 93):
        for shape in [(1,), (2,), (1, 1), (1, 5), (7, 1), (3, 4), (13, 30)]:
            diff = rng.normal(size=shape + (dim,)) * rng.choice([1e-9, 1.0, 1e3])
            ref = distances_to(diff)
            assert ref.shape == shape
            np.testing.assert_array_equal(
                distances_coord_major(np.moveaxis(diff, -1, 0).copy()), ref
            )
            for i in np.ndindex(shape):  # each difference alone gives the same value
                assert distances_to(diff[i][None])[0] == ref[i]
            seq = sum(diff[..., j] ** 2 for j in range(dim)) if dim > 1 else diff[..., 0] ** 2
            np.testing.assert_array_equal(ref, np.sqrt(seq))  # squares added in coordinate order


def test_k_capped_shapes_and_empty_index():
    index = GrowingIndex(2)
    d, i = index.query(np.zeros(2), 5)
    assert d.shape == i.shape == (0,)
    d, i = index.query(np.zeros((3, 2)), 5)
    assert d.shape == i.shape == (3, 0)
    index.add(np.array([1.0, 0.0]))
    index.add(np.array([0.0, 2.0]))
    d, i = index.query(np.zeros(2), 5)
    np.testing.assert_array_equal(i, [0, 1])
    np.testing.assert_array_equal(d, [1.0, 2.0])
    assert len(index) == 2
    d, i = index.query(np.zeros((4, 2)), 1)
    assert d.shape == (4, 1)
    d, i = index.query(np.zeros((0, 2)), 1)
    assert d.shape == (0, 1)


def test_invalid_inputs():
    index = GrowingIndex(3)
    with pytest.raises(ValueError, match="shape"):
        index.add(np.zeros(2))
    with pytest.raises(ValueError, match="finite"):
        index.add(np.array([0.0, np.nan, 1.0]))
    with pytest.raises(ValueError, match="k must"):
        index.query(np.zeros(3), 0)
    with pytest.raises(ValueError, match="dim"):
        GrowingIndex(0)
    with pytest.raises(ValueError, match="backend"):
        GrowingIndex(2, backend="faiss")


def test_signed_zero_is_one_point():
    index = GrowingIndex(2)
    index.add(np.array([0.0, 1.0]))
    index.add(np.array([-0.0, 1.0]))
    assert index.n_unique == 1
    d, i = index.query(np.array([0.0, 0.0]), 2)
    np.testing.assert_array_equal(i, [0, 1])
    np.testing.assert_array_equal(d, [1.0, 1.0])


@pytest.mark.parametrize("backend", ["tree", "scipy"])
def test_pickle_round_trip_and_continue(backend):
    rng = np.random.default_rng(5)
    pts = duplicate_heavy(rng, 900, 4)
    index = GrowingIndex(4, buffer_size=16, backend=backend)
    index.add(pts[:600])
    clone = pickle.loads(pickle.dumps(index))
    for p in pts[600:]:
        index.add(p)
        clone.add(p)
    q = rng.normal(size=(10, 4))
    for k in (1, 7):
        np.testing.assert_array_equal(index.query(q, k)[1], clone.query(q, k)[1])
        np.testing.assert_array_equal(index.query(q, k)[0], clone.query(q, k)[0])
    assert_brute(clone, pts, q, [1, 7])


def test_points_accessor():
    rng = np.random.default_rng(6)
    pts = duplicate_heavy(rng, 200, 3)
    index = GrowingIndex(3)
    index.add(pts)
    np.testing.assert_array_equal(index.points(np.arange(200)), pts)
    np.testing.assert_array_equal(index[[3, 5]], pts[[3, 5]])


def test_neighbourhood_answers_equal_the_index():
    rng = np.random.default_rng(7)
    dim = 5
    rest = rng.uniform(-1, 1, (1, dim))
    pts = np.vstack([rng.uniform(-1, 1, (3000, dim)), np.repeat(rest, 50, axis=0)])
    index = GrowingIndex(dim, buffer_size=64)
    index.add(pts)
    answered = 0
    for center in np.vstack([rest, rng.uniform(-1, 1, (20, dim))]):
        nb = index.neighbourhood(center, 30)
        scale = np.r_[np.full(10, 1e-8), rng.choice([1e-3, 0.05, 0.3], 30)][:, None]
        ys = center + rng.normal(size=(40, dim)) * scale
        for k in (1, 10):
            d, i, ok = nb.query(ys, k)
            ref_d, ref_i = index.query(ys, k)
            np.testing.assert_array_equal(d[ok], ref_d[ok])
            np.testing.assert_array_equal(i[ok], ref_i[ok])
            assert ok[:10].all()  # finite-difference-sized moves stay inside
            answered += ok.sum()
    assert answered > 500
    index.add(np.zeros(dim))
    with pytest.raises(RuntimeError, match="changed"):
        nb.query(ys, 1)


def test_neighbourhood_nearest_gives_the_index_answer_and_a_true_gap():
    rng = np.random.default_rng(8)
    dim = 12
    centres = rng.uniform(-1, 1, (4, dim))
    pts = centres[rng.integers(0, 4, 4000)] + rng.normal(0, 0.05, (4000, dim))
    index = GrowingIndex(dim, buffer_size=64)
    index.add(pts)
    answered = refused = 0
    for center in pts[rng.integers(0, len(pts), 30)]:
        nb = index.neighbourhood(center, 32)
        scale = rng.choice([0.0, 1e-8, 0.01, 0.1, 1], 20)[:, None]
        for y in center + rng.normal(size=(20, dim)) * scale:
            found = nb.nearest(y, 10)
            if not nb.may_answer(y):
                assert found is None
            if found is None:
                refused += 1
                continue
            d, i, gap = found
            ref_d, ref_i = index.query(y, 10)
            np.testing.assert_array_equal(d, ref_d)
            np.testing.assert_array_equal(i, ref_i)
            others = np.delete(distances_to(pts - y), i)
            assert d[-1] < gap <= others.min()
            answered += 1
    assert answered > 200 and refused > 20
    dup = GrowingIndex(dim)
    dup.add(np.vstack([pts[:50], pts[:5]]))  # duplicate points: left to the index
    assert dup.neighbourhood(pts[0], 32).nearest(pts[0], 10) is None


def flat_outcomes(rng, n, dim=93, late=(40, 41), late_from=None):
    """Outcomes like the flat 93-D space: a third of the coordinates vary at every step, the
    `late` ones start varying at point `late_from`, the others never vary; a quarter of the
    points are exact copies and a coarse grid in a few coordinates makes equal distances."""
    pts = np.tile(rng.uniform(-1.5, 1.5, dim), (n, 1))
    moving = np.arange(0, dim, 3)
    pts[:, moving] = rng.uniform(-1.5, 1.5, (n, len(moving)))
    pts[:, moving[:4]] = rng.integers(-3, 4, (n, 4)) * 0.5
    start = n // 2 if late_from is None else late_from
    pts[start:, list(late)] = rng.uniform(-1.5, 1.5, (n - start, len(late)))
    copies = rng.integers(1, n, n // 4)
    pts[copies] = pts[rng.integers(0, copies)]  # copies of earlier points
    return pts


def scan_queries(rng, pts, dim=93):
    """Uniform goals, stored points, and stored points moved only in constant coordinates (whose
    distances tie with those of other points sharing their varying coordinates)."""
    moved = pts[rng.integers(0, len(pts), 5)].copy()
    moved[:, 2] += 0.25
    grid = pts[rng.integers(0, len(pts), 5)].copy()
    grid[:, 0] = 0.25  # halfway between grid values: many equal distances
    return np.vstack(
        [rng.uniform(-1.5, 1.5, (8, dim)), pts[rng.integers(0, len(pts), 5)], moved, grid]
    )


@pytest.mark.parametrize("backend", ["scan", "brute"])
def test_flat_space_equals_brute_force_as_coordinates_start_varying(backend):
    rng = np.random.default_rng(30)
    pts = flat_outcomes(rng, 1200, late_from=700)
    index = GrowingIndex(93, backend=backend)
    for start, stop in ((0, 1), (1, 9), (9, 300), (300, 700), (700, 701), (701, 1200)):
        index.add(pts[start:stop])  # batches of 1, 8 (one at a time inside) and more
        assert_brute(index, pts[:stop], scan_queries(rng, pts[:stop]), [1, 2, 10, 50])
    assert index.n_unique < 1200
    if backend == "scan":  # the two late coordinates joined the scanned ones
        assert 40 in index._scan.cols and 41 in index._scan.cols


def test_scan_one_point_at_a_time_and_after_pickling():
    rng = np.random.default_rng(31)
    pts = flat_outcomes(rng, 400, late_from=250)
    index = GrowingIndex(93)
    assert index.backend == "scan"
    for i, p in enumerate(pts):
        index.add(p)
        if i % 37 == 0 or i in (249, 250, 251):
            assert_brute(index, pts[: i + 1], scan_queries(rng, pts[: i + 1])[::3], [1, 3])
    clone = pickle.loads(pickle.dumps(index))
    q = scan_queries(rng, pts)
    for k in (1, 5):
        np.testing.assert_array_equal(clone.query(q, k)[1], index.query(q, k)[1])
        np.testing.assert_array_equal(clone.query(q, k)[0], index.query(q, k)[0])


def test_scan_kernel_equals_its_plain_body_and_respects_its_error_bound():
    rng = np.random.default_rng(32)
    pts = flat_outcomes(rng, 600)
    scan = VaryingScan(93)
    scan.extend(pts, pts)
    q = scan_queries(rng, pts)
    compiled = scan.candidates(q, 3)
    plain = scan.candidates(q, 3, kernel=sq_distances32.py_func)
    for a, b in zip(compiled, plain, strict=True):  # the same candidates; bounds to rounding
        np.testing.assert_allclose(a, b, rtol=1e-6)
    out = np.empty((len(q), len(pts)), dtype=np.float32)
    sq_distances32(scan.data[: len(pts)], q[:, scan.cols].astype(np.float32), out)
    exact = ((q[:, None, scan.cols] - pts[None, :, scan.cols]) ** 2).sum(axis=2)
    assert np.all(np.abs(out - exact) <= 1e-5 * (exact + 1e-6))
    rows, points, bound = compiled
    full = distances_to(q[:, None, :] - pts[None])
    outside = np.ones(full.shape, dtype=bool)
    outside[rows, points] = False
    assert np.all(full[outside] >= np.repeat(bound[:, None], len(pts), axis=1)[outside])


def test_scan_falls_back_beyond_the_float32_range():
    rng = np.random.default_rng(33)
    pts = rng.uniform(-1, 1, (300, 40))
    index = GrowingIndex(40)
    index.add(pts)
    q = rng.uniform(-1, 1, (3, 40))
    q[0, 5] = 3e17
    assert_brute(index, pts, q, [1, 4])
    big = pts.copy()
    big[7, 3] = -2e17
    index.add(big[7])
    assert_brute(index, np.vstack([pts, big[7]]), q[1:], [1, 4])


def test_row_kernels_equal_their_plain_bodies():
    rng = np.random.default_rng(34)
    pts = duplicate_heavy(rng, 500, 3)
    arrays = {}
    for name, add, re_hash in (
        ("compiled", add_rows, rehash),
        ("plain", add_rows.py_func, rehash.py_func),
    ):
        points = np.zeros((500, 3))
        count, first, last = (np.zeros(500, dtype=np.int32) for _ in range(3))
        nxt, uid = np.full(500, -1, dtype=np.int32), np.zeros(500, dtype=np.int32)
        slots = np.full(table_size(250), -1, dtype=np.int32)
        nu, top = add(pts[:250], points, 0, slots, count, first, last, nxt, uid, 0)
        slots = np.full(table_size(500), -1, dtype=np.int32)  # grown: rehash, then the rest
        re_hash(points, nu, slots)
        nu, top2 = add(pts[250:], points, nu, slots, count, first, last, nxt, uid, 250)
        arrays[name] = (
            nu,
            max(top, top2),
            points[:nu],
            count[:nu],
            first[:nu],
            last[:nu],
            nxt,
            uid,
            slots,
        )
    for a, b in zip(arrays["compiled"], arrays["plain"], strict=True):
        np.testing.assert_array_equal(a, b)
    nu, top, points, count, first, last, nxt, uid, _ = arrays["compiled"]
    distinct, index_of, copies = np.unique(pts, axis=0, return_index=True, return_counts=True)
    assert nu == len(distinct) and top == copies.max()
    np.testing.assert_array_equal(points, pts[np.sort(index_of)])  # by first insertion
    np.testing.assert_array_equal(points[uid], pts)
    np.testing.assert_array_equal(first, np.sort(index_of))
    for u in range(nu):  # each unique's linked list holds its insertions in order
        chain = [first[u]]
        while nxt[chain[-1]] >= 0:
            chain.append(nxt[chain[-1]])
        np.testing.assert_array_equal(chain, np.flatnonzero(uid == u))
        assert chain[-1] == last[u] and len(chain) == count[u]


def test_nearest_kernel_uses_the_fixed_formula_bit_for_bit():
    rng = np.random.default_rng(35)
    for dim in (1, 2, 3, 6, 12, 40):
        points = rng.normal(size=(300, dim)) * rng.choice([1e-7, 1.0, 1e5], size=(300, 1))
        q = rng.normal(size=dim)
        ref = distances_to(points - q)
        for distance in (fixed_distance, fixed_distance.py_func):
            np.testing.assert_array_equal([distance(p, q) for p in points], ref)
        points[[17, 40, 41]] = points[5]  # equal distances, the nearest: the lowest unique wins
        q = points[5] + 1e-3 * np.abs(points[5]).max()
        ref = distances_to(points - q)
        for nearest in (nearest_of, nearest_of.py_func):
            assert nearest(points, np.array([40, 41, 17]), 18, 300, q) == (ref[17], 17)
            assert nearest(points, np.array([41, 40]), 42, 300, q) == (ref[40], 40)
            assert nearest(points, np.empty(0, dtype=np.int64), 0, 300, q) == (ref[5], 5)


def test_distance_kernels_use_the_fixed_formula_bit_for_bit():
    rng = np.random.default_rng(36)
    for dim in (1, 2, 12, 40):
        points = rng.normal(size=(200, dim)) * rng.choice([1e-7, 1.0, 1e5], size=(200, 1))
        queries = rng.normal(size=(3, dim))
        rows = rng.integers(0, 200, (3, 7))
        for kernel in (distances_of, distances_of.py_func):
            np.testing.assert_array_equal(
                kernel(points, rows, queries), distances_to(points[rows] - queries[:, None])
            )
            shared = np.broadcast_to(rows[0], (3, 7))  # one candidate set for every query
            np.testing.assert_array_equal(
                kernel(points, shared, queries), distances_to(points[shared] - queries[:, None])
            )
        for kernel in (distances_between, distances_between.py_func):
            np.testing.assert_array_equal(
                kernel(points, 50, 120, queries), distances_to(queries[:, None] - points[50:120])
            )
            assert kernel(points, 9, 9, queries).shape == (3, 0)
