"""macob: curiosity-driven tool-use discovery (IROS 2016 MACOB) in MuJoCo physics.

Public API:
    make_env(name, noise=0.0, seed=None, dmp="G", ...)   "reference", "mujoco", "mujoco-3d"
    explore(arch=..., env=..., iterations=..., seed=..., out=...)   one resumable trial
    explore(TrialConfig(arch=..., ...), out=...)         the same from one settings object
    TrialDir(path).status(config, evaluation)            absent / partial / damaged / explored /
                                                         evaluated / conflicting (TrialStatus)
    load_trial(path)                                     a trial's arrays and configuration
    exploration_cells(points, low=-2.0, high=2.0, bins=10)          Table I's measure
    load_scene(path)                                     an MJCF scene's items
    register_architecture(name, modular=, model=, choice=, interest="progress")   a new one
    register_sensorimotor_model / register_interest_model / register_chooser (name, ...)
    version()                                            the installed version, e.g. "0.1.0"

Each name (and each submodule) is imported on first use (PEP 562 `__getattr__`), so `import
macob` itself loads neither numpy nor MuJoCo: the `macob` command (`macob.launcher`) does those
imports where it can answer a Ctrl-C in one line.
"""

from importlib import import_module
from typing import Any

__version__ = "0.1.0"  # the one source: pyproject.toml reads it (dynamic version)

_PUBLIC = {  # public name -> the module that defines it
    "ARCHITECTURES": "macob.exploration.architectures",
    "SensoryLayout": "macob.layout",
    "TrialConfig": "macob.exploration.config",
    "TrialDir": "macob.exploration.trialdir",
    "TrialStatus": "macob.exploration.trialdir",
    "exploration_cells": "macob.evaluate.exploration",
    "exploration_curve": "macob.evaluate.exploration",
    "explore": "macob.exploration.trial",
    "load_scene": "macob.scene",
    "load_trial": "macob.exploration.store",
    "make_env": "macob.envs",
    "register_architecture": "macob.exploration.registry",
    "register_chooser": "macob.exploration.registry",
    "register_interest_model": "macob.exploration.registry",
    "register_sensorimotor_model": "macob.exploration.registry",
}


def __getattr__(name: str) -> Any:
    """A public name or a submodule, imported on first use."""
    if name in _PUBLIC:
        value = getattr(import_module(_PUBLIC[name]), name)
    elif not name.startswith("__"):
        try:
            value = import_module(f"{__name__}.{name}")
        except ModuleNotFoundError as missing:
            if missing.name != f"{__name__}.{name}":
                raise
            raise AttributeError(f"module {__name__!r} has no attribute {name!r}") from None
    else:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    """The module's names and the public names imported on first use."""
    return sorted({*globals(), *_PUBLIC})


def version() -> str:
    """macob's version: the installed package's metadata, else this source tree's __version__."""
    from importlib import metadata  # lazy: importing it costs more than the rest of `import macob`

    try:
        return metadata.version("macob")
    except metadata.PackageNotFoundError:
        return __version__


__all__ = [
    "ARCHITECTURES",
    "SensoryLayout",
    "TrialConfig",
    "TrialDir",
    "TrialStatus",
    "__version__",
    "exploration_cells",
    "exploration_curve",
    "explore",
    "load_scene",
    "load_trial",
    "make_env",
    "register_architecture",
    "register_chooser",
    "register_interest_model",
    "register_sensorimotor_model",
    "version",
]
