"""What the statistics of a study use of one condition: per trial, its cells and its errors.

`ConditionSample` is built from a sweep's trials (`macob.report`) or from a report's committed
files (trials.csv and goal_errors.npz), so that the tables and tests of a committed study can be
recomputed by anyone from what is committed:

    cells         (trials, 2) int: cells reached in each Table I space (magnetic1, hookloop1)
    trial_errors  {model: (trials,) float}: each trial's median competence error (arm lengths)
                  over its spaces and goals at the last checkpoint
    errors        {model: (trials, spaces * goals) float32} at the last checkpoint, or None where
                  the per-goal errors are not committed (then no pooled Table II value exists)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from macob.conditions import Condition


@dataclass(frozen=True)
class ConditionSample:
    """One condition's per-trial values (module docstring), in trial order."""

    condition: Condition
    cells: np.ndarray
    trial_errors: dict[str, np.ndarray]
    errors: dict[str, np.ndarray] | None = None

    @property
    def trials(self) -> int:
        return len(self.cells)

    def pooled_cells(self) -> np.ndarray:
        """Cells of every trial and space, (trials * 2,) in trial order (Table I's sample)."""
        return np.asarray(self.cells).ravel()

    def trial_cells(self) -> np.ndarray:
        """Each trial's mean cells over its two spaces, (trials,): its Table I value."""
        return np.asarray(self.cells, dtype=float).mean(axis=1)

    def pooled_errors(self, model: str) -> np.ndarray | None:
        """Every trial's errors of `model` over spaces and goals, (trials * spaces * goals,), or
        None where the per-goal errors are not committed."""
        return None if self.errors is None else np.asarray(self.errors[model]).ravel()

    def per_trial(self, model: str | None) -> np.ndarray:
        """The trial-level value of Table I (model None: mean cells) or Table II (median error
        of `model`), (trials,)."""
        return (
            self.trial_cells()
            if model is None
            else np.asarray(self.trial_errors[model], dtype=float)
        )

    def pooled(self, model: str | None) -> np.ndarray | None:
        """The pooled sample of the paper's test: cells (Table I) or errors of `model`."""
        return self.pooled_cells() if model is None else self.pooled_errors(model)

    def by_trial(self, model: str | None) -> np.ndarray | None:
        """The pooled values grouped by trial, (trials, k): what a cluster bootstrap
        resamples; None where the per-goal errors are not committed."""
        if model is None:
            return np.asarray(self.cells, dtype=float)
        return None if self.errors is None else np.asarray(self.errors[model], dtype=float)
