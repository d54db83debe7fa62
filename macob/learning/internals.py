"""The private numpy / scipy routines macob calls, each checked against the public path first.

* `eigh(a)`: numpy's LAPACK gufunc `numpy.linalg._umath_linalg.eigh_lo`, the routine
  `numpy.linalg.eigh` calls, without the wrapper's argument checks and error-state context (the
  LWLR regression makes thousands of small decompositions per inverse);
* `setulb_driver()`: scipy's L-BFGS-B step routine `scipy.optimize._lbfgsb.setulb` (the
  signature of scipy >= 1.15) with the status messages of `scipy.optimize._lbfgsb_py`, driven by
  the loop of scipy's `_minimize_lbfgsb` without its per-call bookkeeping
  (`macob.learning.lbfgs` uses it for its "private" driver).

No other module imports a private numpy or scipy name. Each routine is checked once per process,
at its first use, on a small case against the public function: `eigh_lo` must give
`numpy.linalg.eigh`'s results bit for bit, the L-BFGS-B loop must evaluate exactly the points
`scipy.optimize.minimize(method="L-BFGS-B")` evaluates, in the same order. A routine that is
absent, raises, or answers otherwise (another numpy or scipy) is not used: `eigh` then calls
`numpy.linalg.eigh`, and `setulb_driver()` returns None (the caller runs the public driver, or
says in one line that the private one is unusable).
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from types import ModuleType
from typing import Any

import numpy as np
from scipy.optimize import minimize

__all__ = ["Evaluate", "SetulbDriver", "eigh", "setulb_driver"]

_numpy_linalg: ModuleType | None
try:  # private names: their absence (another numpy or scipy) selects the public path
    import numpy.linalg._umath_linalg as _numpy_linalg
except ImportError:  # pragma: no cover
    _numpy_linalg = None
try:  # (scipy has no type stubs: these are Any to mypy)
    import scipy.optimize._lbfgsb as _scipy_lbfgsb
    import scipy.optimize._lbfgsb_py as _scipy_lbfgsb_py
except ImportError:  # pragma: no cover
    _scipy_lbfgsb = _scipy_lbfgsb_py = None

Evaluate = Callable[[np.ndarray], tuple[float, np.ndarray]]
"""f and its gradient (d,) at a point x (d,) that nobody modifies afterwards; it may raise to
stop the run (the exception reaches the driver's caller)."""
SetulbDriver = Callable[[Evaluate, np.ndarray, np.ndarray, np.ndarray, int], tuple[np.ndarray, str]]
"""(evaluate, x0 (d,), lower (d,), upper (d,), maxcor) -> (final x (d,), scipy's message)."""

_CHECK_EVALUATIONS = 25  # points compared by the L-BFGS-B check


def _eigh_lo() -> Callable[..., Any] | None:
    """numpy's private `eigh_lo` gufunc, or None when this numpy has none."""
    return getattr(_numpy_linalg, "eigh_lo", None)


@functools.cache
def _checked_eigh_lo() -> Callable[..., Any] | None:
    """`_eigh_lo()` when it gives `numpy.linalg.eigh`'s results bit for bit on a few stacks of
    symmetric matrices (graded, rank-deficient, single), else None (checked once)."""
    routine = _eigh_lo()
    if routine is None:
        return None
    rng = np.random.default_rng(0)
    for r, q, rank in ((6, 4, 6), (6, 4, 2), (3, 1, 3), (1, 2, 1)):
        x = rng.normal(size=(q, r, rank)) * np.logspace(0, -6, r)[:, None]
        for a in (x @ x.transpose(0, 2, 1), (x @ x.transpose(0, 2, 1))[0]):
            try:
                lam, u = routine(a, signature="d->dd")
            except Exception:  # noqa: BLE001 - any failure of a private routine: do not use it
                return None
            public = np.linalg.eigh(a)
            if not (np.array_equal(lam, public[0]) and np.array_equal(u, public[1])):
                return None
    return routine


def eigh(a: np.ndarray, direct: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """`numpy.linalg.eigh(a)` of a float64 stack (..., r, r) of symmetric matrices: (ascending
    eigenvalues (..., r), eigenvectors (..., r, r)), bit for bit.

    direct: call numpy's LAPACK gufunc itself when it passed its check (module docstring); a
    result with a NaN eigenvalue (LAPACK did not converge) is recomputed by `numpy.linalg.eigh`,
    which then raises its LinAlgError. direct=False calls `numpy.linalg.eigh` itself.
    """
    routine = _checked_eigh_lo() if direct else None
    if routine is not None:
        lam, u = routine(a, signature="d->dd")
        if not np.isnan(lam).any():
            return lam, u
    lam, u = np.linalg.eigh(a)
    return lam, u


def _setulb_routine() -> tuple[Callable[..., Any], Any, Any] | None:
    """(setulb, status messages, task messages) from scipy's private L-BFGS-B modules, or None
    when this scipy has no such names (their signature is checked by `setulb_driver`)."""
    setulb = getattr(_scipy_lbfgsb, "setulb", None)
    status = getattr(_scipy_lbfgsb_py, "status_messages", None)
    task = getattr(_scipy_lbfgsb_py, "task_messages", None)
    return None if setulb is None or status is None or task is None else (setulb, status, task)


def _drive_setulb(
    routine: tuple[Callable[..., Any], Any, Any],
    evaluate: Evaluate,
    x0: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    maxcor: int,
    maxls: int = 20,
) -> tuple[np.ndarray, str]:
    """The loop of scipy's `_minimize_lbfgsb` for finite bounds, ftol = gtol = 0 and a callable
    gradient, without the `ScalarFunction` bookkeeping: (x, message).

    Same calls in the same order: f and the gradient at x0, then at every "FG" request whose
    point differs from the last evaluated one, on a copy of the point.
    """
    setulb, status_messages, task_messages = routine
    n, m = x0.size, maxcor
    nbd = np.full(n, 2, dtype=np.int32)  # lower and upper bounds
    x = np.array(x0, dtype=np.float64)
    f: Any = np.array(0.0, dtype=np.float64)  # then the objective's float
    g = np.zeros(n, dtype=np.float64)
    wa = np.zeros(2 * m * n + 5 * n + 11 * m * m + 8 * m, dtype=np.float64)
    iwa = np.zeros(3 * n, dtype=np.int32)
    task = np.zeros(2, dtype=np.int32)
    ln_task = np.zeros(2, dtype=np.int32)
    lsave = np.zeros(4, dtype=np.int32)
    isave = np.zeros(44, dtype=np.int32)
    dsave = np.zeros(29, dtype=np.float64)
    seen = x.copy()  # ScalarFunction evaluates f and the gradient at x0 when it is built
    cached = evaluate(seen)
    while True:
        g = g.astype(np.float64)  # a fresh copy, as scipy's loop hands setulb
        setulb(
            m,
            x,
            lower,
            upper,
            nbd,
            f,
            g,
            0.0,
            0.0,
            wa,
            iwa,
            task,
            lsave,
            isave,
            dsave,
            maxls,
            ln_task,
        )
        if task[0] == 3:
            if not (x == seen).all():
                seen = x.copy()
                cached = evaluate(seen)
            f, g = cached
        elif task[0] != 1:
            break
    return x, status_messages[task[0]] + ": " + task_messages[task[1]]


class _Enough(Exception):
    pass


def _recording(points: list[np.ndarray]) -> Evaluate:
    """The check problem's f and gradient, recording each point (at most _CHECK_EVALUATIONS):
    a smooth function on R^3 whose minimum over the box [-1, 1]^3 lies on its edge."""
    centre, weight = np.array([0.3, -0.7, 1.4]), np.array([1.0, 4.0, 0.5])

    def evaluate(x: np.ndarray) -> tuple[float, np.ndarray]:
        if len(points) == _CHECK_EVALUATIONS:
            raise _Enough
        points.append(x.copy())
        f = float(((x - centre) ** 2 * weight).sum() + np.sin(3.0 * x[0]) * x[1])
        g = 2.0 * (x - centre) * weight + np.array(
            [3.0 * np.cos(3.0 * x[0]) * x[1], np.sin(3.0 * x[0]), 0.0]
        )
        return f, g

    return evaluate


def _agrees_with_public(drive: SetulbDriver) -> bool:
    """Whether `drive` evaluates the points `scipy.optimize.minimize` evaluates, in order, and
    ends where it ends, on the check problem."""
    x0, lower, upper = np.array([0.5, 0.5, -0.5]), np.full(3, -1.0), np.full(3, 1.0)
    ours: list[np.ndarray] = []
    theirs: list[np.ndarray] = []
    try:
        x_ours: np.ndarray | None = drive(_recording(ours), x0, lower, upper, 10)[0]
    except _Enough:
        x_ours = None
    options = {"ftol": 0.0, "gtol": 0.0, "maxcor": 10, "maxfun": 10**6, "maxiter": 10**6}
    try:
        x_theirs: np.ndarray | None = minimize(
            _recording(theirs),
            x0,
            jac=True,
            method="L-BFGS-B",
            options=options,
            bounds=list(zip(lower, upper, strict=True)),
        ).x
    except _Enough:
        x_theirs = None
    if (x_ours is None) != (x_theirs is None) or len(ours) != len(theirs):
        return False
    ends = x_ours is None or x_theirs is not None and np.array_equal(x_ours, x_theirs)
    return ends and all(np.array_equal(a, b) for a, b in zip(ours, theirs, strict=True))


@functools.cache
def setulb_driver() -> SetulbDriver | None:
    """The private L-BFGS-B driver (module docstring) when scipy's routine exists, takes the
    signature it uses and passes its check against the public one; None otherwise (checked once
    per process)."""
    routine = _setulb_routine()
    if routine is None:
        return None
    drive = functools.partial(_drive_setulb, routine)
    try:
        usable = _agrees_with_public(drive)
    except Exception:  # noqa: BLE001 - any failure of a private routine: do not use it
        usable = False
    return drive if usable else None
