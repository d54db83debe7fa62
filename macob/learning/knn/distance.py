"""The one fixed distance formula of the exact k-NN machinery (`macob.learning.knn.index`).

Every distance an index returns is computed by `distances_to` on the stored float64
coordinates (never taken from a tree or a float32 scan), so a result depends only on the points,
not on how the index found them. `distances_coord_major` is the same formula for differences
laid out coordinate first. `REL` is the relative margin by which a bound computed by other
arithmetic (a tree's, the triangle inequality's) is shrunk before it is compared with these
distances: far larger than the rounding difference between the two.
"""

from __future__ import annotations

import numpy as np

__all__ = ["REL", "distances_coord_major", "distances_to"]

REL = 1e-12


def distances_to(diff: np.ndarray) -> np.ndarray:
    """Euclidean norms of `diff` over its last axis, by the one fixed formula of this module.

    diff: (..., dim) float64 coordinate differences. Returns (...) float64: the squares are added
    in coordinate order with element-wise operations only (no reduction whose summation order
    could depend on the array's shape), then `sqrt` is taken. Identical inputs give bit-identical
    outputs whatever the batch shape.
    """
    sq = diff * diff
    if sq.shape[-1] == 1:
        return np.sqrt(sq[..., 0])
    acc = sq[..., 0] + sq[..., 1]
    for j in range(2, sq.shape[-1]):
        acc += sq[..., j]
    return np.sqrt(acc, out=acc)


def distances_coord_major(diff_t: np.ndarray) -> np.ndarray:
    """`distances_to` for differences laid out coordinate first, (dim, ...): the same
    operations in the same order, so the same values.

    For a C-contiguous block with at least 2 values per coordinate, numpy's reduction over the
    leading axis is exactly the sequential sum (it adds whole coordinate slices in order) and
    saves dim - 2 calls; a lone value would be summed pairwise, so it takes the loop.
    """
    sq = diff_t * diff_t
    if len(sq) == 1:
        return np.sqrt(sq[0])
    if sq[0].size >= 2 and sq.flags.c_contiguous:
        acc = np.add.reduce(sq, axis=0)
    else:
        acc = sq[0] + sq[1]
        for j in range(2, len(sq)):
            acc += sq[j]
    return np.sqrt(acc, out=acc)
