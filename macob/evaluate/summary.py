"""One trial's exploration in the Table I spaces, final and along the trial, cached in the trial
directory (`exploration.json`), for the sweep's per-trial line and the report.

    exploration_summary(path)   {"iterations": n, "cells": {space: int}, "x": [...],
                                 "curves": {space: [...]}}
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from macob.atomic import DamagedRecordError, check_object, read_json, write_json
from macob.evaluate.exploration import TABLE_SPACES, exploration_curve
from macob.exploration.store import TrialStore
from macob.layout import layout_of
from macob.scene import load_scene, resolve_scene

EXPLORATION_FILE = "exploration.json"
CURVE_POINTS = 101


def curve_points(iterations: int) -> np.ndarray:
    """Iteration counts (1-based) at which exploration curves are kept: CURVE_POINTS, even."""
    return np.unique(np.linspace(1, iterations, CURVE_POINTS).round().astype(int))


def exploration_summary(path: str | Path) -> dict:
    """Cells reached in the Table I spaces, final and along the trial; cached in the trial dir.

    Returns {"iterations": n, "cells": {space: int}, "x": [...], "curves": {space: [...]}}.
    """
    path = Path(path)
    store = TrialStore(path)
    n = store.state().iterations
    cache = path / EXPLORATION_FILE
    if cache.is_file():
        try:
            cached = read_json(cache, check_object)
        except DamagedRecordError:  # a cache: recomputed below
            cached = {}
        if cached.get("iterations") == n and cached.get("spaces") == list(TABLE_SPACES):
            return cached
    config = store.config()
    layout = layout_of(load_scene(resolve_scene(config["env"], path)))
    stored = store.load(("sensory",))  # {} before the first chunk
    sensory = stored.get("sensory", np.empty((0, config["sensory_dim"])))
    x = curve_points(n) if n else np.array([], dtype=int)
    curves = {s: exploration_curve(layout.project(sensory, s)) for s in TABLE_SPACES}
    summary = {
        "iterations": n,
        "spaces": list(TABLE_SPACES),
        "cells": {s: int(c[-1]) if len(c) else 0 for s, c in curves.items()},
        "x": x.tolist(),
        "curves": {s: c[x - 1].tolist() for s, c in curves.items()},
    }
    write_json(cache, summary)
    return summary
