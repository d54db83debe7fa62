"""Sensorimotor models of one module: NN and LWLR + L-BFGS-B (spec 3.2-3.7).

A model stores every observation (m, s) of its module, m (motor_dim,) in [-1, 1] and s
(sensory_dim,) the module's projection of the outcome (spec 3.2), and answers

* `forward(m) -> s`: the predicted outcome of a motor command;
* `inverse(s_goal) -> m`: a motor command in [-1, 1]^motor_dim expected to reach the goal.

`NNModel` (spec 3.4): the inverse returns a copy of the stored motor vector whose outcome is
nearest to the goal, the forward the outcome of the nearest stored motor vector.

`LWLRModel` (spec 3.5-3.6): the forward is locally weighted linear regression over the k nearest
motor vectors (`macob.learning.lwlr`); the inverse minimises e(m) = |forward(m) - s_goal|^2
(`LWLRModel.error`) by L-BFGS-B in [-1, 1]^motor_dim from the NN inverse, with a budget of
`maxfun` evaluations that counts the finite-difference ones (`macob.learning.lbfgs`). By default
the evaluations go through `macob.learning.lwlr_objective.FastObjective`, which gives e's values
bit for bit at a fraction of the cost; ``plain=True`` evaluates `error` itself.

Too few points (spec 3.3 rule 1): `forward` and `inverse` raise `NotBootstrapped` while fewer
than 1 (NN) or k (LWLR) points are stored; the explorer then uses a uniform random motor command.
The other bootstrap rules (two distinct outcomes, the first 10 random iterations) belong to the
explorer.

Sharing (spec 4.2 step 5): the models of a modular explorer all store the same motor vectors.
Pass one `MotorMemory` as `motor=` to all of them: each model then keeps only its sensory side
(deduplicated, in its own `GrowingIndex`), and `update` appends m to the memory (first model to
reach that position) or checks that the memory already holds exactly m there.

Lazy indexing: `update` only queues the outcome; the queue goes into the index in one batch when
the model is next queried, or when it holds `_QUEUE` outcomes. Since the index's answers depend
only on the sequence of points (`GrowingIndex`), results are those of inserting one at a time,
while a module that is rarely or never queried (a static object's) costs almost nothing to
update.

Exploration noise (spec 3.7) is `explore_noise`, the one place for that rule.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from macob import defaults
from macob.arrays import finite_array
from macob.learning.knn import GrowingIndex
from macob.learning.lbfgs import DRIVERS, MinimizeResult, Objective, minimize_budgeted
from macob.learning.lwlr import lwlr_predict
from macob.learning.lwlr_objective import FastObjective
from macob.learning.memory import MotorMemory

__all__ = [
    "LWLRModel",
    "MODELS",
    "MOTOR_HIGH",
    "MOTOR_LOW",
    "NNModel",
    "NotBootstrapped",
    "explore_noise",
]

MODELS = ("NN", "LWLR")  # the models by the paper's names: NNModel, LWLRModel
MOTOR_LOW, MOTOR_HIGH = -1.0, 1.0
_QUEUE = 64  # outcomes queued before they are indexed in one batch


class NotBootstrapped(ValueError):
    """A model holds fewer points than it needs to infer (spec 3.3 rule 1)."""


def explore_noise(
    m: ArrayLike, rng: np.random.Generator, sigma_ratio: float = defaults.SIGMA_RATIO
) -> np.ndarray:
    """Exploration noise of spec 3.7: clip(m + N(0, (sigma_ratio * 2)^2 I), -1, 1).

    m: (motor_dim,) motor command; rng: the trial's Generator (draws motor_dim normals);
    sigma_ratio: Explauto's sigma_explo_ratio, times the motor range 2 (0.01 gives 0.02).
    """
    m = np.asarray(m, dtype=np.float64)
    sigma = sigma_ratio * (MOTOR_HIGH - MOTOR_LOW)
    return np.clip(m + rng.normal(0.0, sigma, size=m.shape), MOTOR_LOW, MOTOR_HIGH)


class _Model:
    """Shared plumbing: the (shared or own) motor memory and the model's sensory index."""

    def __init__(self, motor_dim: int, sensory_dim: int, motor: MotorMemory | None = None) -> None:
        for name, value in (("motor_dim", motor_dim), ("sensory_dim", sensory_dim)):
            if int(value) != value or value < 1:
                raise ValueError(
                    f"{type(self).__name__}: {name} must be a positive integer, got {value!r}"
                )
        self.motor_dim, self.sensory_dim = int(motor_dim), int(sensory_dim)
        if motor is None:
            motor = MotorMemory(self.motor_dim)
        elif not isinstance(motor, MotorMemory) or motor.dim != self.motor_dim:
            raise ValueError(
                f"{type(self).__name__}: motor must be a MotorMemory of dimension "
                f"{self.motor_dim}, got {motor!r}"
            )
        self.motor = motor
        self._index = GrowingIndex(self.sensory_dim)
        self._queue: list[np.ndarray] = []  # outcomes stored but not indexed yet

    def __len__(self) -> int:
        return len(self._index) + len(self._queue)

    def _indexed(self) -> GrowingIndex:
        """The sensory index, with every stored outcome in it."""
        if self._queue:
            queued = np.array(self._queue)
            self._queue.clear()
            self._index.add_many(queued)
        return self._index

    @property
    def sensory(self) -> np.ndarray:
        """(n, sensory_dim) copy of the stored outcomes, in insertion order."""
        return self._indexed().points(np.arange(len(self)))

    @property
    def sensory_index(self) -> GrowingIndex:
        """The exact k-NN index over the stored outcomes (insertion index = row)."""
        return self._indexed()

    def update(self, m: ArrayLike, s: ArrayLike) -> None:
        """Store one observation: m (motor_dim,), s (sensory_dim,)."""
        m = finite_array(m, self.motor_dim, f"{type(self).__name__}.update: m", (1,))
        s = finite_array(s, self.sensory_dim, f"{type(self).__name__}.update: s", (1,))
        self.motor.claim(len(self), m)
        self.record_outcome(s.copy())

    def record_outcome(self, s: np.ndarray) -> None:
        """Store the outcome s of the motor vector already at row len(self) of the memory.

        The fast path of an owner that appends each motor vector to the shared memory itself:
        s must be a finite float64 (sensory_dim,) array that nobody modifies afterwards.
        """
        self._queue.append(s)
        if len(self._queue) >= _QUEUE:
            self._indexed()

    def update_many(self, motor: ArrayLike, sensory: ArrayLike) -> None:
        """Store observations in row order: motor (n, motor_dim), sensory (n, sensory_dim).

        Gives the same state, and bit-identical later results, as n calls to `update`.
        """
        what = f"{type(self).__name__}.update_many"
        motor = finite_array(motor, self.motor_dim, f"{what}: motor", (2,))
        sensory = finite_array(sensory, self.sensory_dim, f"{what}: sensory", (2,))
        if len(motor) != len(sensory):
            raise ValueError(
                f"{type(self).__name__}.update_many: {len(motor)} motor vectors "
                f"but {len(sensory)} outcomes"
            )
        if len(motor) == 0:
            return
        self.motor.claim_many(len(self), motor)
        self._indexed().add_many(sensory)  # after the queue, in order

    @property
    def _needed(self) -> int:
        """Points needed to infer (spec 3.3 rule 1)."""
        return 1

    def _require(self, what: str) -> None:
        if len(self) < self._needed:
            raise NotBootstrapped(
                f"{type(self).__name__}.{what}: {len(self)} points stored, {self._needed} needed"
            )

    def _motor_index(self) -> GrowingIndex:
        if len(self.motor) != len(self):
            raise ValueError(
                f"{type(self).__name__}: the shared motor memory holds "
                f"{len(self.motor)} vectors but this model {len(self)} outcomes; "
                f"update every model sharing it before querying"
            )
        return self.motor.index

    def _goals(self, s_goal: ArrayLike, what: str) -> np.ndarray:
        return finite_array(s_goal, self.sensory_dim, f"{type(self).__name__}.{what}: a goal")

    def _commands(self, m: ArrayLike, what: str) -> np.ndarray:
        return finite_array(m, self.motor_dim, f"{type(self).__name__}.{what}: a motor command")

    def nn_inverse(self, s_goal: ArrayLike) -> np.ndarray:
        """The stored motor vector whose outcome is nearest to s_goal (ties: first stored).

        s_goal: (sensory_dim,) -> (motor_dim,) copy; or (q, sensory_dim) -> (q, motor_dim).
        """
        self._require("inverse")
        s_goal = self._goals(s_goal, "inverse")
        _, idx = self._indexed().query(s_goal, 1)
        return self.motor.array[idx[..., 0]].copy()

    def nbytes(self) -> int:
        """Approximate memory of the model's own side (the sensory index), in bytes."""
        return self._indexed().nbytes()


class NNModel(_Model):
    """Nearest-neighbour forward and inverse models (spec 3.4).

    motor_dim, sensory_dim: dimensions of m and s; motor: a shared `MotorMemory` (or None).
    """

    def forward(self, m: ArrayLike) -> np.ndarray:
        """Outcome of the nearest stored motor vector: (motor_dim,) -> (sensory_dim,), or
        (q, motor_dim) -> (q, sensory_dim)."""
        self._require("forward")
        m = self._commands(m, "forward")
        _, idx = self._motor_index().query(m, 1)
        return self._indexed().points(idx[..., 0])

    def inverse(self, s_goal: ArrayLike) -> np.ndarray:
        """Copy of the stored motor vector whose outcome is nearest to s_goal: (sensory_dim,)
        -> (motor_dim,), or (q, sensory_dim) -> (q, motor_dim)."""
        return self.nn_inverse(s_goal)


class LWLRModel(_Model):
    """LWLR forward model and L-BFGS-B inverse model (spec 3.5-3.6).

    k: neighbours of the regression (also the minimum number of points); sigma: kernel width;
    maxfun: budget of objective evaluations of one inverse, finite differences included;
    motor: a shared `MotorMemory` (or None). Keyword-only tuning: regression "gram" (default:
    the same minimum-norm solution through the pseudo-inverse of the k x k Gram matrix, faster
    and numerically cleaner) or "pinv" (the original's literal formula and order of
    operations, whose rounding noise differs on clustered data; see `macob.learning.lwlr`);
    neighbourhood_size: distinct motor vectors fetched around a point and reused by the inverse
    while the optimiser stays near it (results identical); driver: who runs the L-BFGS-B
    iterations, "auto", "private" or "public" (`macob.learning.lbfgs`).

    `last_inverse` holds the `MinimizeResult` of the latest inverse (evaluations, stop reason).
    """

    def __init__(
        self,
        motor_dim: int,
        sensory_dim: int,
        k: int = 10,
        sigma: float = 0.1,
        maxfun: int = 200,
        motor: MotorMemory | None = None,
        *,
        regression: str = "gram",
        neighbourhood_size: int = 32,
        driver: str = "auto",
    ) -> None:
        super().__init__(motor_dim, sensory_dim, motor)
        if int(k) != k or k < 1:
            raise ValueError(f"LWLRModel: k must be a positive integer, got {k!r}")
        if not sigma > 0:
            raise ValueError(f"LWLRModel: sigma must be positive, got {sigma!r}")
        if int(maxfun) != maxfun or maxfun < 1:
            raise ValueError(f"LWLRModel: maxfun must be a positive integer, got {maxfun!r}")
        if regression not in ("gram", "pinv"):
            raise ValueError(f"LWLRModel: regression must be 'gram' or 'pinv', got {regression!r}")
        self.k, self.sigma, self.maxfun = int(k), float(sigma), int(maxfun)
        self.regression = regression
        self.neighbourhood_size = max(int(neighbourhood_size), self.k)
        if driver not in DRIVERS:
            raise ValueError(f"LWLRModel: driver must be one of {DRIVERS}, got {driver!r}")
        self.driver = driver
        self.last_inverse: MinimizeResult | None = None

    @property
    def _needed(self) -> int:
        return self.k

    def forward(self, m: ArrayLike) -> np.ndarray:
        """LWLR prediction: (motor_dim,) -> (sensory_dim,), or (q, motor_dim) ->
        (q, sensory_dim)."""
        self._require("forward")
        m = self._commands(m, "forward")
        m2 = m[None] if m.ndim == 1 else m
        dist, idx = self._motor_index().query(m2, self.k)
        out = lwlr_predict(
            self.motor.array[idx],
            self._indexed().points(idx),
            dist,
            m2,
            self.sigma,
            self.regression,
            ids=idx,
        )
        return out[0] if m.ndim == 1 else out

    def error(self, m: ArrayLike, s_goal: np.ndarray) -> np.ndarray:
        """e(m) = |forward(m) - s_goal|^2: m (q, motor_dim), s_goal (sensory_dim,) -> (q,)."""
        diff = self.forward(m) - s_goal
        return (diff * diff).sum(axis=1)

    def objective(self, s_goal: np.ndarray, plain: bool = False) -> Objective:
        """e(M) for the L-BFGS-B inverse towards s_goal (sensory_dim,): `error` (plain) or the
        `FastObjective` that gives its values bit for bit. A callable (q, motor_dim) -> (q,)."""
        if plain:
            return lambda m: self.error(m, s_goal)
        return FastObjective(
            self.motor.array,
            self._motor_index(),
            self._indexed(),
            s_goal,
            self.k,
            self.sigma,
            self.regression,
            self.neighbourhood_size,
        )

    def inverse(self, s_goal: ArrayLike, *, plain: bool = False) -> np.ndarray:
        """Motor command minimising |forward(m) - s_goal|^2 in [-1, 1]^motor_dim (spec 3.6).

        s_goal: (sensory_dim,) -> (motor_dim,); a batch (q, sensory_dim) -> (q, motor_dim) runs
        one inverse per row. plain=True uses scipy's own finite differences and a full k-NN query
        per evaluation (the reference the default fast path reproduces).
        """
        self._require("inverse")
        s_goal = self._goals(s_goal, "inverse")
        if s_goal.ndim == 2:
            return np.array([self.inverse(g, plain=plain) for g in s_goal]).reshape(
                len(s_goal), self.motor_dim
            )
        start = self.nn_inverse(s_goal)
        res = minimize_budgeted(
            self.objective(s_goal, plain),
            start,
            maxfun=self.maxfun,
            lower=MOTOR_LOW,
            upper=MOTOR_HIGH,
            fast=not plain,
            driver=self.driver,
        )
        self.last_inverse = res
        return res.x
