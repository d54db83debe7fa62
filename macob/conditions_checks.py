"""The checks of a conditions file's values (macob.conditions): each error names the file, the
key and what is expected (`ConditionsError`); `TRIAL_SETTINGS` lists the trial settings a
[study] or a [[condition]] may set, with their checks (the ranges of macob.limits)."""

from __future__ import annotations

import math
from collections.abc import Callable, Collection
from pathlib import Path
from typing import Any, NoReturn

from macob.dmp import VARIANTS
from macob.envs import BACKENDS
from macob.exploration.config import REGRESSIONS
from macob.exploration.plugins import PluginError, import_plugins
from macob.learning.interest import FORMS
from macob.limits import MAX_ITERATIONS, MAX_NOISE, MAX_SIGMA_RATIO, MAX_TRIALS
from macob.scene import SceneError, load_scene


class ConditionsError(ValueError):
    """A conditions file that cannot be used; the message names the file and the key."""


def _positive_int(v: int) -> bool:
    return v >= 1


def _in(low: float, high: float) -> Callable[[float], bool]:
    """A check that a number is in [low, high] (NaN is not; no float conversion of an int)."""
    return lambda v: low <= v <= high


def _non_negative(v: float) -> bool:
    return math.isfinite(v) and v >= 0


_ITERATIONS = f"an integer in 1..{MAX_ITERATIONS:,}"
NOISE = _in(0.0, MAX_NOISE), f"a number in [0, {MAX_NOISE:g}] (stick-angle std, units of pi)"
# Trial settings: key -> ("str", the valid choices) or (kind, check, what is expected). [study]
# sets them for all conditions, a [[condition]] may override them.
TRIAL_SETTINGS: dict[str, tuple[Any, ...]] = {
    "env": ("str", tuple(BACKENDS)),
    "dmp": ("str", VARIANTS),
    "trials": ("int", _in(1, MAX_TRIALS), f"an integer in 1..{MAX_TRIALS:,}"),
    "iterations": ("int", _in(1, MAX_ITERATIONS), _ITERATIONS),
    "checkpoint_every": ("int", _in(1, MAX_ITERATIONS), _ITERATIONS),
    "interest_form": ("str", tuple(FORMS)),
    "sigma_ratio": ("float", _in(0.0, MAX_SIGMA_RATIO), f"a number in [0, {MAX_SIGMA_RATIO:g}]"),
    "regression": ("str", REGRESSIONS),
    "scene": ("scene", None),
}


class Checker:
    """Validation helpers that name the file and the key in every error."""

    def __init__(self, source: str, base: Path) -> None:
        self.source = source
        self.base = base

    def fail(self, where: str, message: str) -> NoReturn:
        raise ConditionsError(f"{self.source}: {where}: {message}")

    def keys(self, table: object, allowed: tuple[str, ...], where: str) -> None:
        if not isinstance(table, dict):
            self.fail(where, f"must be a table, got {show(table)}")
        for key in table:
            if key not in allowed:
                self.fail(
                    f"{where} {key}", f"unknown key {key!r}; valid keys: {', '.join(allowed)}"
                )

    def integer(
        self,
        value: object,
        where: str,
        check: Callable[[int], bool] = _positive_int,
        expected: str = "an integer >= 1",
    ) -> int:
        if isinstance(value, bool) or not isinstance(value, int) or not check(value):
            self.fail(where, f"must be {expected}, got {show(value)}")
        return value

    def number(
        self,
        value: object,
        where: str,
        check: Callable[[float], bool] = _non_negative,
        expected: str = "a number >= 0",
    ) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float) or not check(value):
            self.fail(where, f"must be {expected}, got {show(value)}")
        return float(value)

    def string(self, value: object, where: str) -> str:
        if not isinstance(value, str):
            self.fail(where, f"must be a string, got {show(value)}")
        return value

    def choice(self, value: object, where: str, choices: Collection[str]) -> str:
        if not isinstance(value, str) or value not in choices:
            self.fail(where, f"unknown value {show(value)}; valid choices: {', '.join(choices)}")
        return value

    def array(self, value: object, where: str) -> list[Any]:
        if not isinstance(value, list) or not value:
            self.fail(where, f"must be a non-empty array, got {show(value)}")
        return value

    def setting(self, key: str, value: object, where: str) -> Any:
        kind, check, *expected = TRIAL_SETTINGS[key]
        if kind == "scene":
            return self.scene(value, where)
        if kind == "str":
            return self.choice(value, where, check)
        if kind == "int":
            return self.integer(value, where, check, *expected)
        return self.number(value, where, check, *expected)

    def scene(self, value: object, where: str) -> str:
        """A shipped scene's name, or an .xml file relative to `base` (its absolute path)."""
        value = self.string(value, where)
        if not value.endswith(".xml"):
            try:
                load_scene(value)
            except SceneError as error:
                self.fail(where, str(error))
            return value
        path = (self.base / value).resolve()
        if not path.is_file():
            self.fail(
                where,
                f"scene file not found: {path} (a path relative to the "
                "conditions file, or a shipped scene name)",
            )
        return str(path)

    def imports(self, value: object, where: str) -> tuple[str, ...]:
        """Plugin modules, .py files made absolute (relative to `base`), imported here."""
        given = [self.string(v, where) for v in self.array(value, where)]
        specs = tuple(str((self.base / v).resolve()) if v.endswith(".py") else v for v in given)
        try:
            import_plugins(specs)
        except PluginError as error:
            self.fail(where, str(error))
        return specs


def show(value: object) -> str:
    """A value as an error message quotes it (a table as "a table")."""
    return repr(value) if not isinstance(value, dict) else "a table"
