"""macob: curiosity-driven tool-use discovery (IROS 2016 MACOB) in MuJoCo physics.

Public API:
    make_env(name, noise=0.0, seed=None, dmp="G", ...)   environments ("reference", "mujoco")
    load_scene(path)                                     an MJCF scene's items and layout
"""

from macob.envs import make_env
from macob.layout import SensoryLayout
from macob.scene import load_scene

__version__ = "0.1.0"

__all__ = ["SensoryLayout", "__version__", "load_scene", "make_env"]
