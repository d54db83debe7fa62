"""Modules that register architectures, models or choosers (`macob.exploration.registry`), imported
by name before a study names what they register.

An import is a module name on the Python path ("my_lab.babbling") or the path of a `.py` file
("competence_babbling.py", relative to the study's TOML file when it comes from one). A file is
imported under the name `macob_plugin_<stem>_<hash of its absolute path>`, once per process, so a
sweep's workers import it again where they run.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import sys
from collections.abc import Iterable
from pathlib import Path
from types import ModuleType


class PluginError(ValueError):
    """A plugin that cannot be imported; the message names it and why."""


def module_name(path: Path) -> str:
    """The name a plugin file is imported under (stable for one absolute path)."""
    digest = hashlib.sha256(str(path).encode()).hexdigest()[:10]
    return f"macob_plugin_{path.stem.replace('-', '_')}_{digest}"


def import_plugin(spec: str) -> ModuleType:
    """Import one plugin (a module name or an absolute `.py` path) and return the module."""
    if spec.endswith(".py"):
        path = Path(spec)
        if not path.is_file():
            raise PluginError(f"plugin file not found: {path}")
        name = module_name(path.resolve())
        if name in sys.modules:
            return sys.modules[name]
        found = importlib.util.spec_from_file_location(name, path)
        if found is None or found.loader is None:
            raise PluginError(f"cannot import the plugin file {path}: no loader for it")
        module = importlib.util.module_from_spec(found)
        sys.modules[name] = module
        try:
            found.loader.exec_module(module)
        except BaseException:
            del sys.modules[name]
            raise
        return module
    try:
        return importlib.import_module(spec)
    except ModuleNotFoundError as missing:
        raise PluginError(
            f"cannot import the plugin {spec!r}: no module {missing.name!r} on "
            "the Python path (a file must end in .py)"
        ) from None


def import_plugins(specs: Iterable[str]) -> None:
    """Import every plugin of `specs` (in order)."""
    for spec in specs:
        import_plugin(spec)
