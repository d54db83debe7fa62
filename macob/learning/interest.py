"""Learning-progress interest of one module (spec 4.3: Explauto's MiscRandomInterest, "local").

On each update with goal s_g and outcome s, the nearest previous goal s'_g (exact, ties to the
earliest) and the outcome s' reached for it give the progress
    code form (default):  I = |D(s_g, s') - D(s_g, s)|
    paper form (Eq. 2):   I = D(s'_g, s') - D(s_g, s)
with D = Euclidean distance / (the diagonal of the module's box, 3 sqrt(d)). The interest is
|p| for the running average p <- p + (I - p) * rate, rate 1/1000. The first update of a module
gives I = 0, and a module whose outcome never changes keeps an interest of exactly 0.
"""

from __future__ import annotations

import math

import numpy as np

from macob.learning.index import GrowingIndex

FORMS = ("code", "paper")


class InterestModel:
    """Running learning progress over one module's goals and outcomes."""

    def __init__(self, low: np.ndarray, high: np.ndarray, rate: float = 1e-3,
                 form: str = "code"):
        if form not in FORMS:
            raise ValueError(f"unknown interest form {form!r}; valid forms: {', '.join(FORMS)}")
        self.dist_max = float(np.linalg.norm(np.asarray(high) - np.asarray(low)))
        self.rate = float(rate)
        self.form = form
        self.progress = 0.0
        self._goals = GrowingIndex(len(low))  # every goal, in order (it stores their coordinates)
        self._outcomes: list[np.ndarray] = []

    @staticmethod
    def _norm(v: np.ndarray) -> float:
        """`np.linalg.norm` of a vector, by its own formula (sqrt of the dot product), without
        its argument handling."""
        return math.sqrt(v.dot(v))

    @property
    def interest(self) -> float:
        return abs(self.progress)

    def update(self, goal: np.ndarray, outcome: np.ndarray) -> float:
        """Record one attempt (goal (d,), outcome (d,)); returns the new interest."""
        if self._outcomes:
            _, nearest = self._goals.query(goal, 1)
            j = int(nearest[0])
            previous = self._outcomes[j]
            now = self._norm(goal - outcome) / self.dist_max
            if self.form == "code":
                progress = abs(self._norm(goal - previous) / self.dist_max - now)
            else:
                old_goal = self._goals.points(j)
                progress = self._norm(old_goal - previous) / self.dist_max - now
            self.progress += (progress - self.progress) * self.rate
        self._goals.add(goal)
        self._outcomes.append(np.array(outcome, dtype=float))
        return self.interest
