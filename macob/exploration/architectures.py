"""The seven exploration architectures of the paper, by their names, and the explorer.

    RmB          random motor babbling (one flat module, never uses its model)
    F-NN-RGB     flat random goal babbling in the whole sensory space, NN model
    F-LWLR-RGB   the same with the LWLR model and L-BFGS-B inverse
    M-NN-RMB     modular: one module per sensory subspace, chosen uniformly (random model babbling)
    M-NN-AMB     modular, chosen by learning progress (active model babbling, MACOB)
    M-LWLR-RMB   modular random, LWLR
    M-LWLR-AMB   modular active, LWLR

One iteration: read the interests, choose a module, let it produce a motor command
(random during the first 10 iterations and while the module is not bootstrapped, else the
inverse of a goal drawn uniformly in its box, plus exploration noise), execute, let every
module learn (m, its projection of s), and update the chooser's interest.

Of the paper's architectures only active model babbling reads the interests to choose. Every
other one (the flat ones have one module; random model babbling chooses uniformly) defers its
interest updates to `settle`, which runs them in one batch (`InterestModel.update_many`,
bit-identical to one update per iteration; `update_many` below for an interest model without
one): the recorded interests are the same, and they leave the iteration's critical path.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from macob import defaults
from macob.exploration.registry import (
    ARCHITECTURES,
    CHOOSERS,
    INTEREST_MODELS,
    SENSORIMOTOR_MODELS,
    Architecture,
    Interest,
    SensorimotorModel,
    architecture,
    register_architecture,
)
from macob.layout import SensoryLayout
from macob.learning import MotorMemory, NotBootstrapped, explore_noise

MOTOR_BABBLING_ITERATIONS = 10
# The LWLR model's regression routes (`LWLRModel(regression=...)`): "gram", macob's default, or
# "pinv", the original's literal pseudo-inverse formula.
REGRESSIONS = ("gram", "pinv")

for _name, _modular, _model, _choice in [
    ("RmB", False, None, "random"),
    ("F-NN-RGB", False, "NN", "random"),
    ("F-LWLR-RGB", False, "LWLR", "random"),
    ("M-NN-RMB", True, "NN", "random"),
    ("M-NN-AMB", True, "NN", "prop"),
    ("M-LWLR-RMB", True, "LWLR", "random"),
    ("M-LWLR-AMB", True, "LWLR", "prop"),
]:
    register_architecture(_name, modular=_modular, model=_model, choice=_choice)
PAPER_ARCHITECTURES = tuple(ARCHITECTURES)


def update_many(interest_model: Interest, goals: np.ndarray, outcomes: np.ndarray) -> np.ndarray:
    """An interest model's `update` for each row of goals (n, d) and outcomes (n, d), in order:
    its own `update_many` where it has one (the same, in one batch); the interests after each
    update, (n,)."""
    if hasattr(interest_model, "update_many"):
        return interest_model.update_many(goals, outcomes)
    return np.array(
        [
            interest_model.update(goal, outcome)
            for goal, outcome in zip(goals, outcomes, strict=True)
        ]
    )


@dataclass(frozen=True)
class Proposal:
    """A produced motor command, the module that produced it and its goal (None: random)."""

    motor: np.ndarray
    module: int
    goal: np.ndarray | None


class Module:
    """One sensory subspace: a sensorimotor model, an interest model and the bootstrap rule.

    changed: the explorer's per-dimension record of which sensory values ever changed between
    two consecutive iterations; the module is bootstrapped once one of its dimensions did.
    """

    def __init__(
        self,
        name: str,
        dims: slice,
        low: np.ndarray,
        high: np.ndarray,
        model: SensorimotorModel | None,
        interest_model: Interest,
        changed: np.ndarray,
    ) -> None:
        self.name = name
        self.dims = dims
        self.low, self.high = low, high
        self.model = model
        self.interest_model = interest_model
        self._changed = changed[dims]

    @property
    def interest(self) -> float:
        return self.interest_model.interest

    @property
    def bootstrapped(self) -> bool:
        """Whether two consecutive outcomes of this module ever differed."""
        return bool(self._changed.any())


class Explorer:
    """An architecture's modules over an environment's layout, driven by one Generator.

    layout: the environment's sensory layout (modules are its subspaces, or one flat module)
    rng: the trial's numpy Generator, the only source of randomness
    interest_form: "code" (default, as the original code) or "paper" (Eq. 2)
    sigma_ratio: exploration noise std as a fraction of the motor range
    regression: the LWLR model's regression route, one of REGRESSIONS (other models ignore it)
    """

    def __init__(
        self,
        arch: str | Architecture,
        layout: SensoryLayout,
        motor_dim: int,
        rng: np.random.Generator,
        interest_form: str = defaults.INTEREST_FORM,
        sigma_ratio: float = defaults.SIGMA_RATIO,
        regression: str = defaults.REGRESSION,
    ) -> None:
        if regression not in REGRESSIONS:
            raise ValueError(
                f"unknown regression route {regression!r}; valid: {', '.join(REGRESSIONS)}"
            )
        self.arch = arch if isinstance(arch, Architecture) else architecture(arch)
        self.layout = layout
        self.motor_dim = motor_dim
        self.rng = rng
        self.sigma_ratio = sigma_ratio
        self.regression = regression
        self.t = 0
        self.motor = MotorMemory(motor_dim)
        self._changed = np.zeros(layout.dim, dtype=bool)  # see Module
        self._previous: np.ndarray | None = None  # the latest outcome
        if self.arch.modular:
            spaces = [(name, layout.slice(name), *layout.bounds(name)) for name in layout.names]
        else:
            spaces = [("flat", slice(0, layout.dim), *layout.bounds())]
        interest = INTEREST_MODELS[self.arch.interest]
        self.modules = [
            Module(
                name,
                dims,
                low,
                high,
                self._model(high.size),
                interest(low, high, form=interest_form),
                self._changed,
            )
            for name, dims, low, high in spaces
        ]
        self._choose = CHOOSERS[self.arch.choice].function
        self._settled = 0  # iterations whose interests `settle` has returned
        self._settled_interests = self.interests()  # at the start of iteration _settled
        self._pending: list[tuple[int, int, np.ndarray, np.ndarray]] = []  # (t, module, goal, s)
        self._done: list[tuple[int, int, float]] = []  # (t, module, interest after the update)

    @property
    def reads_interest(self) -> bool:
        """Whether the module choice reads the interests (`Architecture.reads_interest`, e.g.
        active model babbling, over several modules); if not, interest updates wait for
        `settle`."""
        return self.arch.reads_interest and len(self.modules) > 1

    def _model(self, sensory_dim: int) -> SensorimotorModel | None:
        if self.arch.model is None:
            return None
        options = {"regression": self.regression} if self.arch.model == "LWLR" else {}
        return SENSORIMOTOR_MODELS[self.arch.model](
            self.motor_dim, sensory_dim, motor=self.motor, **options
        )

    @property
    def module_names(self) -> list[str]:
        return [module.name for module in self.modules]

    def interests(self) -> np.ndarray:
        """Current interest of every module, (n_modules,); for an architecture that does not
        read them (`reads_interest`), as of the last `settle`."""
        return np.array([module.interest for module in self.modules])

    def choose(self, interests: np.ndarray) -> int:
        """The architecture's chooser on the interests (n_modules,): uniform (RMB), or
        proportional to interest with 10% uniform (AMB), or a registered one."""
        return self._choose(interests, self.rng)

    def random_motor(self) -> np.ndarray:
        return self.rng.uniform(-1.0, 1.0, self.motor_dim)

    def propose(self) -> Proposal:
        """Choose a module and produce a motor command (steps 1-3 above)."""
        index = self.choose(self.interests())
        module = self.modules[index]
        if module.model is None or self.t < MOTOR_BABBLING_ITERATIONS:  # RmB: no model
            return Proposal(self.random_motor(), index, None)
        goal = self.rng.uniform(module.low, module.high)
        if not module.bootstrapped:
            return Proposal(self.random_motor(), index, goal)
        try:
            motor = module.model.inverse(goal)
        except NotBootstrapped:
            return Proposal(self.random_motor(), index, goal)
        return Proposal(explore_noise(motor, self.rng, self.sigma_ratio), index, goal)

    def _note_changes(self, outcomes: np.ndarray) -> None:
        """Record which sensory values changed along outcomes (n, dim), after the previous one."""
        if len(outcomes) == 0:
            return
        if self._previous is not None:
            self._changed |= outcomes[0] != self._previous
        self._changed |= (outcomes[1:] != outcomes[:-1]).any(axis=0)
        self._previous = outcomes[-1].copy()

    def observe(self, proposal: Proposal, sensory: np.ndarray) -> None:
        """Every module learns (m, s_i); the chooser updates its interest (steps 5-7), at once
        if the choice reads it, else at the next `settle`."""
        sensory = np.array(sensory, dtype=np.float64)  # the models keep views of this copy
        if self.arch.model is not None:
            self.motor.append(proposal.motor)
        for module in self.modules:
            if module.model is not None:
                module.model.record_outcome(sensory[module.dims])
        self._note_changes(sensory[None])
        if proposal.goal is not None and self.arch.model is not None:
            chooser = self.modules[proposal.module]
            outcome = sensory[chooser.dims]
            if self.reads_interest:
                interest = chooser.interest_model.update(proposal.goal, outcome)
                self._done.append((self.t, proposal.module, interest))
            else:
                self._pending.append((self.t, proposal.module, proposal.goal, outcome))
        self.t += 1

    def settle(self, count: int) -> np.ndarray:
        """(count, n_modules): the interests at the start of each of the next `count` observed
        iterations (those since the last settle), once the deferred updates of those iterations
        are done."""
        first, end = self._settled, self._settled + count
        due = [update for update in self._pending if update[0] < end]
        self._pending = self._pending[len(due) :]
        for index, module in enumerate(self.modules):
            mine = [(t, goal, outcome) for t, m, goal, outcome in due if m == index]
            if mine:
                times, goals, outcomes = zip(*mine, strict=True)
                interests = update_many(module.interest_model, np.array(goals), np.array(outcomes))
                self._done += [(t, index, i) for t, i in zip(times, interests, strict=True)]
        rows = np.repeat(self._settled_interests[None], count + 1, axis=0)
        for t, index, interest in sorted(u for u in self._done if u[0] < end):
            rows[t + 1 - first :, index] = interest
        self._done = [u for u in self._done if u[0] >= end]
        self._settled, self._settled_interests = end, rows[-1]
        return rows[:-1]

    def replay(
        self, motor: np.ndarray, sensory: np.ndarray, modules: np.ndarray, goals: np.ndarray
    ) -> None:
        """Rebuild the state after len(motor) iterations from a trial's arrays.

        goals: (n, sensory_dim) with the chooser's goal in its dims and NaN elsewhere (all NaN
        for random iterations). Gives the same state as having run those iterations.
        """
        for module in self.modules:
            if module.model is not None:
                module.model.update_many(motor, sensory[:, module.dims])
        if self.arch.model is not None:
            chosen = np.flatnonzero(~np.isnan(goals).all(axis=1))
            for index, module in enumerate(self.modules):
                mine = chosen[modules[chosen] == index]
                if len(mine):
                    update_many(
                        module.interest_model, goals[mine, module.dims], sensory[mine, module.dims]
                    )
        self._note_changes(sensory)
        self.t = self._settled = len(motor)
        self._settled_interests = self.interests()
