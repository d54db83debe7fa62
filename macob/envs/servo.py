"""The arm's servo in a MuJoCo world: when a control step runs under the speed limit, and how.

A scene's `speed_limit` numeric (m/s; the 3-D and contact scenes) limits how fast the arm moves
where it may touch something: near the table (the planes of its explicit pairs: the 3-D scenes'
table top) and, in the contact worlds (`tools_touch`), from a movement's first grasp on. Such a
control step ramps the servo targets over as many physics steps as keep every arm point under
the limit (`macob.envs.physics.servo_steps`, `step_servo`, compiled in `macob.envs.ramp`); the
other steps run `substeps` plain physics steps.
"""

from __future__ import annotations

import mujoco
import numpy as np

from macob.envs.physics import (
    LEAD_STEPS,
    PhysicsSettings,
    TableClearance,
    chain_lengths,
    hand_reach,
    servo_steps,
    step_servo,
)
from macob.envs.ramp import LOADED, Ramp, ramp_steps
from macob.envs.world import ToolWorld
from macob.scene import Scene

# near the table: a point's clearance <= NEAR_TABLE[0] * (how far the step can lower it)
# + NEAR_TABLE[1] m (the servo's joint path is close to straight, not exactly)
NEAR_TABLE = (1.25, 0.005)

Plan = tuple[np.ndarray, np.ndarray, int]  # (start, goal (n_joints,) rad, physics steps)


class Servo:
    """The speed-limited servo of one MuJoCo world's models.

    physics: the world's settings (its `speed_limit` None: never limited); model / data: the
    whole scene's (for the arm's reach); tools_touch: the limit binds from a movement's first
    grasp on (the contact worlds). `watch(world)` makes a world's table known (`tables`) and its
    compiled ramp (`ramps`) before its control steps ask `limited`.
    """

    def __init__(
        self,
        scene: Scene,
        physics: PhysicsSettings,
        model: mujoco.MjModel,
        data: mujoco.MjData,
        hand: int,
        tools_touch: bool,
    ) -> None:
        self.physics = physics
        self.tools_touch = tools_touch
        self._joints = scene.arm.joints
        self.tables: dict[ToolWorld, TableClearance] = {}
        self.ramps: dict[ToolWorld, Ramp] = {}
        chain = chain_lengths(model, scene.arm.joints)
        reach = hand_reach(model, data, hand)
        # per joint, a bound on the distance to the farthest point it moves (free, held)
        self.radii = chain + reach
        self.radii_held = chain + max([s.length for s in scene.sticks] + [reach])

    def watch(self, world: ToolWorld) -> None:
        """Know the table of `world`'s model (its explicit pairs with world planes)."""
        self.tables[world] = TableClearance(world.model, self._joints)
        if LOADED and self._compiled_ramp_agrees(world):
            self.ramps[world] = Ramp(world.model, world.data, world.servo, world.joint_qpos)

    def _compiled_ramp_agrees(self, world: ToolWorld) -> bool:
        """The self-check of the compiled ramp on `world`'s model (it calls libmujoco through
        the bindings' struct addresses, not their API): one ramp from the rest pose, compiled
        and readable, on two fresh MjData, must leave the same state bit for bit; else this
        world runs the readable `step_servo`."""
        m = world.model
        plan = (np.zeros(len(self._joints)), np.full(len(self._joints), 0.2), 12)
        reach = LEAD_STEPS * (self.physics.speed_limit or 1.0) * self.physics.timestep
        a, b = mujoco.MjData(m), mujoco.MjData(m)
        Ramp(m, a, world.servo, world.joint_qpos).step(plan, self.radii, reach)
        step_servo(m, b, world.servo, world.joint_qpos, plan, self.radii, reach)
        return all(
            np.array_equal(getattr(a, k), getattr(b, k)) for k in ("qpos", "qvel", "ctrl", "time")
        )

    def limited(self, world: ToolWorld, target: np.ndarray) -> bool:
        """Whether the coming control step of `world` (DMP target (n_joints + 1,), units of pi)
        runs under the speed limit: in a contact world once a stick has been grasped; near the
        table when a colliding point of the arm is within NEAR_TABLE of the table top, given
        how far the move to the target can lower it (positions made current here). A held
        stick's reach is not the table's concern: the rule-based sticks pass through it."""
        if self.physics.speed_limit is None:
            return False
        if self.tools_touch and world.grasped.any():
            return True
        table = self.tables[world]
        if not table.has_table:
            return False
        d = world.data
        mujoco.mj_kinematics(world.model, d)
        return table.near_fast(d, np.pi * target[:-1] - d.qpos[world.joint_qpos], *NEAR_TABLE)

    def plan(self, targets: np.ndarray, t: int, held: bool) -> Plan:
        """(start, goal (n_joints,) rad, physics steps) of control step t under the speed
        limit: the ramp from the previous step's DMP target (the rest pose's at t = 0) to this
        one's; `held`: a stick is held (it reaches farther than the hand)."""
        start = np.pi * targets[t - 1, :-1] if t else np.zeros(targets.shape[1] - 1)
        goal = np.pi * targets[t, :-1]
        radii, physics = self.radii_held if held else self.radii, self.physics
        assert physics.speed_limit is not None
        steps = ramp_steps(
            goal - start, radii, physics.speed_limit, physics.timestep, physics.substeps
        )
        if steps < 0:  # (a ramp length on an integer: numpy's sum decides, as it always did)
            steps = int(servo_steps(goal - start, radii, physics))
        return start, goal, int(steps)

    def step(
        self, world: ToolWorld, plan: Plan, held: bool, first: int = 0, last: int | None = None
    ) -> None:
        """Physics steps [first, last) of a speed-limited control step of `world` (`plan` from
        `plan`), compiled (`macob.envs.ramp`) where its self-check passed."""
        assert self.physics.speed_limit is not None
        radii = self.radii_held if held else self.radii
        reach = LEAD_STEPS * self.physics.speed_limit * self.physics.timestep
        ramp = self.ramps.get(world)
        if ramp is None:
            step_servo(
                world.model,
                world.data,
                world.servo,
                world.joint_qpos,
                plan,
                radii,
                reach,
                first,
                last,
            )
        else:
            ramp.step(plan, radii, reach, first, last)
