"""A trial directory on disk: configuration, checkpointed chunks of arrays, and the state.

    config.json          what defines the trial (architecture, environment, seed, ...) + versions
    chunk_<a>_<b>.npz    iterations [a, b): motor (n, motor_dim), sensory (n, sensory_dim),
                         module (n,) chosen module index, goal (n, sensory_dim) (NaN outside the
                         chooser's dims, all NaN for random iterations), interest (n, n_modules)
    state.json           the committed iteration count, the chunk files, the RNG states

Each chunk and then the state are written atomically, so the state always names complete chunks;
a chunk the state does not name is a leftover of an interrupted write and is ignored.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from macob.atomic import read_json, save_npz, write_json
from macob.layout import SensoryLayout, layout_of
from macob.scene import load_scene

ARRAYS = ("motor", "sensory", "module", "goal", "interest")


class TrialStore:
    """Reads and writes one trial directory."""

    def __init__(self, path: str | Path):
        self.path = Path(path)

    @property
    def config_path(self) -> Path:
        return self.path / "config.json"

    @property
    def state_path(self) -> Path:
        return self.path / "state.json"

    def exists(self) -> bool:
        return self.config_path.is_file()

    def config(self) -> dict:
        return read_json(self.config_path)

    def state(self) -> dict:
        if not self.state_path.is_file():
            return {"iterations": 0, "chunks": [], "rng": None}
        return read_json(self.state_path)

    def create(self, config: dict):
        self.path.mkdir(parents=True, exist_ok=True)
        write_json(self.config_path, config)

    def write_chunk(self, start: int, arrays: dict[str, np.ndarray], state: dict) -> dict:
        """Write iterations [start, start + n) and commit the new state; returns it."""
        n = len(arrays["motor"])
        name = f"chunk_{start:08d}_{start + n:08d}.npz"
        save_npz(self.path / name, **arrays)
        state = {**state, "iterations": start + n, "chunks": state["chunks"] + [name]}
        write_json(self.state_path, state)
        return state

    def load(self) -> dict[str, np.ndarray]:
        """The committed arrays, concatenated over the chunks."""
        parts = {key: [] for key in ARRAYS}
        for name in self.state()["chunks"]:
            with np.load(self.path / name) as chunk:
                for key in ARRAYS:
                    parts[key].append(chunk[key])
        if not parts["motor"]:
            return {}
        return {key: np.concatenate(values) for key, values in parts.items()}

    def remove_stale_chunks(self):
        """Delete chunk files the committed state does not name (interrupted writes)."""
        named = set(self.state()["chunks"])
        for path in self.path.glob("chunk_*.npz"):
            if path.name not in named:
                path.unlink()


@dataclass
class Trial:
    """A trial read from disk: the database of (m, s), module choices, goals and interests."""

    path: Path
    config: dict
    motor: np.ndarray
    sensory: np.ndarray
    module_index: np.ndarray
    goals: np.ndarray
    interests: np.ndarray

    @property
    def module_names(self) -> list[str]:
        return list(self.config["modules"])

    @cached_property
    def modules(self) -> np.ndarray:
        """Name of the module chosen at every iteration, (n,)."""
        return np.array(self.module_names)[self.module_index]

    @property
    def iterations(self) -> int:
        return len(self.motor)

    @property
    def finished(self) -> bool:
        return self.iterations >= self.config["iterations"]

    @cached_property
    def layout(self) -> SensoryLayout:
        return layout_of(load_scene(self.config["env"]["scene"]))


def load_trial(path: str | Path) -> Trial:
    """Load a trial directory written by `macob.explore` (finished or not)."""
    store = TrialStore(path)
    if not store.exists():
        raise FileNotFoundError(f"{path} is not a trial directory (no config.json)")
    config = store.config()
    arrays = store.load()
    if not arrays:
        n_modules = len(config["modules"])
        motor_dim, sensory_dim = config["motor_dim"], config["sensory_dim"]
        arrays = {"motor": np.empty((0, motor_dim)), "sensory": np.empty((0, sensory_dim)),
                  "module": np.empty(0, dtype=np.int16), "goal": np.empty((0, sensory_dim)),
                  "interest": np.empty((0, n_modules))}
    return Trial(path=Path(path), config=config, motor=arrays["motor"],
                 sensory=arrays["sensory"], module_index=arrays["module"],
                 goals=arrays["goal"], interests=arrays["interest"])
