"""Registries of what an explorer is built from: sensorimotor models, interest models, module
choosers, and the architectures that combine them, each by name.

    register_sensorimotor_model(name, factory)    factory(motor_dim, sensory_dim, motor=memory)
    register_interest_model(name, factory)        factory(low, high, form=interest_form)
    register_chooser(name, function, reads_interest)   function(interests, rng) -> module index
    register_architecture(name, modular=..., model=..., choice=..., interest="progress")

A sensorimotor model learns (motor, outcome) pairs (`record_outcome(s)` after the shared motor
memory got m, `update_many(M, S)`) and inverts a goal (`inverse(goal) -> m`, raising
`NotBootstrapped` without enough data); an interest model has `update(goal, outcome)` and a
float `interest`, and may have `update_many(goals, outcomes) -> interests (n,)`, the same
updates in one batch (used where the chooser does not read the interests, and on resume).
The paper's models and choosers are registered here; its seven architectures in
`macob.exploration.architectures`. A study's TOML reaches a registered name after importing the
module that registers it (`[study] imports`, `macob.exploration.plugins`).
"""

from __future__ import annotations

import difflib
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol, TypeVar

import numpy as np

from macob.learning import LWLRModel, NNModel
from macob.learning.interest import InterestModel

EPSILON = 0.1  # share of uniform choices of active model babbling (the paper's 10%)


class SensorimotorModel(Protocol):
    """What an explorer asks of a sensorimotor model (module docstring); motor (n, motor_dim),
    sensory (n, sensory_dim), a goal or an outcome (sensory_dim,)."""

    def record_outcome(self, s: np.ndarray, /) -> None: ...

    def update_many(self, motor: np.ndarray, sensory: np.ndarray, /) -> None: ...

    def inverse(self, goal: np.ndarray, /) -> np.ndarray: ...


class Interest(Protocol):
    """What an explorer asks of an interest model: `update(goal, outcome)` (d,) each, returning
    the interest after it, and the current `interest`; `update_many` is optional."""

    @property
    def interest(self) -> float: ...

    def update(self, goal: np.ndarray, outcome: np.ndarray, /) -> float: ...


SensorimotorFactory = Callable[..., SensorimotorModel]
InterestFactory = Callable[..., Interest]
ChooserFunction = Callable[[np.ndarray, np.random.Generator], int]
_Value = TypeVar("_Value")

SENSORIMOTOR_MODELS: dict[str, SensorimotorFactory] = {"NN": NNModel, "LWLR": LWLRModel}
INTEREST_MODELS: dict[str, InterestFactory] = {"progress": InterestModel}


@dataclass(frozen=True)
class Chooser:
    """How an explorer picks a module from the interests (n_modules,) with the trial's rng.

    reads_interest: whether `function` uses the interests at all; a chooser that does not
    (uniform choice) gives the same choices whatever the interest models say.
    """

    name: str
    function: ChooserFunction
    reads_interest: bool


def choose_uniform(interests: np.ndarray, rng: np.random.Generator) -> int:
    """Random model babbling: every module with the same probability."""
    return int(rng.integers(len(interests)))


def choose_proportional(interests: np.ndarray, rng: np.random.Generator) -> int:
    """Active model babbling: proportional to interest, uniform with probability EPSILON or
    while every interest is 0."""
    n = len(interests)
    if n == 1:
        return int(rng.integers(n))
    total = interests.sum()
    if total == 0 or rng.random() < EPSILON:
        return int(rng.integers(n))
    return int(rng.choice(n, p=interests / total))


CHOOSERS: dict[str, Chooser] = {
    "random": Chooser("random", choose_uniform, reads_interest=False),
    "prop": Chooser("prop", choose_proportional, reads_interest=True),
}


@dataclass(frozen=True)
class Architecture:
    """What distinguishes the conditions: modules, sensorimotor model, module choice, interest.

    modular: one module per sensory subspace (else one flat module over the whole space)
    model: a SENSORIMOTOR_MODELS name, or None (random motor babbling: no model, no goals)
    choice: a CHOOSERS name; interest: an INTEREST_MODELS name
    reads_interest: whether the chooser reads the interests (CHOOSERS[choice].reads_interest;
        a flat architecture has one module, so its choice never depends on them)
    """

    name: str
    modular: bool
    model: str | None
    choice: str
    interest: str = "progress"
    reads_interest: bool = field(init=False)

    def __post_init__(self) -> None:
        for value, names, what in (
            (self.model, SENSORIMOTOR_MODELS, "sensorimotor model"),
            (self.choice, CHOOSERS, "chooser"),
            (self.interest, INTEREST_MODELS, "interest model"),
        ):
            if value is not None and value not in names:
                raise ValueError(
                    f"architecture {self.name!r}: unknown {what} {value!r}; "
                    f"registered: {', '.join(names)}"
                )
        reads = self.modular and self.model is not None and CHOOSERS[self.choice].reads_interest
        object.__setattr__(self, "reads_interest", reads)


ARCHITECTURES: dict[str, Architecture] = {}


def _register(table: dict[str, _Value], name: str, value: _Value, what: str) -> _Value:
    if not isinstance(name, str) or not name.strip() or name != name.strip():
        raise ValueError(
            f"a {what} name must be a non-empty string without surrounding spaces, got {name!r}"
        )
    if name in table:
        if table[name] != value:
            raise ValueError(
                f"{what} {name!r} is already registered (as {table[name]!r}); choose another name"
            )
        return table[name]
    table[name] = value
    return value


def register_sensorimotor_model(name: str, factory: SensorimotorFactory) -> SensorimotorFactory:
    """Make `factory(motor_dim, sensory_dim, motor=MotorMemory)` an architecture's `model`."""
    return _register(SENSORIMOTOR_MODELS, name, factory, "sensorimotor model")


def register_interest_model(name: str, factory: InterestFactory) -> InterestFactory:
    """Make `factory(low, high, form=interest_form)` (low, high: (d,) the module's box) an
    architecture's `interest`."""
    return _register(INTEREST_MODELS, name, factory, "interest model")


def register_chooser(name: str, function: ChooserFunction, reads_interest: bool) -> Chooser:
    """Make `function(interests (n_modules,), rng) -> int` an architecture's `choice`."""
    return _register(CHOOSERS, name, Chooser(name, function, bool(reads_interest)), "chooser")


def register_architecture(
    name: str, *, modular: bool, model: str | None, choice: str, interest: str = "progress"
) -> Architecture:
    """Add an architecture by name (usable as `explore(arch=name)`, `--arch`, and in a study's
    TOML); registering the same definition twice is allowed, another under a taken name not."""
    arch = Architecture(name, modular=bool(modular), model=model, choice=choice, interest=interest)
    folded = {key.casefold(): key for key in ARCHITECTURES}
    taken = folded.get(str(name).casefold())
    if taken is not None and taken != name:
        raise ValueError(
            f"architecture {name!r} differs from the registered {taken!r} only in "
            "letter case; choose another name"
        )
    return _register(ARCHITECTURES, name, arch, "architecture")


def architecture(name: str) -> Architecture:
    """The registered architecture of a name, in any letter case ("m-nn-amb" is M-NN-AMB).

    An unknown name raises ValueError naming the closest registered names ("did you mean ...").
    """
    folded = {key.casefold(): a for key, a in ARCHITECTURES.items()}
    found = folded.get(str(name).strip().casefold())
    if found is not None:
        return found
    close = difflib.get_close_matches(
        str(name).upper(), [k.upper() for k in ARCHITECTURES], n=2, cutoff=0.6
    )
    hint = (
        f"did you mean {' or '.join(folded[c.casefold()].name for c in close)}? " if close else ""
    )
    raise ValueError(
        f"unknown architecture {name!r}; {hint}valid architectures: {', '.join(ARCHITECTURES)}"
    )
