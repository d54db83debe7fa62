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
from dataclasses import dataclass

import numpy as np

from macob.arrays import finite_array
from macob.dmp import DEFAULT_VARIANT, check_variant, rollout_many
from macob.layout import SensoryLayout, layout_of
from macob.limits import MAX_NOISE, check_float
from macob.scene import Scene, scene_name


def wrap(angle):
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


class Environment(ABC):
    """A tool-use world: `execute(m) -> s`, batched `execute_many`, `trajectory`, `layout`.

    `space_dims` lists the scene dimensions a backend simulates (2: planar, 3: spatial); a
    scene of another dimension is refused with a ValueError.
    """

    name: str = ""
    space_dims: tuple[int, ...] = (2, 3)

    def __init__(self, scene: Scene, noise: float = 0.0, seed=None, dmp: str = DEFAULT_VARIANT):
        if scene.dim not in self.space_dims:
            raise ValueError(
                f"the {self.name!r} environment simulates {' or '.join(map(str, self.space_dims))}"
                f"-D scenes; {scene.path.name} is {scene.dim}-D (space_dim {scene.dim}): use "
                f"make_env('mujoco', scene={scene_name(scene.path)!r})")
        noise = check_float(noise, "noise", 0.0, MAX_NOISE, "stick-angle std, units of pi")
        self.scene = scene
        self.noise = noise
        self.dmp = check_variant(dmp)
        self._rng = np.random.default_rng(seed)
        self.layout: SensoryLayout = layout_of(scene)
        self.motor_dim = 3 * (len(scene.arm.joints) + 1)
        self.sensory_dim = self.layout.dim
        self._steps = np.array(scene.sample_steps)

    @property
    def rng(self) -> np.random.Generator:
        """The environment's random stream (animals, stick-angle noise); see `reset_rng`."""
        return self._rng

    def reset_rng(self, seed=None) -> None:
        """Restart the random stream from `seed`: an int, a `SeedSequence`, None (fresh
        entropy), or a `Generator` used as is (a trial's, a Gymnasium env's `np_random`)."""
        self._rng = np.random.default_rng(seed)

    def config(self) -> dict:
        """What defines this environment, for trial records (JSON-serialisable)."""
        return {"env": self.name, "noise": self.noise, "dmp": self.dmp,
                "scene": scene_name(self.scene.path)}

    def check_motor(self, motor, batch: bool) -> np.ndarray:
        """Validate motor command(s) and clip them to [-1, 1].

        motor: (motor_dim,) or, with batch, (n, motor_dim); NaN / inf and wrong shapes raise.
        """
        motor = finite_array(motor, self.motor_dim, "motor command", (2,) if batch else (1,))
        return np.clip(motor, -1.0, 1.0)

    def targets(self, motor: np.ndarray) -> np.ndarray:
        """DMP targets of clipped motor commands (n, motor_dim) -> (n, T, n_dofs) in [-1, 1]."""
        return np.clip(rollout_many(motor, self.dmp), -1.0, 1.0)

    def sample(self, positions: dict[str, np.ndarray], gripper: np.ndarray,
               out: np.ndarray | None = None, at=None) -> np.ndarray:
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
            block = s[:, sub.start:sub.stop].reshape(n, len(sub.components), sub.n_samples)
            c = track.shape[-1]
            block[:, :c] = track.transpose(0, 2, 1)
            if "gripper" in sub.components:
                block[:, c] = gripper[:, at]
        return np.clip(s, -self.layout.bound, self.layout.bound, out=s)

    def execute(self, m) -> np.ndarray:
        """One movement: m (motor_dim,) in [-1, 1] (clipped) -> s (sensory_dim,)."""
        return self._execute(self.check_motor(m, batch=False)[None])[0]

    def execute_many(self, motor) -> np.ndarray:
        """Independent movements: motor (n, motor_dim) -> s (n, sensory_dim), vectorised."""
        return self._execute(self.check_motor(motor, batch=True))

    def trajectory(self, m) -> Trajectory:
        """The per-step record of one movement (same rules and random stream as `execute`)."""
        return self._trajectory(self.check_motor(m, batch=False))

    @abstractmethod
    def _execute(self, motor: np.ndarray) -> np.ndarray:
        """Run clipped commands (n, motor_dim) -> (n, sensory_dim)."""

    @abstractmethod
    def _trajectory(self, m: np.ndarray) -> Trajectory:
        """Record one clipped command."""
