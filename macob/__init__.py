"""macob: curiosity-driven tool-use discovery (IROS 2016 MACOB) in MuJoCo physics.

Public API:
    make_env(name, noise=0.0, seed=None, dmp="G", ...)   "reference", "mujoco", "mujoco-3d"
    explore(arch=..., env=..., iterations=..., seed=..., out=...)   one resumable trial
    load_trial(path)                                     a trial's arrays and configuration
    exploration_cells(points, low=-2.0, high=2.0, bins=10)          Table I's measure
    load_scene(path)                                     an MJCF scene's items
    version()                                            the installed version, e.g. "0.1.0"
"""

from importlib import metadata

from macob.envs import make_env
from macob.evaluate.exploration import exploration_cells, exploration_curve
from macob.explore.architectures import ARCHITECTURES
from macob.explore.store import load_trial
from macob.explore.trial import explore
from macob.layout import SensoryLayout
from macob.scene import load_scene

__version__ = "0.1.0"   # the one source: pyproject.toml reads it (dynamic version)


def version() -> str:
    """macob's version: the installed package's metadata, else this source tree's __version__."""
    try:
        return metadata.version("macob")
    except metadata.PackageNotFoundError:
        return __version__


__all__ = ["ARCHITECTURES", "SensoryLayout", "__version__", "exploration_cells",
           "exploration_curve", "explore", "load_scene", "load_trial", "make_env", "version"]
