"""What a rule-based simulation strategy (`macob.envs.rulebased.RuleSimulation`) reads of the
MuJoCo environment it runs for: `macob.envs.mujoco.MujocoEnv` has it, and the strategy names
this protocol rather than the class, so that the environment module (which builds its
strategy) and the strategy's module do not import each other."""

from __future__ import annotations

from typing import Protocol

import numpy as np

from macob.envs.physics import PhysicsSettings
from macob.envs.prefix import ArmPrefix
from macob.envs.servo import Servo
from macob.envs.world import ToolWorld
from macob.scene import Scene


class SimulatedEnv(Protocol):
    """The environment's scene, physics, noise and random stream, its arm-only world (arm_dofs:
    the arm joints' dof addresses (n_joints,) in it), its servo, the sticks' and objects' rest
    positions (name -> (dim,) m) and the sticks' rest handles, and the arm-only start of a
    movement (`run_arm`, `prefix`; keep: which control steps to record)."""

    @property
    def scene(self) -> Scene: ...

    @property
    def physics(self) -> PhysicsSettings: ...

    @property
    def noise(self) -> float: ...

    @property
    def rng(self) -> np.random.Generator: ...

    @property
    def arm_world(self) -> ToolWorld: ...

    @property
    def arm_dofs(self) -> np.ndarray: ...

    @property
    def servo(self) -> Servo: ...

    @property
    def rest_positions(self) -> dict[str, np.ndarray]: ...

    @property
    def rest_handles(self) -> dict[str, np.ndarray]: ...

    def run_arm(self, targets: np.ndarray, keep: list[bool]) -> ArmPrefix:
        """The movement on the arm-only model until a grasp (or its end)."""
        ...

    def prefix(self, keep: list[bool]) -> ArmPrefix:
        """A movement before its first control step."""
        ...
