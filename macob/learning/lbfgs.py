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
  sees bit-identical values to the plain path. The iterations are run by one of two drivers
  (`driver`):

  - ``"private"``: scipy's own `setulb` step routine (the signature of scipy >= 1.15), driven by
    the loop of scipy's `_minimize_lbfgsb` without its per-call bookkeeping
    (`macob.learning.internals.setulb_driver`);
  - ``"public"``: `scipy.optimize.minimize(method="L-BFGS-B", jac=...)` with the same budget;
  - ``"auto"`` (default): "private" when that routine exists and, on a small test problem run
    once per process, evaluates exactly the points of the public driver; "public" otherwise
    (another scipy whose private routine is missing, has another signature or behaves
    differently).

* ``fast=False``: the plain path, `scipy.optimize.minimize` with its own finite differences, one
  call per point.

The budget: each f-and-gradient request costs 1 + d evaluations, f(x) and the d
finite-difference points; the first request that does not fit in what is left of `maxfun` stops
the run (inside scipy, by an exception that is caught), so at most `maxfun` evaluations are made.
The result is then the point of that last request, the line-search trial point the original
returns (spec 3.6); its f alone, which nothing would use, is not evaluated. A deviation from
scipy 0.15.1, which the spec allows: that version checked the count only before each f+g request
(up to 208 evaluations for maxfun = 200). A run that stops by itself (no decrease, zero
projected gradient, line-search failure) returns scipy's final iterate. The point is clipped to
the bounds (iterates stay inside them anyway).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike
from scipy.optimize import minimize

from macob.learning._blas import one_blas_thread
from macob.learning.internals import setulb_driver

__all__ = ["DRIVERS", "MinimizeResult", "fd_steps", "minimize_budgeted", "private_driver_usable"]

DRIVERS = ("auto", "private", "public")
Objective = Callable[[np.ndarray], np.ndarray]  # (q, d) float64 -> (q,) float64, row by row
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


class _Budgeted:
    """The batched objective of the fast path with its evaluation count (module docstring).

    `evaluate(x)` -> (f, gradient) at a point x (d,) that nobody modifies afterwards, or
    _BudgetExhausted when the budget has no room left for both (x is then `last`).
    """

    def __init__(
        self,
        fun_batch: Objective,
        x0: np.ndarray,
        lower: np.ndarray,
        upper: np.ndarray,
        maxfun: int,
        eps: float,
    ) -> None:
        self.fun_batch, self.maxfun, self.eps = fun_batch, maxfun, eps
        self.lower, self.upper = lower, upper
        self.d = d = x0.size
        self.count = self.requests = 0
        self.last = x0
        self.diag = np.arange(1, d + 1) * d + np.arange(d)  # flat positions of (i + 1, i)
        # fd_steps reduces to +-eps when eps exceeds every coordinate's rounding and the box is
        # wide
        lo, hi = float(lower.min()), float(upper.max())
        self.simple = 0 < 2 * eps <= float((upper - lower).min()) and eps > 4e-16 * max(
            abs(lo), abs(hi)
        )

    def evaluate(self, x: np.ndarray) -> tuple[float, np.ndarray]:
        count, d = self.count, self.d
        if count + 1 > self.maxfun:
            raise _BudgetExhausted
        self.last = x
        self.requests += 1
        if count + 1 + d > self.maxfun:
            raise _BudgetExhausted
        eps = self.eps
        h = (
            np.where(x + eps > self.upper, -eps, eps)
            if self.simple
            else fd_steps(x, self.lower, self.upper, eps)
        )
        xh = x + h
        pts = np.empty((d + 1, d))
        pts[:] = x
        pts.flat[self.diag] = xh
        values = self.fun_batch(pts)
        f0 = values[0]
        self.count = count + 1 + d
        return f0, (values[1:] - f0) / (xh - x)


def private_driver_usable() -> bool:
    """Whether scipy's private L-BFGS-B routine passed its check
    (`macob.learning.internals.setulb_driver`, run once per process)."""
    return setulb_driver() is not None


def minimize_budgeted(
    fun_batch: Objective,
    x0: ArrayLike,
    *,
    maxfun: int = 200,
    lower: float = -1.0,
    upper: float = 1.0,
    maxcor: int = 10,
    eps: float = 1e-8,
    fast: bool = True,
    driver: str = "auto",
) -> MinimizeResult:
    """Minimise fun_batch over the box [lower, upper]^d from x0 with at most `maxfun` evaluations.

    fun_batch: callable (q, d) float64 -> (q,) float64, each row evaluated independently (a row's
    value must not depend on the other rows). x0: (d,) start point (clipped to the box).
    driver: who runs the fast path's iterations, one of `DRIVERS` (module docstring).
    """
    if driver not in DRIVERS:
        raise ValueError(f"minimize_budgeted: driver must be one of {DRIVERS}, got {driver!r}")
    x0 = np.clip(np.asarray(x0, dtype=np.float64).reshape(-1), lower, upper)
    d = x0.size
    lb, ub = np.full(d, float(lower)), np.full(d, float(upper))
    budget = _Budgeted(fun_batch, x0, lb, ub, maxfun, eps)
    drive = setulb_driver() if fast and driver != "public" else None
    if fast and driver == "private" and drive is None:
        raise ValueError(
            "minimize_budgeted: scipy's private L-BFGS-B routine is not usable "
            "with this scipy; use driver='auto' or 'public'"
        )
    with one_blas_thread():
        try:
            if drive is not None:
                x, stop = drive(budget.evaluate, x0, lb, ub, maxcor)
            else:
                x, stop = _public(budget, fun_batch, x0, lb, ub, maxfun, maxcor, eps, fast)
        except _BudgetExhausted:
            x, stop = budget.last, "budget"
    return MinimizeResult(np.clip(x, lower, upper), budget.count, budget.requests, stop)


def _public(
    budget: _Budgeted,
    fun_batch: Objective,
    x0: np.ndarray,
    lb: np.ndarray,
    ub: np.ndarray,
    maxfun: int,
    maxcor: int,
    eps: float,
    fast: bool,
) -> tuple[np.ndarray, str]:
    """The run through `scipy.optimize.minimize`: with the batched gradient (fast) or scipy's own
    finite differences (plain), the count kept by `budget` either way. Returns (x, message)."""
    options = {
        "maxfun": maxfun,
        "maxiter": maxfun,
        "ftol": 0.0,
        "gtol": 0.0,
        "maxcor": maxcor,
        "eps": eps,
    }
    bounds = list(zip(lb, ub, strict=True))
    if fast:
        gradient: dict[str, np.ndarray] = {}

        def fun(x: np.ndarray) -> float:
            f, gradient["g"] = budget.evaluate(x.copy())
            return f

        def jac(x: np.ndarray) -> np.ndarray:  # asked right after f, at the same point
            if not (x == budget.last).all():
                raise RuntimeError("L-BFGS-B asked a gradient without its function value")
            return gradient["g"]

        res = minimize(fun, x0, jac=jac, method="L-BFGS-B", bounds=bounds, options=options)
        return res.x, str(res.message)
    d = x0.size

    def fun_plain(x: np.ndarray) -> float:  # scipy asks f(x), then its d finite-difference points
        count = budget.count
        if count + 1 > maxfun:
            raise _BudgetExhausted
        if count % (d + 1) == 0:
            budget.last = x.copy()
            budget.requests += 1
            if count + 1 + d > maxfun:
                raise _BudgetExhausted
        budget.count = count + 1
        return fun_batch(x[None])[0]

    res = minimize(fun_plain, x0, method="L-BFGS-B", bounds=bounds, options=options)
    return res.x, str(res.message)
