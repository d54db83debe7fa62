"""Deduplicated insertion of float64 rows into a growing index's arrays (numba kernels).

A `GrowingIndex` stores each distinct row (a *unique*, numbered in order of first insertion) once,
with its number of copies and a linked list of its insertion indices. Its hash table is an int32
array of slots (-1 = empty, else a unique's number) of power-of-two size, at most half full,
probed linearly from the row's hash. Rows are compared bit for bit, which is exact equality since
the index stores no -0.0 and no NaN.

`add_rows` inserts a batch in row order and `rehash` rebuilds a table; both are plain loops
compiled by numba (cached on disk). Their Python bodies (`add_rows.py_func`, `rehash.py_func`)
are the readable reference and give the same results: the hash is computed on 31-bit values, so
Python's unbounded integers and numba's wrapping int64 agree.
"""

from __future__ import annotations

import numba
import numpy as np

__all__ = ["add_rows", "rehash", "table_size"]

_LOW31 = 0x7FFFFFFF


@numba.njit(cache=True)
def row_hash(bits: np.ndarray) -> int:
    """Hash of one row's float64 bits, viewed as (dim,) int64: a non-negative 48-bit integer."""
    h = 0
    for c in range(len(bits)):
        w = int(bits[c])
        h = (h * 31 + (w ^ (w >> 32))) & _LOW31  # only the low 31 bits matter: no overflow
    h = (h * 0x9E3779B1) & 0xFFFFFFFFFFFF
    return h ^ (h >> 17)


def table_size(n_unique: int) -> int:
    """Slots for n_unique distinct rows: the smallest power of two >= max(64, 2 n_unique)."""
    size = 64
    while size < 2 * n_unique:
        size *= 2
    return size


@numba.njit(cache=True)
def rehash(points: np.ndarray, n_unique: int, slots: np.ndarray) -> None:
    """Fill `slots` (size a power of two, >= 2 n_unique, all -1) with uniques 0 .. n_unique - 1,
    whose rows are points[:n_unique] (C-contiguous (cap, dim) float64)."""
    mask = len(slots) - 1
    bits = points.view(np.int64)
    for u in range(n_unique):
        h = row_hash(bits[u]) & mask
        while slots[h] >= 0:
            h = (h + 1) & mask
        slots[h] = u


@numba.njit(cache=True)
def add_rows(
    x: np.ndarray,
    points: np.ndarray,
    n_unique: int,
    slots: np.ndarray,
    count: np.ndarray,
    first: np.ndarray,
    last: np.ndarray,
    nxt: np.ndarray,
    uid: np.ndarray,
    n: int,
) -> tuple[int, int]:
    """Insert the rows x (m, dim) (C-contiguous float64) as insertions n .. n + m - 1.

    points (cap, dim): the uniques' rows; count, first, last (cap,): copies, first and last
    insertion of each unique; nxt, uid (cap_n,): next insertion of the same unique (-1: none,
    the arrays' fill) and unique of each insertion. The caller reserves room for n + m
    insertions and n_unique + m uniques, and a table of at least 2 (n_unique + m) slots.
    A new row becomes unique n_unique, n_unique + 1, ... in order of first occurrence. Returns
    (the new number of uniques, the largest count of a unique touched).
    """
    mask = len(slots) - 1
    dim = x.shape[1]
    xbits = x.view(np.int64)
    pbits = points.view(np.int64)
    top = 0
    for r in range(len(x)):
        h = row_hash(xbits[r]) & mask
        u = slots[h]
        while u >= 0:
            same = True
            for c in range(dim):
                if pbits[u, c] != xbits[r, c]:
                    same = False
                    break
            if same:
                break
            h = (h + 1) & mask
            u = slots[h]
        i = n + r
        if u < 0:
            u = n_unique
            n_unique += 1
            points[u] = x[r]
            slots[h] = u
            count[u] = 0
            first[u] = i
        else:
            nxt[last[u]] = i
        count[u] += 1
        last[u] = i
        uid[i] = u
        top = max(top, count[u])
    return n_unique, top
