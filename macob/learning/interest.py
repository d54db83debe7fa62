"""Learning-progress interest of one module (spec 4.3: Explauto's MiscRandomInterest, "local").

On each update with goal s_g and outcome s, the nearest previous goal s'_g (exact, ties to the
earliest) and the outcome s' reached for it give the progress
    code form (default):  I = |D(s_g, s') - D(s_g, s)|
    paper form (Eq. 2):   I = D(s'_g, s') - D(s_g, s)
with D = Euclidean distance / (the diagonal of the module's box, 3 sqrt(d)). The interest is
|p| for the running average p <- p + (I - p) * rate, rate 1/1000. The first update of a module
gives I = 0, and a module whose outcome never changes keeps an interest of exactly 0.

`update` is the definition, one attempt at a time (the nearest previous goal from a growing
k-NN index); `update_many` is the same sequence of updates in one batch, bit for bit (the nearest
previous goals of the whole batch by `macob.learning.knn.earlier.nearest_earlier`), for an explorer
whose module choice does not read the interest until the batch is over.
"""

from __future__ import annotations

import math

import numpy as np

from macob import defaults
from macob.learning.knn import nearest_earlier
from macob.learning.memory import PointMemory

FORMS = ("code", "paper")


class InterestModel:
    """Running learning progress over one module's goals and outcomes."""

    def __init__(
        self,
        low: np.ndarray,
        high: np.ndarray,
        rate: float = 1e-3,
        form: str = defaults.INTEREST_FORM,
    ) -> None:
        if form not in FORMS:
            raise ValueError(f"unknown interest form {form!r}; valid forms: {', '.join(FORMS)}")
        self.dist_max = float(np.linalg.norm(np.asarray(high) - np.asarray(low)))
        self.rate = float(rate)
        self.form = form
        self.progress = 0.0
        self._goals = PointMemory(len(low))  # every goal, in order
        self._outcomes = PointMemory(len(low))  # the outcome reached for each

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
        if len(self._outcomes):
            _, nearest = self._goals.index.query(goal, 1)
            self._learn(goal, outcome, int(nearest[0]))
        self._goals.append(goal)
        self._outcomes.append(outcome)
        return self.interest

    def update_many(self, goals: np.ndarray, outcomes: np.ndarray) -> np.ndarray:
        """`update` for each row of goals (n, d) and outcomes (n, d) in order; returns the
        interest after each update, (n,)."""
        start = len(self._goals)
        self._goals.extend(goals)
        self._outcomes.extend(outcomes)
        every_goal = self._goals.array
        nearest = nearest_earlier(every_goal, start)
        interests = np.empty(len(nearest))
        for k, j in enumerate(nearest):
            if j >= 0:
                self._learn(every_goal[start + k], self._outcomes.array[start + k], int(j))
            interests[k] = self.interest
        return interests

    def _learn(self, goal: np.ndarray, outcome: np.ndarray, nearest: int) -> None:
        """The running average's step for an attempt whose nearest previous goal is `nearest`."""
        previous = self._outcomes.array[nearest]
        now = self._norm(goal - outcome) / self.dist_max
        if self.form == "code":
            progress = abs(self._norm(goal - previous) / self.dist_max - now)
        else:
            old_goal = self._goals.array[nearest]
            progress = self._norm(old_goal - previous) / self.dist_max - now
        self.progress += (progress - self.progress) * self.rate
