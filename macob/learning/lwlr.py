"""Locally weighted linear regression, batched (spec 3.5).

For a query m_q with its k nearest stored motor vectors m_i at distances d_i and their outcomes
s_i (Explauto's `LWLRForwardModel`):

1. raw weights w_i = exp(-d_i^2 / (2 sigma^2));
2. if sum(w) == 0 (underflow) every weight is 1/k; otherwise w_i / sum(w), and exactly 0 where the
   raw w_i <= sum(w) * 1e-10 / motor_dim;
3. with X_i = (1, m_i), Z = W X and W = diag(w): B = pinv(Z^T Z) Z^T W Y (the weights therefore
   enter squared), `pinv` with numpy's default rcond 1e-15 and no ridge term, i.e. the
   minimum-norm solution over the directions whose eigenvalue of Z^T Z exceeds 1e-15 times the
   largest;
4. prediction (1, m_q) B.

Two evaluations of step 3 are provided:

* ``"gram"`` (default): pinv(Z^T Z) Z^T = Z^T pinv(Z Z^T), the pseudo-inverse taken of the
  k x k Gram matrix Z Z^T = W X X^T W (Z^T Z and Z Z^T have the same non-zero eigenvalues, so
  the same cutoff applies), neighbours of weight 0 left out. Two exact routes to it:

  - *interpolant*: with r <= motor_dim + 1 non-zero neighbours whose rows X_i are linearly
    independent, Z has full row rank, the weighted residual can be made 0, and the minimum-norm
    solution is B = X^T (X X^T)^-1 Y whatever the weights: the minimum-norm affine interpolant of
    those neighbours. It holds while the cutoff removes nothing, which is certain when
    lambda_min(X X^T) w_min^2 > 1e-12 lambda_max(X X^T) w_max^2 (a bound on the eigenvalues
    of W X X^T W, kept 1000 times above the 1e-15 cutoff). B depends on the set of non-zero
    neighbours only (given by `ids`) and is computed from the unweighted X X^T in increasing
    id, so a row's result does not depend on the rows beside it. `interpolant_near` decides the
    route of a point and its finite-difference points from the point's own neighbours (the
    others lie within 1e-8: the same neighbours and nearly the same weights), so that such
    a request of the L-BFGS-B inverse costs one neighbour search and at most one r x r
    eigen-decomposition instead of 13 of each, and its finite-difference gradient is exact to
    rounding. About 3 requests in 4 take it in a goal-babbling trial.
  - *weighted Gram*: every other row (far, graded weights whose smallest eigenvalues meet the
    cutoff; more than motor_dim + 1 neighbours; no `ids`) takes the eigen-decomposition of its
    own W X X^T W with the cutoff.
* ``"pinv"``: the literal formula in Explauto's order of operations,
  (1, m_q) ((pinv(Z^T Z) Z^T) (W Y)), with `numpy.linalg.pinv` (SVD, rcond 1e-15).

These are the same function in exact arithmetic, but not in float64. The weights span up to
ten decades, so Z^T Z has eigenvalues near the 1e-15 cutoff, known only to rounding noise, and
forming pinv(Z^T Z) explicitly amplifies that noise. On clustered (goal-babbling) data the
"pinv" and weighted-Gram predictions differ by more than 1e-6 for 20-45% of queries (1e-3 at
the 90th percentile), and "gram" gives the slightly more accurate inverse: on the hand position
of a 12-joint planar arm (joint angles pi/4 m) learnt from 20 000 clustered commands, goals
reached by perturbed stored commands, the median error is 0.0032 against 0.0037 (mean 0.0083
against 0.0113); on uniform commands the two are equal (0.0039).
The original's behaviour, noise included, is that of "pinv", kept for comparison; "gram" is the
default for its speed and its accuracy (the LWLR rows of the tables may sit slightly below the
paper's for that reason).

Every function here computes each row by the same operations whatever the batch, so a row's
result does not depend on the rows beside it.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from macob.learning.internals import eigh

__all__ = ["interpolant_near", "lwlr_predict", "lwlr_weights"]

RCOND = 1e-15
_MARGIN = 1e3  # the interpolant is used only this far above the cutoff
_NO_ID = np.int64(np.iinfo(np.int64).max)
# an interpolant: (B (motor_dim + 1, sensory_dim) or None, lambda_min, lambda_max)
Interpolant = tuple[np.ndarray | None, float, float]


def _raw_weights(
    dist: np.ndarray, sigma: float, motor_dim: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Spec 3.5 step 2 for dist (q, k): (raw Gaussian weights (q, k), their sums (q, 1), the
    zero thresholds sum * 1e-10 / motor_dim (q, 1))."""
    sigma_sq = float(sigma) * float(sigma)
    raw = np.exp(-(dist * dist) / (2.0 * sigma_sq))
    total = raw.sum(axis=1, keepdims=True)
    return raw, total, total * 1e-10 / motor_dim


def lwlr_weights(dist: np.ndarray, sigma: float, motor_dim: int) -> np.ndarray:
    """Normalised, thresholded Gaussian weights (spec 3.5 steps 2-3).

    dist: (q, k) neighbour distances. Returns (q, k) float64, each row summing to 1.
    """
    raw, total, threshold = _raw_weights(dist, sigma, motor_dim)
    underflow = total[:, 0] == 0.0
    some = underflow.any()
    if some:  # those rows: raw all 0, then weights 1/k
        total = np.where(underflow[:, None], 1.0, total)
    w = raw / total
    w[raw <= threshold] = 0.0
    if some:
        w[underflow] = 1.0 / dist.shape[1]
    return w


def _augmented(query: np.ndarray) -> np.ndarray:
    """(q, 1, motor_dim + 1) rows (1, m_q) of the queries (q, motor_dim)."""
    xq = np.empty((len(query), 1, query.shape[1] + 1))
    xq[:, 0, 0] = 1.0
    xq[:, 0, 1:] = query
    return xq


def _weighted(
    w: np.ndarray, motor_nb: np.ndarray, sensory_nb: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Z = W X with X = (1, m), (q, k, motor_dim + 1), and W Y (q, k, sensory_dim)."""
    q, k, dm = motor_nb.shape
    wc = w[..., None]
    z = np.empty((q, k, dm + 1))
    z[..., 0] = w
    np.multiply(motor_nb, wc, out=z[..., 1:])
    return z, np.multiply(sensory_nb, wc, out=np.empty(sensory_nb.shape))


def _gram_predict(
    w: np.ndarray, motor_nb: np.ndarray, sensory_nb: np.ndarray, query: np.ndarray
) -> np.ndarray:
    """Step 3-4 through the eigen-decomposition of the Gram matrix Z Z^T (see the module
    docstring). Shapes as in `lwlr_predict`, with w (q, k) the final weights."""
    z, wy = _weighted(w, motor_nb, sensory_nb)
    zt = z.transpose(0, 2, 1)
    lam, u = eigh(z @ zt)  # ascending eigenvalues of the (q, k, k) Gram matrix
    inv = np.divide(1.0, lam, out=np.zeros_like(lam), where=lam > RCOND * lam[:, -1:])
    a = ((_augmented(query) @ zt) @ u) * inv[:, None, :]  # (1, m_q) Z^T U diag(1 / lambda)
    return ((a @ u.transpose(0, 2, 1)) @ wy)[:, 0]


def _pinv(a: np.ndarray) -> np.ndarray:
    """`numpy.linalg.pinv(a)` for a stack of real matrices, default rcond 1e-15: the same
    operations (bit-identical results) without its argument handling."""
    u, s, vt = np.linalg.svd(a, full_matrices=False)
    large = s > RCOND * np.amax(s, axis=-1, keepdims=True)
    s = np.divide(1, s, where=large, out=s)
    s[~large] = 0
    return np.matmul(vt.swapaxes(-1, -2), np.multiply(s[..., None], u.swapaxes(-1, -2)))


def _pinv_predict(
    w: np.ndarray, motor_nb: np.ndarray, sensory_nb: np.ndarray, query: np.ndarray
) -> np.ndarray:
    """Steps 3-4 literally, in Explauto's order: B = (pinv(Z^T Z) Z^T) (W Y), (1, m_q) B."""
    z, wy = _weighted(w, motor_nb, sensory_nb)
    zt = z.transpose(0, 2, 1)
    return (_augmented(query) @ ((_pinv(zt @ z) @ zt) @ wy))[:, 0]


def _interpolant(motor_rows: np.ndarray, sensory_rows: np.ndarray) -> Interpolant:
    """The minimum-norm affine interpolant of r neighbours given in increasing id:
    (B (motor_dim + 1, sensory_dim) or None, lambda_min, lambda_max) with lambda the
    eigenvalues of X X^T, X = (1, m); B is None when X X^T is singular."""
    x = _augmented(motor_rows)[:, 0]  # X = (1, m), (r, motor_dim + 1)
    lam, u = eigh(x @ x.T)
    if not lam[0] > 0:
        return None, lam[0], lam[-1]
    return x.T @ ((u / lam) @ (u.T @ sensory_rows)), lam[0], lam[-1]


def _evaluate(beta: np.ndarray, query: np.ndarray) -> np.ndarray:
    """(1, m_q) B for every row of query (q, motor_dim), each row alone."""
    return (_augmented(query) @ beta)[:, 0]


def _certain(
    lam_min: float | np.ndarray,
    lam_max: float | np.ndarray,
    w_min_sq: float | np.ndarray,
    w_max_sq: float | np.ndarray,
    slack: float = 1.0,
) -> Any:
    """The test of the interpolant route (module docstring), `slack` >= 1 times stricter: a bool,
    or a bool array of the arguments' shape."""
    return lam_min * w_min_sq > _MARGIN * RCOND * slack * lam_max * w_max_sq


def _interpolate(
    w: np.ndarray,
    motor_nb: np.ndarray,
    sensory_nb: np.ndarray,
    query: np.ndarray,
    ids: np.ndarray,
    out: np.ndarray,
) -> np.ndarray:
    """The interpolant route of "gram" (module docstring) for the rows where it is certain:
    writes their predictions into `out` (q, sensory_dim) and returns the (q,) mask of those
    rows. w (q, k) final weights; ids (q, k) integer identities of the neighbours."""
    q, k, dm = motor_nb.shape
    done = np.zeros(q, dtype=bool)
    nonzero = w > 0
    count = nonzero.sum(axis=1)
    w_max_sq = w.max(axis=1) ** 2
    w_min_sq = np.where(nonzero, w, np.inf).min(axis=1) ** 2
    # the test needs at least this weight spread (lambda_min <= lambda_max)
    todo = np.flatnonzero(_certain(1.0, 1.0, w_min_sq, w_max_sq) & (count <= dm + 1))
    if not todo.size:
        return done
    # each row's non-zero neighbours' ids in increasing order, the others last: rows with equal
    # keys share their neighbours
    key = np.where(nonzero[todo], np.asarray(ids, dtype=np.int64)[todo], _NO_ID)
    sorted_key = np.sort(key, axis=1)
    while todo.size:
        first = todo[0]
        cols = np.argsort(key[0], kind="stable")[: count[first]]
        same = (sorted_key == sorted_key[0]).all(axis=1)
        if same.all():  # the usual case: one neighbourhood for the whole batch
            group, todo = todo, todo[:0]
        else:
            group, todo, key, sorted_key = todo[same], todo[~same], key[~same], sorted_key[~same]
        beta, lam_min, lam_max = _interpolant(motor_nb[first, cols], sensory_nb[first, cols])
        if beta is None:
            continue
        certain = _certain(lam_min, lam_max, w_min_sq[group], w_max_sq[group])
        if not certain.all():
            if not certain.any():
                continue
            group = group[certain]
        out[group] = _evaluate(beta, query[group])
        done[group] = True
    return done


def interpolant_near(
    query: np.ndarray,
    motor_nb: np.ndarray,
    sensory_nb: np.ndarray,
    dist: np.ndarray,
    ids: np.ndarray,
    gap: float,
    sigma: float,
    cache: dict[tuple[int, ...], Interpolant] | None = None,
) -> tuple[np.ndarray | None, bool]:
    """The "gram" route of points close together, decided from the neighbours of the first.

    query: (q, motor_dim), every row near query[0] (an optimiser's point and its
    finite-difference points); motor_nb (k, motor_dim), sensory_nb (k, sensory_dim), dist (k,)
    sorted and ids (k,): query[0]'s k nearest stored points; gap: every other stored point is at
    least this far from query[0]; cache: a dict keeping interpolants by neighbour set while the
    data does not change.

    Every row has the same neighbours when they are closer to query[0] than the gap allows, and
    weights of the same pattern and nearly the same spread (their distances differ by at most
    |row - query[0]|). Returns (predictions, False) when the interpolant route is then certain
    for every row: `lwlr_predict(..., "gram", ids)` of every row, bit for bit; (None, True) when
    it is certain for none (every row takes the weighted-Gram route); (None, False) otherwise.
    """
    q, dm = query.shape
    off = query - query[0]
    delta = math.sqrt((off * off).sum(axis=1).max()) * (1.0 + _MARGIN * 1e-12) if q > 1 else 0.0
    # the same k nearest points for every row
    if q > 1 and not dist[-1] + 2.0 * delta < gap * (1.0 - _MARGIN * 1e-12):
        return None, False
    raw_rows, totals, thresholds = _raw_weights(dist[None], sigma, dm)
    raw, total, threshold = raw_rows[0], float(totals[0, 0]), float(thresholds[0, 0])
    if not total > 1e-290:
        return None, False
    # a row's raw weights and their sum are within exp(+-slack) of query[0]'s
    two_sigma_sq = 2.0 * float(sigma) * float(sigma)
    far = dist[-1] + delta
    slack = (2.0 * far * delta + delta * delta) / two_sigma_sq + 1e-12 * (
        1.0 + far * far / two_sigma_sq
    )
    if slack > 1.0:  # rows too far apart for the margins to tell anything
        return None, False
    # every raw weight clear of the threshold by the slack, on either side: the same pattern of
    # zero weights in every row (a Python loop: k is small)
    above = threshold * math.exp(2.0 * slack + 1e-12)
    below = threshold * math.exp(-2.0 * slack - 1e-12)
    cols, raw = [], raw.tolist()
    for i, r in enumerate(raw):
        if r > above:
            cols.append(i)
        elif not r < below:
            return None, False
    if len(cols) > dm + 1:
        return None, True
    w = [raw[i] / total for i in cols]
    w_min_sq, w_max_sq = min(w) ** 2, max(w) ** 2
    spread = math.exp(8.0 * slack + 1e-10)  # a row's w_min^2 / w_max^2 within this factor
    if not _certain(spread, 1.0, w_min_sq, w_max_sq):
        return None, True  # too spread for the test in every row
    ids_list = ids.tolist()
    cols.sort(key=ids_list.__getitem__)
    key = tuple(ids_list[i] for i in cols)
    found = cache.get(key) if cache is not None else None
    if found is None:
        found = _interpolant(motor_nb[cols], sensory_nb[cols])
        if cache is not None:
            cache[key] = found
    beta, lam_min, lam_max = found
    if beta is None:
        return None, True
    if _certain(lam_min, lam_max, w_min_sq, w_max_sq, spread):
        return _evaluate(beta, query), False
    return None, not _certain(lam_min * spread, lam_max, w_min_sq, w_max_sq)


def _weighted_gram(
    w: np.ndarray, motor_nb: np.ndarray, sensory_nb: np.ndarray, query: np.ndarray, out: np.ndarray
) -> None:
    """The weighted-Gram route of "gram" for every row, into `out`. Neighbours of weight exactly
    0 only add zero rows and columns to the Gram matrix, i.e. zero eigenvalues, which the cutoff
    drops: each row is solved on its non-zero neighbours only (an r x r eigen-decomposition),
    rows sharing one pattern together."""
    nonzero = w > 0
    if nonzero.all():
        out[:] = _gram_predict(w, motor_nb, sensory_nb, query)
    elif (nonzero == nonzero[0]).all():
        cols = np.flatnonzero(nonzero[0])
        out[:] = _gram_predict(w[:, cols], motor_nb[:, cols], sensory_nb[:, cols], query)
    else:
        for i in range(len(w)):
            cols = np.flatnonzero(nonzero[i])
            out[i] = _gram_predict(
                w[i : i + 1, cols],
                motor_nb[i : i + 1, cols],
                sensory_nb[i : i + 1, cols],
                query[i : i + 1],
            )[0]


def lwlr_predict(
    motor_nb: np.ndarray,
    sensory_nb: np.ndarray,
    dist: np.ndarray,
    query: np.ndarray,
    sigma: float,
    method: str = "gram",
    ids: np.ndarray | None = None,
) -> np.ndarray:
    """LWLR predictions at the query motor vectors.

    motor_nb: (q, k, motor_dim) neighbours' motor vectors; sensory_nb: (q, k, sensory_dim) their
    outcomes; dist: (q, k) their distances to the queries; query: (q, motor_dim); ids: (q, k)
    integer identities of the neighbours (e.g. their insertion indices: equal ids, equal
    points), which let "gram" solve rows sharing a neighbourhood once (module docstring).
    Returns (q, sensory_dim) float64.
    """
    q, k, dm = motor_nb.shape
    w = lwlr_weights(dist, sigma, dm)
    if method == "pinv":
        return _pinv_predict(w, motor_nb, sensory_nb, query)
    if method != "gram":
        raise ValueError(f"lwlr_predict: method must be 'gram' or 'pinv', got {method!r}")
    out = np.empty((q, sensory_nb.shape[2]))
    rows = np.arange(q)
    if ids is not None:
        rows = np.flatnonzero(~_interpolate(w, motor_nb, sensory_nb, query, ids, out))
    if rows.size == q:
        _weighted_gram(w, motor_nb, sensory_nb, query, out)
    elif rows.size:
        part = np.empty((rows.size, out.shape[1]))
        _weighted_gram(w[rows], motor_nb[rows], sensory_nb[rows], query[rows], part)
        out[rows] = part
    return out
