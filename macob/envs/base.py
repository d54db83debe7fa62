"""The environment interface shared by every backend, and what the backends have in common.

An environment turns a motor command m (DMP parameters in [-1, 1]) into a sensory vector s:
clip m, roll out the DMP, clip the joint / gripper targets to [-1, 1], run the movement, sample
every item at the scene's sample steps and clip to the sensory bound. Everything is reset
before each movement. Randomness (animals, stick-angle noise) comes from `env.rng`, a
`numpy.random.Generator` owned by the environment, seeded at construction (`seed=`) or by
`env.reset_rng(seed)`.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from macob.arrays import finite_array
from macob.dmp import DEFAULT_VARIANT, check_variant, rollout_many
from macob.layout import SensoryLayout, layout_of
from macob.limits import MAX_NOISE, check_float
from macob.scene import Scene, load_scene, scene_name


def wrap(angle: Any) -> np.ndarray:
    """Wrap angle(s) in units of pi to [-1, 1): ((a + 1) mod 2) - 1 (spec 2.2)."""
    return np.mod(angle + 1.0, 2.0) - 1.0


@dataclass(frozen=True)
class Trajectory:
    """Per-step record of one movement, for plots and videos.

    joints: (T, n_joints) arm joint angles relative to the parent link, units of pi
    gripper: (T,) gripper state, +1 open / -1 closed
    positions: item name -> (T, c) position of each sensory item (hand, stick ends, objects,
        animals, statics), in the order of the layout; c = the scene's dim (2 or 3)
    handles: stick name -> (T, c) handle position
    sensory: (dim,) the sensory vector of the movement
    """

    joints: np.ndarray
    gripper: np.ndarray
    positions: dict[str, np.ndarray]
    handles: dict[str, np.ndarray]
    sensory: np.ndarray


@dataclass(frozen=True)
class Backend:
    """One entry of the backend registry (`macob.envs.BACKENDS`): a world by name.

    name: the registry key, config.json's "env"; scene: the default scene (a shipped scene
    name); environment: the `Environment` class that builds the world; simulation: the MuJoCo
    environment's simulation strategy (None for a class that is its own simulator: the
    reference); semantics: per scene dimension the backend simulates (2, 3), the version of
    what it computes, config.json's "semantics" (bumped when a change alters results, so that
    no study mixes trials of two versions). Calling an entry builds its world:
    `BACKENDS["mujoco-3d"](seed=0)` is `make_env("mujoco-3d", seed=0)`.
    """

    name: str
    scene: str
    environment: Callable[..., Environment]
    simulation: Any
    semantics: dict[int, int] = field(hash=False)

    @property
    def space_dims(self) -> tuple[int, ...]:
        """The scene dimensions the backend simulates (2: planar, 3: spatial)."""
        return tuple(self.semantics)

    def __call__(self, **kwargs: Any) -> Environment:
        return self.environment(backend=self, **kwargs)

    def resolve_scene(self, scene: Scene | str | Path | None) -> Scene:
        """The scene of a world: None (the backend's default), a shipped scene name, an MJCF
        path or a `Scene`; one of another dimension than the backend simulates is refused."""
        scene = self.scene if scene is None else scene
        scene = scene if isinstance(scene, Scene) else load_scene(scene)
        if scene.dim not in self.semantics:
            dims = " or ".join(map(str, self.space_dims))
            raise ValueError(
                f"the {self.name!r} environment simulates {dims}-D scenes; {scene.path.name} is "
                f"{scene.dim}-D (space_dim {scene.dim}): use make_env('mujoco', "
                f"scene={scene_name(scene.path)!r})"
            )
        return scene


class Environment(ABC):
    """A tool-use world: `execute(m) -> s`, batched `execute_many`, `trajectory`, `layout`.

    `backend` is the registry entry the world was built from (its name, default scene,
    simulated dimensions and semantics version); `name` is the backend's name.
    """

    def __init__(
        self,
        backend: Backend,
        scene: Scene | str | Path | None = None,
        noise: float = 0.0,
        seed: Any = None,
        dmp: str = DEFAULT_VARIANT,
    ) -> None:
        scene = backend.resolve_scene(scene)
        noise = check_float(noise, "noise", 0.0, MAX_NOISE, "stick-angle std, units of pi")
        self.backend = backend
        self.scene = scene
        self.noise = noise
        self.dmp = check_variant(dmp)
        self._rng = np.random.default_rng(seed)
        self.layout: SensoryLayout = layout_of(scene)
        self.motor_dim = 3 * (len(scene.arm.joints) + 1)
        self.sensory_dim = self.layout.dim
        self._steps = np.array(scene.sample_steps)

    @property
    def name(self) -> str:
        """The backend's name (config.json's "env")."""
        return self.backend.name

    @property
    def semantics(self) -> int:
        """The version of what this world computes (the backend's, for the scene's dimension)."""
        return self.backend.semantics[self.scene.dim]

    @property
    def rng(self) -> np.random.Generator:
        """The environment's random stream (animals, stick-angle noise); see `reset_rng`."""
        return self._rng

    def reset_rng(self, seed: Any = None) -> None:
        """Restart the random stream from `seed`: an int, a `SeedSequence`, None (fresh
        entropy), or a `Generator` used as is (a trial's, a Gymnasium env's `np_random`)."""
        self._rng = np.random.default_rng(seed)

    def config(self) -> dict[str, Any]:
        """What defines this environment, for trial records (JSON-serialisable): the backend,
        noise, DMP variant, scene and semantics version (`macob.envs.upgrade_config` reads
        the records written before the version)."""
        return {
            "env": self.name,
            "noise": self.noise,
            "dmp": self.dmp,
            "scene": scene_name(self.scene.path),
            "semantics": self.semantics,
        }

    def check_motor(self, motor: Any, batch: bool) -> np.ndarray:
        """Validate motor command(s) and clip them to [-1, 1].

        motor: (motor_dim,) or, with batch, (n, motor_dim); NaN / inf and wrong shapes raise.
        """
        motor = finite_array(motor, self.motor_dim, "motor command", (2,) if batch else (1,))
        return np.clip(motor, -1.0, 1.0)

    def targets(self, motor: np.ndarray) -> np.ndarray:
        """DMP targets of clipped motor commands (n, motor_dim) -> (n, T, n_dofs) in [-1, 1]."""
        return np.clip(rollout_many(motor, self.dmp), -1.0, 1.0)

    def sample(
        self,
        positions: dict[str, np.ndarray],
        gripper: np.ndarray,
        out: np.ndarray | None = None,
        at: Any = None,
    ) -> np.ndarray:
        """Sensory vectors from per-step tracks: name -> (n, T, c), gripper (n, T) -> (n, dim).

        The tracks are sampled at the scene's sample steps, or at `at` (`slice(None)` for
        tracks that hold only the samples). Only the subspaces named in `positions` are
        written, into `out` when given (the other blocks keep their values); the result is
        clipped to the sensory bound.
        """
        at = self._steps if at is None else at
        n = gripper.shape[0]
        s = np.empty((n, self.sensory_dim)) if out is None else out
        for sub in self.layout.subspaces:
            if sub.name not in positions:
                continue
            track = positions[sub.name][:, at]
            block = s[:, sub.start : sub.stop].reshape(n, len(sub.components), sub.n_samples)
            c = track.shape[-1]
            block[:, :c] = track.transpose(0, 2, 1)
            if "gripper" in sub.components:
                block[:, c] = gripper[:, at]
        return np.clip(s, -self.layout.bound, self.layout.bound, out=s)

    def execute(self, m: Any) -> np.ndarray:
        """One movement: m (motor_dim,) in [-1, 1] (clipped) -> s (sensory_dim,)."""
        return self._execute(self.check_motor(m, batch=False)[None])[0]

    def execute_many(self, motor: Any) -> np.ndarray:
        """Independent movements: motor (n, motor_dim) -> s (n, sensory_dim), vectorised."""
        return self._execute(self.check_motor(motor, batch=True))

    def trajectory(self, m: Any) -> Trajectory:
        """The per-step record of one movement (same rules and random stream as `execute`)."""
        return self._trajectory(self.check_motor(m, batch=False))

    @abstractmethod
    def _execute(self, motor: np.ndarray) -> np.ndarray:
        """Run clipped commands (n, motor_dim) -> (n, sensory_dim)."""

    @abstractmethod
    def _trajectory(self, m: np.ndarray) -> Trajectory:
        """Record one clipped command."""
