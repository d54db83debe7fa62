"""A new architecture defined outside macob: model babbling whose module choice is proportional
to competence instead of learning progress (docs/architectures.md).

Importing this module registers the interest model "competence" and the architecture
"M-NN-CMB" (modular, NN model, competence-proportional choice). A study names the file in
`[study] imports`; `explore(arch="M-NN-CMB")` works once it is imported.
"""

import numpy as np

import macob


class CompetenceInterest:
    """A module's competence: the running average of 1 - D(goal, outcome), D the Euclidean
    distance over the diagonal of the module's box, in [0, 1] (1: every goal reached).

    low, high: (d,) the module's box; form: the trial's interest_form (unused here);
    rate: weight of the latest attempt in the running average.
    """

    def __init__(self, low: np.ndarray, high: np.ndarray, form: str = "code", rate: float = 0.01):
        self.dist_max = float(np.linalg.norm(np.asarray(high) - np.asarray(low)))
        self.rate = rate
        self.competence = 0.0

    @property
    def interest(self) -> float:
        """What the chooser reads: the competence (0 before the first attempt)."""
        return self.competence

    def update(self, goal: np.ndarray, outcome: np.ndarray) -> float:
        """Record one attempt: goal (d,), outcome (d,); returns the new competence."""
        reached = 1.0 - float(np.linalg.norm(goal - outcome)) / self.dist_max
        self.competence += (reached - self.competence) * self.rate
        return self.competence


macob.register_interest_model("competence", CompetenceInterest)
macob.register_architecture(
    "M-NN-CMB", modular=True, model="NN", choice="prop", interest="competence"
)
