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
  k x k Gram matrix Z Z^T by its eigen-decomposition with the same cutoff (Z^T Z and Z Z^T have
  the same non-zero eigenvalues), neighbours of weight 0 left out. About 2.5 times cheaper.
* ``"pinv"``: the literal formula in Explauto's order of operations,
  (1, m_q) ((pinv(Z^T Z) Z^T) (W Y)), with `numpy.linalg.pinv` (SVD, rcond 1e-15).

The two are the same function in exact arithmetic, but not in float64. The weights span up to
ten decades, so Z^T Z has eigenvalues near the 1e-15 cutoff, known only to rounding noise, and
forming pinv(Z^T Z) explicitly amplifies that noise. On clustered (goal-babbling) data the two
predictions differ by more than 1e-6 for 20-45% of queries (1e-3 at the 90th percentile), and
the "gram" inverse is markedly more accurate (median competence error 0.0013 against 0.0033 on
a smooth 12-D -> 2-D map at 20 000 points; equal on uniform data). The original's behaviour,
noise included, is that of "pinv", kept for comparison; "gram" is the default for its speed and
its accuracy (the LWLR rows of the tables may sit slightly below the paper's for that reason).

Every function here is batched over a leading axis and computes each row by the same operations
whatever the batch size, so a row's result does not depend on the rows beside it.
"""

from __future__ import annotations

import numpy as np

__all__ = ["lwlr_predict", "lwlr_weights"]

RCOND = 1e-15


def lwlr_weights(dist: np.ndarray, sigma: float, motor_dim: int) -> np.ndarray:
    """Normalised, thresholded Gaussian weights (spec 3.5 steps 2-3).

    dist: (q, k) neighbour distances. Returns (q, k) float64, each row summing to 1.
    """
    sigma_sq = float(sigma) * float(sigma)
    raw = np.exp(-(dist * dist) / (2.0 * sigma_sq))
    total = raw.sum(axis=1, keepdims=True)
    w = np.divide(raw, total, out=np.zeros_like(raw), where=raw > total * 1e-10 / motor_dim)
    underflow = total[:, 0] == 0.0
    if underflow.any():
        w[underflow] = 1.0 / dist.shape[1]
    return w


def _gram_predict(w, motor_nb, sensory_nb, query):
    """Step 3-4 through the eigen-decomposition of the Gram matrix Z Z^T (see the module
    docstring). Shapes as in `lwlr_predict`, with w (q, k) the final weights."""
    q, k, dm = motor_nb.shape
    wc = w[..., None]
    z = np.empty((q, k, dm + 1))  # Z = W X with X = (1, m)
    z[..., 0] = w
    np.multiply(motor_nb, wc, out=z[..., 1:])
    wy = np.multiply(sensory_nb, wc, out=np.empty(sensory_nb.shape))  # W Y
    xq = np.empty((q, 1, dm + 1))
    xq[:, 0, 0] = 1.0
    xq[:, 0, 1:] = query
    zt = z.transpose(0, 2, 1)
    lam, u = np.linalg.eigh(z @ zt)  # ascending eigenvalues of the (q, k, k) Gram matrix
    inv = np.divide(1.0, lam, out=np.zeros_like(lam), where=lam > RCOND * lam[:, -1:])
    a = ((xq @ zt) @ u) * inv[:, None, :]  # (1, m_q) Z^T U diag(1 / lambda)
    return ((a @ u.transpose(0, 2, 1)) @ wy)[:, 0]


def _pinv(a: np.ndarray) -> np.ndarray:
    """`numpy.linalg.pinv(a)` for a stack of real matrices, default rcond 1e-15: the same
    operations (bit-identical results) without its argument handling."""
    u, s, vt = np.linalg.svd(a, full_matrices=False)
    large = s > RCOND * np.amax(s, axis=-1, keepdims=True)
    s = np.divide(1, s, where=large, out=s)
    s[~large] = 0
    return np.matmul(vt.swapaxes(-1, -2), np.multiply(s[..., None], u.swapaxes(-1, -2)))


def _pinv_predict(w, motor_nb, sensory_nb, query):
    """Steps 3-4 literally, in Explauto's order: B = (pinv(Z^T Z) Z^T) (W Y), (1, m_q) B."""
    q, k, dm = motor_nb.shape
    wc = w[..., None]
    z = np.empty((q, k, dm + 1))  # Z = W X with X = (1, m)
    z[..., 0] = w
    np.multiply(motor_nb, wc, out=z[..., 1:])
    wy = np.multiply(sensory_nb, wc, out=np.empty(sensory_nb.shape))
    xq = np.empty((q, 1, dm + 1))
    xq[:, 0, 0] = 1.0
    xq[:, 0, 1:] = query
    zt = z.transpose(0, 2, 1)
    return (xq @ ((_pinv(zt @ z) @ zt) @ wy))[:, 0]


def lwlr_predict(motor_nb: np.ndarray, sensory_nb: np.ndarray, dist: np.ndarray,
                 query: np.ndarray, sigma: float, method: str = "gram") -> np.ndarray:
    """LWLR predictions at the query motor vectors.

    motor_nb: (q, k, motor_dim) neighbours' motor vectors; sensory_nb: (q, k, sensory_dim) their
    outcomes; dist: (q, k) their distances to the queries; query: (q, motor_dim).
    Returns (q, sensory_dim) float64.
    """
    q, k, dm = motor_nb.shape
    w = lwlr_weights(dist, sigma, dm)
    if method == "pinv":
        return _pinv_predict(w, motor_nb, sensory_nb, query)
    if method != "gram":
        raise ValueError(f"lwlr_predict: method must be 'gram' or 'pinv', got {method!r}")
    # Neighbours of weight exactly 0 only add zero rows and columns to the Gram matrix, i.e. zero
    # eigenvalues, which the cutoff drops: each row is solved on its non-zero neighbours only (an
    # r x r eigen-decomposition; r is often 1-4). Rows sharing one pattern go together.
    nonzero = w > 0
    if nonzero.all():
        return _gram_predict(w, motor_nb, sensory_nb, query)
    if (nonzero == nonzero[0]).all():
        cols = np.flatnonzero(nonzero[0])
        return _gram_predict(w[:, cols], motor_nb[:, cols], sensory_nb[:, cols], query)
    out = np.empty((q, sensory_nb.shape[2]))
    for i in range(q):
        cols = np.flatnonzero(nonzero[i])
        out[i] = _gram_predict(w[i:i + 1, cols], motor_nb[i:i + 1, cols],
                               sensory_nb[i:i + 1, cols], query[i:i + 1])[0]
    return out
