"""The shape-and-finiteness check of array arguments, shared by environments and models."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike


def finite_array(x: ArrayLike, dim: int, what: str, ndim: tuple[int, ...] = (1, 2)) -> np.ndarray:
    """x as float64 of shape (dim,) (ndim 1) or (n, dim) (ndim 2), every value finite; not
    copied when it is one already.

    Anything else is a ValueError naming `what`: "<what> must have shape (dim,) or (n, dim), got
    <shape>", "<what> holds a non-finite value at index [i, j]", or "<what> must be real
    numbers" (complex values are refused, not cast to their real part).
    """
    if np.iscomplexobj(x):
        raise ValueError(f"{what} must be real numbers, got complex values")
    x = np.asarray(x, dtype=np.float64)
    if x.ndim not in ndim or x.shape[-1] != dim:
        shapes = " or ".join(f"({dim},)" if n == 1 else f"(n, {dim})" for n in ndim)
        raise ValueError(f"{what} must have shape {shapes}, got {x.shape}")
    if not np.isfinite(x).all():
        bad = np.argwhere(~np.isfinite(x))[0].tolist()
        raise ValueError(f"{what} holds a non-finite value at index {bad}")
    return x
