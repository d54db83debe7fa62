"""L-BFGS-B with a budget of objective evaluations that counts finite differences (spec 3.6).

The original inverse model runs `scipy.optimize.minimize(method="L-BFGS-B")` on e(m) with bounds
[-1, 1]^d, no analytic gradient (forward differences, step 1e-8, one evaluation per coordinate),
maxfun = 200 counting those finite-difference evaluations, ftol = gtol = 0 and maxcor = 10.

`minimize_budgeted` reproduces that with the installed scipy:

* ``fast=True`` (default): the objective is batched. Each time L-BFGS-B asks for f(x), the point
  x and its d finite-difference points are evaluated in one call, and the gradient is handed to
  L-BFGS-B ready-made. The steps are those of scipy's own `approx_derivative` for "2-point" with
  an absolute step (`fd_steps`): h = 1e-8, flipped to -1e-8 where x + h would leave the bounds,
  the difference divided by the exactly representable (x_i + h_i) - x_i. The optimiser therefore
  sees bit-identical values to the plain path. The L-BFGS-B iterations are scipy's own `setulb`
  routine, driven by the loop of `scipy.optimize._minimize_lbfgsb` without its per-call
  bookkeeping (0.3 ms per inverse); should that private routine be missing or change signature,
  `scipy.optimize.minimize(jac=...)` is used instead, with the same results.
* ``fast=False``: the plain path, `scipy.optimize.minimize` with its own finite differences, one
  call per point.

The budget: evaluations are counted as they are requested, f(x) first and then the d
finite-difference points; the request that would exceed `maxfun` stops the run (inside scipy, by
an exception that is caught), so at most `maxfun` evaluations are made. The result is then the
last point at which L-BFGS-B requested f and its gradient: the line-search trial point the
original returns (spec 3.6). Deviations from scipy 0.15.1, which the spec allows: that version
checked the count only before each f+g request (up to 208 evaluations for maxfun = 200), and its
trial point was about to be evaluated, here it has been. A run that stops by itself (no decrease,
zero projected gradient, line-search failure) returns scipy's final iterate. The point is clipped
to the bounds (iterates stay inside them anyway).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

from macob.learning._blas import one_blas_thread

__all__ = ["MinimizeResult", "fd_steps", "minimize_budgeted"]

_EPS_2POINT = float(np.finfo(np.float64).eps) ** 0.5


class _BudgetExhausted(Exception):
    pass


@dataclass
class MinimizeResult:
    """x: (d,) final point in the bounds; nfev: objective evaluations made (finite differences
    included); requests: f-and-gradient requests; stop: "budget" or scipy's message."""

    x: np.ndarray
    nfev: int
    requests: int
    stop: str


def fd_steps(x: np.ndarray, lower: np.ndarray, upper: np.ndarray, eps: float = 1e-8) -> np.ndarray:
    """Forward-difference steps of scipy's `approx_derivative` ("2-point", absolute step `eps`,
    bounds), for the installed scipy: (d,) signed steps. x must lie inside the bounds."""
    if eps > 0 and ((x + eps) - x != 0).all() and (upper - lower >= 2 * eps).all():
        # the common case, equal to the general rule below: +eps, or -eps where x + eps would
        # pass the upper bound
        return np.where(x + eps > upper, -eps, eps)
    sign = (x >= 0).astype(float) * 2 - 1
    h = np.full_like(x, eps)
    dx = (x + h) - x
    h = np.where(dx == 0, _EPS_2POINT * sign * np.maximum(1.0, np.abs(x)), h)
    lower_dist, upper_dist = x - lower, upper - x
    xh = x + h
    violated = (xh < lower) | (xh > upper)
    fitting = np.abs(h) <= np.maximum(lower_dist, upper_dist)
    h[violated & fitting] *= -1
    forward = (upper_dist >= lower_dist) & ~fitting
    h[forward] = upper_dist[forward]
    backward = (upper_dist < lower_dist) & ~fitting
    h[backward] = -lower_dist[backward]
    return h


_SETULB = None  # (setulb, status messages, task messages), False when unusable


def _drive_setulb(fun, jac, x0, lower, upper, maxcor, maxls=20):
    """The loop of scipy's `_minimize_lbfgsb` for finite bounds, ftol = gtol = 0 and a callable
    gradient, without the `ScalarFunction` bookkeeping (about 0.3 ms per inverse).

    Same calls in the same order: f then the gradient at x0, then at every "FG" request whose
    point differs from the last evaluated one, on copies of the point. Returns (x, message), or
    None when this scipy's private `setulb` is missing or has another signature (the caller then
    uses `scipy.optimize.minimize`, with identical results).
    """
    global _SETULB
    if _SETULB is None:
        try:
            from scipy.optimize import _lbfgsb
            from scipy.optimize._lbfgsb_py import status_messages, task_messages

            _SETULB = (_lbfgsb.setulb, status_messages, task_messages)
        except (ImportError, AttributeError):  # pragma: no cover
            _SETULB = False
    if _SETULB is False:  # pragma: no cover
        return None
    setulb, status_messages, task_messages = _SETULB
    n, m = x0.size, maxcor
    nbd = np.full(n, 2, dtype=np.int32)  # lower and upper bounds
    x = np.array(x0, dtype=np.float64)
    f = np.array(0.0, dtype=np.float64)
    g = np.zeros(n, dtype=np.float64)
    wa = np.zeros(2 * m * n + 5 * n + 11 * m * m + 8 * m, dtype=np.float64)
    iwa = np.zeros(3 * n, dtype=np.int32)
    task = np.zeros(2, dtype=np.int32)
    ln_task = np.zeros(2, dtype=np.int32)
    lsave = np.zeros(4, dtype=np.int32)
    isave = np.zeros(44, dtype=np.int32)
    dsave = np.zeros(29, dtype=np.float64)
    # ScalarFunction evaluates f and the gradient at x0 when it is built, then caches them
    seen = x.copy()
    cached = (fun(seen.copy()), np.atleast_1d(jac(seen.copy())))
    first = True
    while True:
        g = g.astype(np.float64)
        try:
            setulb(m, x, lower, upper, nbd, f, g, 0.0, 0.0, wa, iwa, task, lsave, isave, dsave,
                   maxls, ln_task)
        except TypeError:  # pragma: no cover - another scipy's signature, nothing done yet
            if first:
                _SETULB = False
                return None
            raise
        first = False
        if task[0] == 3:
            if not np.array_equal(x, seen):
                seen = x.copy()
                cached = (fun(seen.copy()), np.atleast_1d(jac(seen.copy())))
            f, g = cached
        elif task[0] != 1:
            break
    return x, status_messages[task[0]] + ": " + task_messages[task[1]]


def minimize_budgeted(fun_batch, x0, *, maxfun: int = 200, lower: float = -1.0,
                      upper: float = 1.0, maxcor: int = 10, eps: float = 1e-8,
                      fast: bool = True) -> MinimizeResult:
    """Minimise fun_batch over the box [lower, upper]^d from x0 with at most `maxfun` evaluations.

    fun_batch: callable (q, d) float64 -> (q,) float64, each row evaluated independently (a row's
    value must not depend on the other rows). x0: (d,) start point (clipped to the box).
    """
    x0 = np.clip(np.asarray(x0, dtype=np.float64).reshape(-1), lower, upper)
    d = x0.size
    lb, ub = np.full(d, float(lower)), np.full(d, float(upper))
    state = {"count": 0, "requests": 0, "last": x0, "g": None}
    diag = np.arange(d)
    # fd_steps reduces to +-eps when eps exceeds every coordinate's rounding and the box is wide
    simple_steps = 0 < 2 * eps <= upper - lower and eps > 4e-16 * max(abs(lower), abs(upper))

    def fun_fast(x):  # x: scipy's private copy
        count = state["count"]
        if count + 1 > maxfun:
            raise _BudgetExhausted
        if count + 1 + d <= maxfun:  # f and its finite differences in one batch
            h = np.where(x + eps > ub, -eps, eps) if simple_steps else fd_steps(x, lb, ub, eps)
            xh = x + h
            pts = np.repeat(x[None], d + 1, axis=0)
            pts[diag + 1, diag] = xh
            values = fun_batch(pts)
            f0 = values[0]
            state["g"] = (values[1:] - f0) / (xh - x)
        else:
            f0 = fun_batch(x[None])[0]
            state["g"] = None
        state["count"] = count + 1
        state["requests"] += 1
        state["last"] = x
        state["f"] = f0
        return f0

    def jac_fast(x):  # scipy always asks the gradient right after f at the same point
        if state["count"] + d > maxfun:
            raise _BudgetExhausted
        if state["g"] is None or not (x == state["last"]).all():  # pragma: no cover
            raise RuntimeError("L-BFGS-B asked a gradient without its function value")
        state["count"] += d
        return state["g"]

    def fun_plain(x):
        count = state["count"]
        if count + 1 > maxfun:
            raise _BudgetExhausted
        if count % (d + 1) == 0:  # scipy asks f(x) then the d finite-difference points
            state["last"] = x.copy()
            state["requests"] += 1
        state["count"] = count + 1
        return fun_batch(x[None])[0]

    options = {"maxfun": maxfun, "ftol": 0.0, "gtol": 0.0, "maxcor": maxcor, "eps": eps}
    bounds = list(zip(lb, ub, strict=True))
    with one_blas_thread():
        try:
            out = _drive_setulb(fun_fast, jac_fast, x0, lb, ub, maxcor) if fast else None
            if out is not None:
                x, stop = out
            elif fast:
                res = minimize(fun_fast, x0, jac=jac_fast, method="L-BFGS-B", bounds=bounds,
                               options=options)
                x, stop = res.x, str(res.message)
            else:
                res = minimize(fun_plain, x0, method="L-BFGS-B", bounds=bounds,
                               options=options)
                x, stop = res.x, str(res.message)
        except _BudgetExhausted:
            x, stop = state["last"], "budget"
    return MinimizeResult(np.clip(x, lower, upper), state["count"], state["requests"], stop)
