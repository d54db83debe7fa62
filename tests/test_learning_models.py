"""NN and LWLR sensorimotor models, shared motor memory, L-BFGS-B budget, exploration noise."""

import pickle

import numpy as np
import pytest

from macob.learning import (
    GrowingIndex,
    LWLRModel,
    MotorMemory,
    NNModel,
    NotBootstrapped,
    explore_noise,
    internals,
    lbfgs,
    lwlr_objective,
    minimize_budgeted,
)
from macob.learning.lwlr import _interpolate, interpolant_near, lwlr_predict, lwlr_weights


def smooth_map(m):
    """A smooth nonlinear 'environment' R^3 -> R^2 (a 3-link planar arm's hand position)."""
    a = np.cumsum(np.pi / 2 * np.atleast_2d(m), axis=1)
    out = np.stack([np.cos(a).sum(axis=1), np.sin(a).sum(axis=1)], axis=1) / 3
    return out[0] if np.ndim(m) == 1 else out


def filled(model, motor, sensory):
    model.update_many(motor, sensory)
    return model


# ---------------------------------------------------------------- bootstrap (0, 1 and k points)


def test_not_bootstrapped_is_a_value_error():
    assert issubclass(NotBootstrapped, ValueError)


def test_nn_with_0_and_1_points():
    model = NNModel(3, 2)
    assert len(model) == 0
    with pytest.raises(NotBootstrapped):
        model.inverse(np.zeros(2))
    with pytest.raises(NotBootstrapped):
        model.forward(np.zeros(3))
    m, s = np.array([0.1, -0.2, 0.3]), np.array([1.0, 2.0])
    model.update(m, s)
    np.testing.assert_array_equal(model.inverse(np.array([5.0, -5.0])), m)
    np.testing.assert_array_equal(model.forward(np.zeros(3)), s)


def test_lwlr_with_0_1_and_k_points():
    rng = np.random.default_rng(0)
    model = LWLRModel(3, 2, k=10)
    for _ in range(10):
        with pytest.raises(NotBootstrapped, match="10 needed"):
            model.inverse(np.zeros(2))
        with pytest.raises(NotBootstrapped):
            model.forward(np.zeros(3))
        m = rng.uniform(-1, 1, 3)
        model.update(m, smooth_map(m))
    assert len(model) == 10
    assert model.forward(np.zeros(3)).shape == (2,)
    m = model.inverse(np.array([0.2, 0.4]))
    assert m.shape == (3,) and np.all(np.abs(m) <= 1)


# ---------------------------------------------------------------- NN


def test_nn_inverse_returns_a_stored_motor_vector_exactly():
    rng = np.random.default_rng(1)
    motor = rng.uniform(-1, 1, (500, 12))
    sensory = rng.normal(size=(500, 6))
    sensory[::2] = 0.25  # an outcome that repeats (object at rest)
    model = filled(NNModel(12, 6), motor, sensory)
    for goal in np.vstack([rng.normal(size=(30, 6)), np.full((1, 6), 0.25)]):
        m = model.inverse(goal)
        j = np.lexsort((np.arange(500), np.linalg.norm(sensory - goal, axis=1)))[0]
        np.testing.assert_array_equal(m, motor[j])  # the nearest outcome's m, ties: first
        m[:] = 9  # a copy, not a view into the memory
    np.testing.assert_array_equal(model.inverse(np.full(6, 0.25)), motor[0])
    batch = model.inverse(rng.normal(size=(4, 6)))
    assert batch.shape == (4, 12)


def test_nn_forward_returns_the_nearest_motor_vectors_outcome():
    rng = np.random.default_rng(2)
    motor = rng.uniform(-1, 1, (300, 4))
    sensory = rng.normal(size=(300, 2))
    model = filled(NNModel(4, 2), motor, sensory)
    q = rng.uniform(-1, 1, 4)
    j = np.argmin(np.linalg.norm(motor - q, axis=1))
    np.testing.assert_array_equal(model.forward(q), sensory[j])


# ---------------------------------------------------------------- LWLR forward


@pytest.mark.parametrize("regression", ["gram", "pinv"])
@pytest.mark.parametrize(
    "motor_dim, sensory_dim, k, sigma, n",
    [
        (3, 2, 10, 0.1, 3000),  # dense data: every neighbour well weighted, k >= motor_dim + 1
        (12, 6, 20, 10.0, 500),  # wide kernel: equal weights, k >= 13
        (1, 1, 3, 0.5, 50),
    ],
)
def test_lwlr_forward_is_exact_on_affine_maps(motor_dim, sensory_dim, k, sigma, n, regression):
    rng = np.random.default_rng(motor_dim * 100 + k)
    for _ in range(3):
        a = rng.normal(size=(motor_dim, sensory_dim))
        b = rng.normal(size=sensory_dim)
        motor = rng.uniform(-1, 1, (n, motor_dim))
        model = filled(
            LWLRModel(motor_dim, sensory_dim, k=k, sigma=sigma, regression=regression),
            motor,
            motor @ a + b,
        )
        queries = rng.uniform(-1, 1, (20, motor_dim))
        np.testing.assert_allclose(model.forward(queries), queries @ a + b, rtol=0, atol=1e-9)
        np.testing.assert_allclose(model.forward(queries[0]), queries[0] @ a + b, atol=1e-9)


@pytest.mark.parametrize("regression", ["pinv", "gram"])
def test_lwlr_batch_rows_equal_single_calls_bitwise(regression):
    rng = np.random.default_rng(3)
    for ds in (2, 6, 9, 93):
        motor = rng.uniform(-1, 1, (400, 12))
        motor[:200] = motor[0] + rng.normal(0, 0.05, (200, 12))  # dense: more weights non-zero
        model = filled(
            LWLRModel(12, ds, regression=regression),
            motor,
            np.tanh(motor @ rng.normal(size=(12, ds))),
        )
        queries = np.vstack([rng.uniform(-1, 1, (7, 12)), motor[0] + rng.normal(0, 0.05, (6, 12))])
        batch = model.forward(queries)
        for q, row in zip(queries, batch, strict=True):
            np.testing.assert_array_equal(model.forward(q), row)


def test_gram_and_pinv_regressions_agree_when_well_conditioned():
    rng = np.random.default_rng(4)
    q, k, dm, ds = 50, 10, 12, 6
    motor_nb = rng.uniform(-1, 1, (q, k, dm))
    sensory_nb = rng.normal(size=(q, k, ds))
    dist = rng.uniform(0.05, 0.2, (q, k))  # weights within a factor e^2 of each other
    query = rng.uniform(-1, 1, (q, dm))
    np.testing.assert_allclose(
        lwlr_predict(motor_nb, sensory_nb, dist, query, 0.1, "gram"),
        lwlr_predict(motor_nb, sensory_nb, dist, query, 0.1, "pinv"),
        atol=1e-8,
    )


def test_lwlr_weights_underflow_and_threshold():
    # all raw weights underflow: equal weights 1/k, i.e. an unweighted regression
    motor_nb = np.array([[[0.0], [1.0], [2.0]]])
    sensory_nb = np.array([[[1.0], [3.0], [5.0]]])
    out = lwlr_predict(motor_nb, sensory_nb, np.full((1, 3), 100.0), np.array([[4.0]]), 0.1)
    np.testing.assert_allclose(out, [[9.0]], atol=1e-9)
    # a far neighbour gets weight exactly 0: the fit uses the two near points only
    sensory_nb = np.array([[[1.0], [3.0], [100.0]]])
    out = lwlr_predict(motor_nb, sensory_nb, np.array([[0.01, 0.02, 1.0]]), np.array([[4.0]]), 0.1)
    np.testing.assert_allclose(out, [[9.0]], atol=1e-6)


# ---------------------------------------------------------------- LWLR inverse


def test_lwlr_inverse_reaches_a_reachable_goal():
    rng = np.random.default_rng(5)
    motor = rng.uniform(-1, 1, (3000, 3))
    model = filled(LWLRModel(3, 2), motor, smooth_map(motor))
    nn = filled(NNModel(3, 2), motor, smooth_map(motor))
    errors, nn_errors = [], []
    for target in rng.uniform(-0.8, 0.8, (20, 3)):
        goal = smooth_map(target)
        m = model.inverse(goal)
        assert m.shape == (3,) and np.all(np.abs(m) <= 1)
        errors.append(np.linalg.norm(smooth_map(m) - goal))
        nn_errors.append(np.linalg.norm(smooth_map(nn.inverse(goal)) - goal))
    assert np.median(errors) < 0.01
    assert np.median(errors) < 0.5 * np.median(nn_errors)


def check_fast_equals_plain(cases, seed):
    rng = np.random.default_rng(seed)
    for dm, ds, n, goals, regression in cases:
        motor = rng.uniform(-1, 1, (n, dm))
        w = rng.normal(size=(dm, ds))
        model = filled(LWLRModel(dm, ds, regression=regression), motor, np.tanh(motor @ w * 0.5))
        for goal in rng.uniform(-1, 1, (goals, ds)):
            fast = model.inverse(goal)
            fast_info = model.last_inverse
            plain = model.inverse(goal, plain=True)
            # the fast path skips the finite differences that the budget would cut short
            assert fast_info.nfev <= model.last_inverse.nfev <= 200
            assert fast_info.stop == model.last_inverse.stop
            np.testing.assert_array_equal(fast, plain)


def test_lwlr_inverse_fast_path_equals_plain_scipy():
    """The batched finite differences and neighbourhood reuse change nothing, bit for bit."""
    check_fast_equals_plain(
        [
            (12, 6, 300, 50, "pinv"),
            (12, 2, 120, 30, "pinv"),
            (3, 2, 200, 50, "pinv"),
            (12, 6, 300, 40, "gram"),
            (3, 2, 200, 40, "gram"),
        ],
        seed=6,
    )


@pytest.mark.slow
def test_lwlr_inverse_fast_path_equals_plain_scipy_many():
    check_fast_equals_plain(
        [
            (12, 6, 3000, 200, "pinv"),
            (12, 9, 1000, 100, "pinv"),
            (12, 2, 20000, 100, "pinv"),
            (2, 2, 500, 100, "pinv"),
            (12, 6, 3000, 100, "gram"),
        ],
        seed=60,
    )


def test_lwlr_inverse_respects_the_evaluation_budget():
    rng = np.random.default_rng(7)
    motor = rng.uniform(-1, 1, (500, 12))
    for maxfun in (1, 5, 12, 13, 14, 26, 50, 200):
        model = filled(
            LWLRModel(12, 3, maxfun=maxfun), motor, np.sin(motor @ rng.normal(size=(12, 3)))
        )
        evaluated = []
        objective = model.objective

        def counting(goal, plain, objective=objective, evaluated=evaluated):
            fun = objective(goal, plain)

            def counted(x):  # every LWLR evaluation is a row passed to the objective
                evaluated.append(len(x))
                return fun(x)

            return counted

        model.objective = counting
        for plain in (False, True):
            evaluated.clear()
            m = model.inverse(rng.uniform(-1, 1, 3), plain=plain)
            assert np.all(np.abs(m) <= 1)
            assert sum(evaluated) == model.last_inverse.nfev <= maxfun
            if model.last_inverse.stop == "budget":  # stopped by the budget: nothing left over
                assert maxfun - sum(evaluated) < 13


def test_budgeted_minimizer_counts_finite_differences():
    calls = []

    def rosen(x):  # minimum at x = 0.5, inside the box
        calls.append(len(x))
        y = x + 0.5
        return ((1 - y[:, :-1]) ** 2 + 100 * (y[:, 1:] - y[:, :-1] ** 2) ** 2).sum(axis=1)

    results = []
    for fast, maxfun in ((True, 200), (False, 200), (True, 202), (False, 202)):
        calls.clear()
        res = minimize_budgeted(rosen, np.full(4, -0.5), maxfun=maxfun, fast=fast)
        assert res.stop == "budget" and sum(calls) == res.nfev <= maxfun
        # 40 f+g requests of 1 + 4 evaluations fill 200; with 202 the 41st request's f fits
        # but not its gradient: it is received (its point is the result), nothing evaluated
        assert res.requests == (40 if maxfun == 200 else 41)
        assert res.nfev == 200
        results.append(res.x)
    np.testing.assert_array_equal(results[0], results[1])
    np.testing.assert_array_equal(results[2], results[3])
    # a run that converges stops by itself, inside the budget, at scipy's final iterate
    res = minimize_budgeted(lambda x: ((x - 0.25) ** 2).sum(axis=1), np.zeros(3), maxfun=10_000)
    assert res.stop != "budget" and res.nfev < 10_000
    np.testing.assert_allclose(res.x, 0.25, atol=1e-6)
    # the box is respected
    res = minimize_budgeted(lambda x: -x.sum(axis=1), np.zeros(2), maxfun=100)
    np.testing.assert_array_equal(res.x, [1.0, 1.0])


@pytest.fixture
def private_routine(monkeypatch):
    """`use(routine)` makes scipy's private L-BFGS-B routine `routine` ((setulb, messages,
    messages) or None) for the next check; the real one is checked again after the test."""

    def use(routine):
        monkeypatch.setattr(internals, "_setulb_routine", lambda: routine)
        internals.setulb_driver.cache_clear()

    yield use
    monkeypatch.undo()
    internals.setulb_driver.cache_clear()


def test_public_driver_without_the_private_routine_keeps_the_budget_and_the_quality(
    monkeypatch, private_routine
):
    """A scipy whose private `setulb` is missing, or takes another signature: the automatic
    choice runs `scipy.optimize.minimize`, within the budget and as accurate as the fast path."""
    rng = np.random.default_rng(21)
    motor = np.clip(
        rng.uniform(-1, 1, (40, 12))[rng.integers(0, 40, 3000)] + rng.normal(0, 0.1, (3000, 12)),
        -1,
        1,
    )
    model = filled(LWLRModel(12, 6), motor, np.tanh(motor @ rng.normal(size=(12, 6)) * 0.4))
    goals = model.sensory[rng.integers(0, len(motor), 12)] + rng.normal(0, 0.05, (12, 6))

    def errors():
        return np.array([np.linalg.norm(model.forward(model.inverse(g)) - g) for g in goals])

    fast = errors()
    evaluated = []
    objective = model.objective

    def counting(goal, plain):
        fun = objective(goal, plain)
        return lambda x: evaluated.append(len(x)) or fun(x)

    monkeypatch.setattr(model, "objective", counting)
    for routine in (None, (lambda *args: (_ for _ in ()).throw(TypeError("18 arguments")), {}, {})):
        private_routine(routine)
        assert not lbfgs.private_driver_usable()
        public = []
        for g in goals:
            evaluated.clear()
            public.append(np.linalg.norm(model.forward(model.inverse(g)) - g))
            assert sum(evaluated) == model.last_inverse.nfev <= model.maxfun
        assert np.median(public) <= np.median(fast) * 1.05 + 1e-9
        assert np.median(public) < 0.5 * np.median(
            [np.linalg.norm(model.forward(model.nn_inverse(g)) - g) for g in goals]
        )  # it did optimise

    # a routine that runs but behaves otherwise (here: stops at once) is refused too
    def stops(m, x, lower, upper, nbd, f, g, factr, pgtol, wa, iwa, task, *rest):
        task[:] = 4, 0

    private_routine((stops, {4: "STOP"}, {0: "AT ONCE"}))
    assert not lbfgs.private_driver_usable()
    with pytest.raises(ValueError, match="private"):
        minimize_budgeted(lambda x: (x * x).sum(axis=1), np.zeros(2), driver="private")


# ---------------------------------------------------------------- shared motor memory


def test_shared_motor_memory_gives_the_same_results_as_own_copies():
    rng = np.random.default_rng(8)
    motor = rng.uniform(-1, 1, (400, 12))
    outcomes = [np.tanh(motor @ rng.normal(size=(12, d))) for d in (2, 6, 6)]
    memory = MotorMemory(12)
    shared = [LWLRModel(12, s.shape[1], motor=memory) for s in outcomes]
    own = [LWLRModel(12, s.shape[1]) for s in outcomes]
    for t in range(len(motor)):
        for a, b, s in zip(shared, own, outcomes, strict=True):
            a.update(motor[t], s[t])
            b.update(motor[t], s[t])
    assert len(memory) == 400 and all(len(m) == 400 for m in shared)
    np.testing.assert_array_equal(memory.array, motor)
    assert not memory.array.flags.writeable
    for a, b, s in zip(shared, own, outcomes, strict=True):
        goal = s[3] + 0.01
        np.testing.assert_array_equal(a.inverse(goal), b.inverse(goal))
        np.testing.assert_array_equal(a.forward(motor[7]), b.forward(motor[7]))


def test_shared_motor_memory_checks_the_motor_vector():
    memory = MotorMemory(2)
    a, b = NNModel(2, 1, motor=memory), NNModel(2, 1, motor=memory)
    a.update(np.array([0.5, 0.5]), np.array([1.0]))
    with pytest.raises(ValueError, match="row 0"):
        b.update(np.array([0.5, -0.5]), np.array([1.0]))
    b.update(np.array([0.5, 0.5]), np.array([2.0]))
    a.update_many(np.zeros((3, 2)), np.zeros((3, 1)))
    with pytest.raises(ValueError, match="differ"):
        b.update_many(np.ones((2, 2)), np.zeros((2, 1)))
    b.update_many(np.zeros((2, 2)), np.zeros((2, 1)))
    assert len(memory) == 4 and len(a) == 4 and len(b) == 3
    with pytest.raises(ValueError, match="dimension"):
        NNModel(3, 1, motor=memory)
    lwlr = LWLRModel(2, 1, k=2, motor=memory)
    lwlr.update_many(memory.array[:2], np.zeros((2, 1)))
    with pytest.raises(ValueError, match="shared motor memory"):
        lwlr.forward(np.zeros(2))  # the model is behind its memory


def test_update_many_equals_single_updates():
    rng = np.random.default_rng(9)
    motor = rng.uniform(-1, 1, (700, 12))
    sensory = np.tanh(motor[:, :6] * 2)
    sensory[rng.random(700) < 0.6] = 0.1  # duplicate-heavy outcomes
    single = LWLRModel(12, 6)
    for m, s in zip(motor, sensory, strict=True):
        single.update(m, s)
    batch = LWLRModel(12, 6)
    batch.update_many(motor[:300], sensory[:300])
    batch.update_many(motor[300:], sensory[300:])
    np.testing.assert_array_equal(batch.sensory, sensory)
    for goal in rng.uniform(-1, 1, (10, 6)):
        np.testing.assert_array_equal(single.inverse(goal), batch.inverse(goal))
    q = rng.uniform(-1, 1, (5, 12))
    np.testing.assert_array_equal(single.forward(q), batch.forward(q))


def test_queries_between_queued_updates_see_every_stored_point():
    """Outcomes are indexed lazily (queued, then indexed in a batch): a query at any moment,
    and any mix of update / update_many, answers as if each point were indexed at once."""
    rng = np.random.default_rng(12)
    motor = rng.uniform(-1, 1, (400, 12))
    sensory = np.round(rng.normal(size=(400, 2)), 1)  # many equal outcomes: ties to the first
    model = NNModel(12, 2)
    for i, (m, s) in enumerate(zip(motor, sensory, strict=True)):
        if i % 150 == 149:
            model.update_many(motor[i : i + 1], sensory[i : i + 1])
        else:
            model.update(m, s)
        assert len(model) == i + 1
        if i % 23 == 0 or i in (63, 64, 65, 399):
            goal = np.round(rng.normal(size=2), 1)
            dist = np.linalg.norm(sensory[: i + 1] - goal, axis=1)
            j = np.lexsort((np.arange(i + 1), dist))[0]
            np.testing.assert_array_equal(model.inverse(goal), motor[j])
    np.testing.assert_array_equal(model.sensory, sensory)


def test_models_pickle_and_continue():
    rng = np.random.default_rng(10)
    motor = rng.uniform(-1, 1, (300, 5))
    memory = MotorMemory(5)
    models = [LWLRModel(5, 2, motor=memory), NNModel(5, 3, motor=memory)]
    for model in models:
        model.update_many(motor[:200], np.tanh(motor[:200, : model.sensory_dim]))
    clones = pickle.loads(pickle.dumps(models))
    assert clones[0].motor is clones[1].motor  # still one shared memory
    for group in (models, clones):
        for model in group:
            model.update_many(motor[200:], np.tanh(motor[200:, : model.sensory_dim]))
    goal = np.array([0.2, -0.1])
    np.testing.assert_array_equal(models[0].inverse(goal), clones[0].inverse(goal))
    np.testing.assert_array_equal(models[1].inverse(np.zeros(3)), clones[1].inverse(np.zeros(3)))


def test_invalid_model_inputs():
    model = NNModel(3, 2)
    with pytest.raises(ValueError, match="shape"):
        model.update(np.zeros(2), np.zeros(2))
    with pytest.raises(ValueError, match="finite"):
        model.update(np.zeros(3), np.array([np.inf, 0.0]))
    with pytest.raises(ValueError, match="outcomes"):
        model.update_many(np.zeros((2, 3)), np.zeros((3, 2)))
    model.update(np.zeros(3), np.zeros(2))
    with pytest.raises(ValueError, match="goal"):
        model.inverse(np.zeros(3))
    with pytest.raises(ValueError, match="k must"):
        LWLRModel(3, 2, k=0)


# ---------------------------------------------------------------- exploration noise


def test_explore_noise():
    m = np.array([0.0, 0.999, -0.999, 0.5])
    a = explore_noise(m, np.random.default_rng(11))
    b = explore_noise(m, np.random.default_rng(11))
    np.testing.assert_array_equal(a, b)
    expected = np.clip(m + np.random.default_rng(11).normal(0.0, 0.02, 4), -1, 1)
    np.testing.assert_array_equal(a, expected)
    draws = np.array([explore_noise(np.zeros(12), np.random.default_rng(s)) for s in range(300)])
    assert abs(draws.std() - 0.02) < 0.002
    edge = np.array([explore_noise(np.ones(12), np.random.default_rng(s)) for s in range(50)])
    assert edge.max() == 1.0


def check_near_against_rows(x, m, s, sigma, index=None, k=10):
    """`interpolant_near` for the rows x near x[0] (index: over the points m, outcomes s; by
    default an index of exactly these k points), against each row alone (its own k-NN,
    `_interpolate` and `lwlr_predict` with ids): where it answers, every row alone takes the
    interpolant and gives the same prediction bit for bit; where it says "weighted Gram", none
    takes it. Returns its outcome: "interpolant", "gram" or "undecided"."""
    dm = m.shape[1]
    if index is None:
        index = GrowingIndex(dm)
        index.add(m)
    d0, i0, gap = index.neighbourhood(x[0], 32).nearest(x[0], k)
    pred, gram = interpolant_near(x, m[i0], s[i0], d0, i0, gap, sigma, {})
    for j, row in enumerate(x):
        d, i = index.query(row, k)
        alone = np.empty((1, s.shape[1]))
        interpolated = _interpolate(
            lwlr_weights(d[None], sigma, dm), m[i][None], s[i][None], row[None], i[None], alone
        )[0]
        assert interpolated if pred is not None else not (gram and interpolated)
        if pred is not None:
            np.testing.assert_array_equal(pred[j], alone[0])
        if j == 0:  # the route lwlr_predict takes
            np.testing.assert_array_equal(
                lwlr_predict(m[i][None], s[i][None], d[None], row[None], sigma, ids=i[None]),
                alone
                if interpolated
                else lwlr_predict(m[i][None], s[i][None], d[None], row[None], sigma),
            )
    return "interpolant" if pred is not None else "gram" if gram else "undecided"


def test_interpolant_near_decides_as_every_row_alone():
    """Rows up to 0.1 apart, and kernel widths that put the weights' spread near a threshold of
    the test, make the margins matter. Odd cases use an index of exactly k points (no other
    point, gap infinite), even ones a clustered index of 3000."""
    rng = np.random.default_rng(11)
    dm, ds, k = 12, 3, 10
    centres = rng.uniform(-1, 1, (5, dm))
    motor = np.clip(centres[rng.integers(0, 5, 3000)] + rng.normal(0, 0.05, (3000, dm)), -1, 1)
    sensory = np.tanh(motor @ rng.normal(size=(dm, ds)))
    big = GrowingIndex(dm)
    big.add(motor)
    outcomes = []
    for case in range(900):
        if case % 2:
            m = rng.uniform(-1, 1, dm) + rng.normal(0, rng.choice([0.01, 0.1]), (k, dm))
            s, index = np.tanh(m @ rng.normal(size=(dm, ds))), GrowingIndex(dm)
            index.add(m)
            x0 = m.mean(axis=0) + rng.normal(0, 0.02, dm)
        else:
            m, s, index = motor, sensory, big
            x0 = motor[rng.integers(len(motor))] + rng.normal(0, 0.02, dm)
        x = np.vstack([x0, x0 + rng.normal(0, rng.choice([1e-8, 1e-4, 1e-2, 0.1]), (12, dm))])
        d0, i0 = index.query(x0, k)
        # (w_min / w_max)^2 = exp(-(d_max^2 - d_min^2) / sigma^2): aim at 1e-12 (the spread
        # threshold) or 1e-12 lambda_max / lambda_min (the certainty threshold), within e
        xx = np.c_[np.ones(k), m[i0]]
        lam = np.linalg.eigvalsh(xx @ xx.T)
        target = 1e-12 * (lam[-1] / lam[0] if case % 3 else 1.0) * np.exp(rng.uniform(-1, 1))
        sigma = np.sqrt((d0[-1] ** 2 - d0[0] ** 2) / -np.log(target)) if 0 < target < 1 else 0.1
        outcomes.append(check_near_against_rows(x, m, s, sigma, index, k))
    counts = {o: outcomes.count(o) for o in ("interpolant", "gram", "undecided")}
    assert min(counts.values()) >= 30, counts


def test_interpolant_near_margin_at_the_zero_weight_threshold():
    """Nine neighbours at about 0.1 and one at 0.3, with kernel widths around the one that puts
    the far one's weight at the zero threshold: rows 1e-4 apart may see it zero or not, which
    `interpolant_near` must not decide."""
    rng = np.random.default_rng(13)
    dm = 12
    m = rng.normal(size=(10, dm))
    m *= (np.r_[np.full(9, 0.1), 0.3] / np.linalg.norm(m, axis=1))[:, None]
    s = np.tanh(m @ rng.normal(size=(dm, 2)))
    x = np.vstack([np.zeros(dm), rng.normal(0, 1e-4, (12, dm))])
    # exp(-(0.3^2 - 0.1^2) / (2 sigma^2)) ~ 9 * 1e-10 / 12, the threshold relative to the sum
    sigma0 = np.sqrt(0.08 / (2 * -np.log(9 * 1e-10 / dm)))
    outcomes = [check_near_against_rows(x, m, s, sigma0 * f) for f in np.linspace(0.995, 1.005, 41)]
    assert "undecided" in outcomes and "interpolant" in outcomes


def test_lwlr_inverse_fast_equals_plain_on_clustered_data(monkeypatch):
    """Goal-babbling-like data, where most requests take `interpolant_near`'s interpolant and
    others (wider clusters) its same-neighbours weighted-Gram route: still bit for bit."""
    rng = np.random.default_rng(12)
    dm, ds = 12, 6
    routes = {}
    near = lwlr_objective.interpolant_near

    def counting(*args):
        pred, gram = near(*args)
        route = "interpolant" if pred is not None else "gram" if gram else "undecided"
        routes[width] = routes.get(width, []) + [route]
        return pred, gram

    monkeypatch.setattr(lwlr_objective, "interpolant_near", counting)
    for clusters, width, n in ((6, 0.03, 4000), (40, 0.3, 3000)):
        centres = rng.uniform(-1, 1, (clusters, dm))
        motor = np.clip(
            centres[rng.integers(0, clusters, n)] + rng.normal(0, width, (n, dm)), -1, 1
        )
        model = filled(LWLRModel(dm, ds), motor, np.tanh(motor @ rng.normal(size=(dm, ds)) * 0.5))
        for goal in model.sensory[rng.integers(0, n, 25)] + rng.normal(0, 0.05, (25, ds)):
            fast = model.inverse(goal)
            np.testing.assert_array_equal(fast, model.inverse(goal, plain=True))
    assert routes[0.03].count("interpolant") > 0.5 * len(routes[0.03])
    assert routes[0.3].count("gram") > 0.1 * len(routes[0.3])
