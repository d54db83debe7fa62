"""The ranges of the numbers a user sets, and the checks that refuse a value outside them.

One place for every bound, so that the API, the CLI and conditions files refuse the same values
with the same message, "<name> must be <expected>, got <value>". An integer setting takes an
int (or a numpy integer), never a float or a bool: 10.7 iterations is refused, not truncated.
"""

from __future__ import annotations

import math
import numbers
import operator
from typing import Any

MAX_ITERATIONS = 10_000_000  # 100 x the paper's trials; the arrays are about 17 GB
MAX_TRIALS = 10_000  # per condition
MAX_STUDY_TRIALS = 100_000  # per study (the paper's is 1,400)
MAX_NOISE = 10.0  # stick-angle std, units of pi (1 already spreads the angle over the circle)
MAX_SIGMA_RATIO = 1.0  # exploration noise std / motor range
MAX_RENDER_SIZE = 4096  # pixels, a frame's width or height
MAX_FPS = 240


def check_int(value: Any, name: str, low: int, high: int | None = None) -> int:
    """value as an int in low..high (no upper bound if high is None); else a ValueError."""
    expected = f"an integer >= {low:,}" if high is None else f"an integer in {low:,}..{high:,}"
    if isinstance(value, bool):
        raise ValueError(f"{name} must be {expected}, got {value!r}")
    try:
        number = operator.index(value)
    except TypeError:
        raise ValueError(f"{name} must be {expected}, got {value!r}") from None
    if number < low or (high is not None and number > high):
        raise ValueError(f"{name} must be {expected}, got {number:,}")
    return number


def check_float(value: Any, name: str, low: float, high: float, what: str = "") -> float:
    """value as a finite float in [low, high] (`what` adds its unit to the message)."""
    expected = f"a number in [{low:g}, {high:g}]{f' ({what})' if what else ''}"
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ValueError(f"{name} must be {expected}, got {value!r}")
    number = float(value)
    if not (math.isfinite(number) and low <= number <= high):
        raise ValueError(f"{name} must be {expected}, got {number!r}")
    return number
