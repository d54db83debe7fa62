"""The k best of a query's candidates, ties and duplicate points included (`GrowingIndex`).

A `GrowingIndex` stores each distinct point (a *unique*) once: `first`, `count` (per unique) are
its first insertion index and its number of copies, `nxt` (per insertion) the next insertion of
the same unique (-1: none). The answer of a query is ordered by (distance, insertion index), as
brute force over every insertion would order it: equal distances go to the lowest insertion
index, and a unique stored c times supplies up to c entries, its insertions in order.
`select` picks the k best entries among candidate uniques at exact distances and says whether
they are certainly the answer (the k-th distance strictly below the bound of the others).
"""

from __future__ import annotations

import numpy as np

__all__ = ["NO_UID", "select"]

NO_UID = np.int64(np.iinfo(np.int64).max)  # no unique: larger than every real one


def select(
    u: np.ndarray,
    d: np.ndarray,
    bound: np.ndarray,
    k: int,
    first: np.ndarray,
    count: np.ndarray,
    nxt: np.ndarray,
    max_count: int,
    uid_sorted: bool = False,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The k best entries among candidate uniques u (r, c) at exact distances d (r, c).

    first, count, nxt, max_count: the index's arrays (module docstring) and its largest count.
    uid_sorted: every row of u is increasing (then a stable sort by distance suffices).
    Returns (dist (r, k), insertion indices (r, k), ok (r,)); ok is False where the k-th distance
    is not strictly below `bound` (r,) (then a point outside the candidates could belong to the
    answer).
    """
    r, c = u.shape
    if k == 1:
        dmin = d.min(axis=1)
        umin = np.where(d == dmin[:, None], u, NO_UID).min(axis=1)
        return dmin[:, None], first[umin][:, None], dmin < bound
    if uid_sorted:
        order = np.argsort(d, axis=1, kind="stable")
        us = u[0][order] if u.strides[0] == 0 else np.take_along_axis(u, order, axis=1)
    else:
        order = np.lexsort((u, d))
        us = np.take_along_axis(u, order, axis=1)
    dsrt = np.take_along_axis(d, order, axis=1)
    if c >= k:
        if max_count == 1:
            return dsrt[:, :k], first[us[:, :k]], dsrt[:, k - 1] < bound
        simple = (count[us[:, :k]] == 1).all(axis=1)
    else:
        simple = np.zeros(r, dtype=bool)
    if simple.all():
        return dsrt[:, :k], first[us[:, :k]], dsrt[:, k - 1] < bound
    dist = np.empty((r, k))
    idx = np.empty((r, k), dtype=np.int64)
    if simple.any():
        dist[simple] = dsrt[simple, :k]
        idx[simple] = first[us[simple, :k]]
    g = ~simple
    dist[g], idx[g] = _expand(us[g], dsrt[g], k, first, count, nxt)
    return dist, idx, dist[:, k - 1] < bound


def _expand(
    us: np.ndarray, ds: np.ndarray, k: int, first: np.ndarray, count: np.ndarray, nxt: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Top-k (distance, insertion index) entries of the candidates us (g, c), sorted by
    distance ds (g, c), counting every copy of each candidate."""
    g, c = us.shape
    cnt = np.minimum(count[us], k)
    ins = np.full((g, c, k), NO_UID, dtype=np.int64)
    cur = first[us].astype(np.int64)
    ins[..., 0] = cur
    for j in range(1, k):
        valid = cnt > j
        if not valid.any():
            break
        cur = np.where(valid, nxt[np.where(valid, cur, 0)], 0)
        ins[..., j] = np.where(valid, cur, NO_UID)
    dd = np.where(ins != NO_UID, ds[..., None], np.inf).reshape(g, c * k)
    flat = ins.reshape(g, c * k)
    order = np.lexsort((flat, dd))[:, :k]
    return np.take_along_axis(dd, order, axis=1), np.take_along_axis(flat, order, axis=1)
