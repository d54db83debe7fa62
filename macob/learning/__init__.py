"""Sensorimotor learning: the NN and LWLR models, their shared motor memory, the interest model,
on the exact k-NN engine of `macob.learning.knn`.

GrowingIndex(dim)                         exact k-NN over a growing point set (spec 3.2; knn/)
MotorMemory(dim)                          motor vectors shared by a modular explorer's models
MODELS                                    ("NN", "LWLR"): the models by the paper's names
NNModel(motor_dim, sensory_dim, motor=None)                          spec 3.4
LWLRModel(motor_dim, sensory_dim, k=10, sigma=0.1, maxfun=200, motor=None)   spec 3.5-3.6
NotBootstrapped                           too few points to infer (spec 3.3 rule 1)
explore_noise(m, rng, sigma_ratio=0.01)   exploration noise (spec 3.7)
minimize_budgeted(fun_batch, x0, ...)     L-BFGS-B with a budget counting finite differences

The private numpy / scipy routines the models call are in `macob.learning.internals`, each
checked against the public function at first use.
"""

from macob.learning.knn import GrowingIndex, Neighbourhood
from macob.learning.lbfgs import MinimizeResult, minimize_budgeted
from macob.learning.memory import MotorMemory
from macob.learning.sensorimotor import MODELS, LWLRModel, NNModel, NotBootstrapped, explore_noise

__all__ = [
    "MODELS",
    "GrowingIndex",
    "LWLRModel",
    "MinimizeResult",
    "MotorMemory",
    "NNModel",
    "Neighbourhood",
    "NotBootstrapped",
    "explore_noise",
    "minimize_budgeted",
]
