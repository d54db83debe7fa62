"""The typed public surface: every public function, class constructor, method and property of
`macob` (its `__all__`), `macob.envs` and `macob.gym` is annotated, parameters and return; the
wheel ships `py.typed` (PEP 561) and every module of the source tree."""

from __future__ import annotations

import importlib
import inspect
import shutil
import subprocess
import sys
import zipfile
from collections.abc import Callable, Iterator
from pathlib import Path
from types import ModuleType

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("macob", "macob.envs", "macob.gym")


def unannotated(function: Callable[..., object]) -> list[str]:
    """The parameters (by name) and the return ("return") of `function` with no annotation;
    `self` and `cls` of a method need none."""
    signature = inspect.signature(function)
    missing = [
        name
        for i, (name, parameter) in enumerate(signature.parameters.items())
        if parameter.annotation is inspect.Parameter.empty
        and not (i == 0 and name in ("self", "cls"))
    ]
    if signature.return_annotation is inspect.Signature.empty:
        missing.append("return")
    return missing


def _own_members(cls: type) -> Iterator[tuple[str, object]]:
    """(qualified name, member) of the public methods, properties and constructors that `cls`
    and its macob base classes define (what a third-party base defines is its own business)."""
    for klass in cls.__mro__:
        if not klass.__module__.startswith("macob"):
            continue
        for name, member in vars(klass).items():
            if name.startswith("_") and name != "__init__":
                continue
            if isinstance(member, staticmethod | classmethod):
                member = member.__func__
            if isinstance(member, property):
                member = member.fget
            if inspect.isfunction(member):
                yield f"{klass.__module__}.{klass.__qualname__}.{name}", member


def _classes(value: object) -> list[type]:
    """The macob classes a public value stands for: itself if it is a class; for an instance of
    a macob class, that class and the classes its attributes hold (a `macob.envs.BACKENDS`
    entry's environment class)."""
    if inspect.isclass(value):
        return [value]
    if not type(value).__module__.startswith("macob"):
        return []
    held = getattr(value, "__dict__", {}).values()
    return [type(value), *(v for v in held if inspect.isclass(v))]


def public_callables(module: ModuleType) -> Iterator[tuple[str, Callable[..., object]]]:
    """(qualified name, function) for every function, and every class's own public method,
    property and constructor, among the module's `__all__` and the values of its public
    mappings (`macob.envs.BACKENDS`, `macob.ARCHITECTURES`)."""
    for name in module.__all__:
        value = getattr(module, name)
        values = list(value.values()) if isinstance(value, dict) else [value]
        for item in values:
            if inspect.isfunction(item):
                yield f"{item.__module__}.{item.__qualname__}", item
            for cls in _classes(item):
                yield from _own_members(cls)


def _modules() -> list[ModuleType]:
    modules = [importlib.import_module(name) for name in PACKAGES[:2]]
    pytest.importorskip("gymnasium")
    return [*modules, importlib.import_module("macob.gym")]


def test_the_check_finds_a_missing_annotation() -> None:
    def partly(a: int, b, *args, c: str = "", **kwargs) -> None:
        """Two parameters and the varargs without annotations."""

    def no_return(self, a: int):
        """A method-like function without a return annotation."""

    assert unannotated(partly) == ["b", "args", "kwargs"]
    assert unannotated(no_return) == ["return"]


def test_the_public_api_is_fully_annotated() -> None:
    found = dict(item for module in _modules() for item in public_callables(module))
    assert "macob.exploration.trial.explore" in found
    assert "macob.gym.goal_env.GoalEnv.compute_reward" in found
    assert "macob.envs.mujoco.MujocoEnv.__init__" in found  # a registry entry's class
    missing = {name: gaps for name, function in found.items() if (gaps := unannotated(function))}
    assert missing == {}


def _wheel(source: Path, dist: Path) -> subprocess.CompletedProcess[str]:
    """`pip wheel` of a source tree into dist/: with the running environment's setuptools when
    it can build the project (fast, offline), else in pip's isolated build environment (a fresh
    venv's setuptools may be older than pyproject's build requirement, or lack bdist_wheel)."""

    def run(*options: str) -> subprocess.CompletedProcess[str]:
        command = [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", *options]
        return subprocess.run(
            [*command, "-w", str(dist), str(source)], capture_output=True, text=True, timeout=300
        )

    built = run("--no-build-isolation")
    return built if built.returncode == 0 else run()


def test_the_wheel_ships_py_typed_and_every_module(tmp_path: Path) -> None:
    source = tmp_path / "source"
    source.mkdir()
    for name in ("pyproject.toml", "README.md", "LICENSE"):
        shutil.copy(ROOT / name, source / name)
    for name in ("macob", "models"):
        shutil.copytree(ROOT / name, source / name, ignore=shutil.ignore_patterns("__pycache__"))
    built = _wheel(source, tmp_path / "dist")
    assert built.returncode == 0, built.stderr
    (wheel,) = (tmp_path / "dist").glob("macob-*.whl")
    names = set(zipfile.ZipFile(wheel).namelist())
    assert "macob/py.typed" in names
    modules = {str(p.relative_to(ROOT)) for p in (ROOT / "macob").rglob("*.py")}
    assert modules - names == set()
    assert {f"macob/models/{p.name}" for p in (ROOT / "models").glob("*.xml")} <= names
