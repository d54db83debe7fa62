"""What a MuJoCo movement's run gives: its start on the arm-only model and its outcome."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from macob.dmp import N_STEPS

# the hand (n, dim), {moved item: track (n, dim)}, the stick handles {name: (n, dim)} (None:
# all at rest) and the joints (n, n_joints) units of pi, at the n recorded control steps
Outcome = tuple[np.ndarray, dict[str, np.ndarray], dict[str, np.ndarray] | None, np.ndarray]


@dataclass
class ArmPrefix:
    """A movement's start on the arm-only model (`MujocoEnv.run_arm`).

    step: the control step whose closing gripper is near a stick's rest handle (N_STEPS: none,
    the movement is over; 0 before anything ran); rows: the rows of `hand` (n, dim) and
    `joints` (n, n_joints) rad written (the recorded steps before `step`); state: (qpos, qvel,
    qacc_warmstart, time) of the arm-only model just before that step's physics steps (None
    without a grasp).
    """

    step: int
    rows: int
    state: tuple[np.ndarray, np.ndarray, np.ndarray, float] | None
    hand: np.ndarray
    joints: np.ndarray

    @property
    def done(self) -> bool:
        """Whether the movement ran to its end without a grasp."""
        return self.step == N_STEPS

    def outcome(self) -> Outcome:
        """What a movement without a grasp gives: the hand, nothing moved, no handle track,
        the joints (units of pi)."""
        return self.hand, {}, None, self.joints / np.pi
