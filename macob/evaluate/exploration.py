"""The exploration measure of Table I (spec 5.1): distinct cells of a regular grid reached.

Each dimension of [low, high] is cut into `bins` equal bins; a value's bin is
int((v - low) / width), clipped to 0..bins-1. The original code uses [-2, 2] with 10 bins on
the 6-D spaces of magnetic1 and hookloop1, so only bins 1..8 can be hit by values in
[-1.5, 1.5]; pass low=-1.5, high=1.5 for the paper text's grid.
"""

from __future__ import annotations

import numpy as np

TABLE_SPACES = ("magnetic1", "hookloop1")


def cell_codes(
    points: np.ndarray, low: float = -2.0, high: float = 2.0, bins: int = 10
) -> np.ndarray:
    """One integer per point naming its grid cell, (n,); points (n, d)."""
    points = np.asarray(points, dtype=float)
    if points.ndim != 2:
        raise ValueError(f"points must have shape (n, d), got {points.shape}")
    finite = np.isfinite(points).all(axis=1)
    if not finite.all():
        raise ValueError(
            f"points must be finite: row {int(np.argmin(finite))} holds NaN or inf "
            f"({int((~finite).sum())} of {len(points)} rows)"
        )
    if not high > low or bins < 1:
        raise ValueError(f"need high > low and bins >= 1, got low={low}, high={high}, bins={bins}")
    index = np.clip(((points - low) / ((high - low) / bins)).astype(np.int64), 0, bins - 1)
    if bins ** points.shape[1] < 2**62:
        return index @ (bins ** np.arange(points.shape[1], dtype=np.int64))
    return np.unique(index, axis=0, return_inverse=True)[1].ravel()


def exploration_cells(
    points: np.ndarray, low: float = -2.0, high: float = 2.0, bins: int = 10
) -> int:
    """Number of distinct grid cells visited by points (n, d), finite (NaN rows are refused:
    they are in no cell)."""
    if len(points) == 0:
        return 0
    return int(np.unique(cell_codes(points, low, high, bins)).size)


def exploration_curve(
    points: np.ndarray, low: float = -2.0, high: float = 2.0, bins: int = 10
) -> np.ndarray:
    """Distinct cells visited after each iteration, (n,) non-decreasing."""
    codes = cell_codes(points, low, high, bins)
    _, first = np.unique(codes, return_index=True)
    new = np.zeros(len(codes), dtype=np.int64)
    new[first] = 1
    return np.cumsum(new)
