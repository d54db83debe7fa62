"""The rule-based simulation of the "mujoco" and "mujoco-3d" worlds: two models, the paper's
rules on the simulated hand.

Per control step: `ToolWorld.control` (servo targets; a held stick whose gripper changes state
is released), the physics steps (`macob.envs.servo`), then `mj_kinematics` and the paper's
grasp and attach rules on the *simulated* hand (`ToolWorld.apply_rules`). Contacts are off but
for the 3-D arm's links and finger boxes, which the scene's explicit pairs make collide with
the table top; a held stick passes through everything.

Two models. A movement runs on the arm-only model (`MujocoEnv.run_arm`) until the simulated hand
closes the gripper within tolerance of a stick's rest handle; from that control step on, it runs
on the tool model (`compile_tool_model`: the arm, the sticks and the objects a stick can catch)
with the rules, the arm's state handed over (from the start if an object is within a stick's
reach at rest). Each reset is one `mj_setState`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from typing import Any

import mujoco
import numpy as np

from macob.dmp import N_STEPS
from macob.envs.models import compile_models, compile_tool_model
from macob.envs.physics import PhysicsSettings
from macob.envs.prefix import ArmPrefix, Outcome
from macob.envs.render import playback
from macob.envs.simulated import SimulatedEnv
from macob.envs.world import ToolWorld
from macob.scene import Scene


def _dofs(model: mujoco.MjModel, joints: tuple[str, ...]) -> np.ndarray:
    """The dof addresses (n,) of named joints."""
    return model.jnt_dofadr[
        [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in joints]
    ].copy()


class RuleSimulation:
    """The two-model run of a rule-based MuJoCo world (see the module docstring).

    env: the environment it simulates for (a `MujocoEnv`, read as `SimulatedEnv`); `tools` is
    the tool model's world (`tool_model`),
    `worlds` the worlds it runs besides the environment's (they draw the stick noise from
    `env.rng`). `arm_first`: a movement starts on the arm-only model (no object is within a
    stick's reach at rest).
    """

    tools_touch = False  # (a held stick passes through everything: the speed limit ignores it)

    @staticmethod
    def compile(scene: Scene, physics: PhysicsSettings) -> tuple[mujoco.MjModel, mujoco.MjModel]:
        """The whole scene's simulated model and its arm-only copy (`compile_models`)."""
        return compile_models(scene, physics)

    def __init__(self, env: SimulatedEnv) -> None:
        self.env = env
        scene = env.scene
        model = compile_tool_model(scene, env.physics)
        movable = tuple(o for o in scene.objects if o.tolerance > 0)
        self.tools = ToolWorld(
            replace(scene, items=movable), model, mujoco.MjData(model), noise=env.noise, rng=env.rng
        )
        self.tool_model = model
        self.worlds = (self.tools,)
        self.arm_first = self.tools.quiet  # (at rest: no object within a stick's reach)
        self._tool_dofs = _dofs(model, scene.arm.joints)

    def config(self) -> dict[str, Any]:
        """What the strategy adds to the environment's record: nothing (its rules are the
        paper's)."""
        return {}

    def run(self, targets: np.ndarray, keep: list[bool]) -> Outcome:
        """One movement (targets (N_STEPS, n_joints + 1)) recorded at the steps marked in
        `keep`: on the arm-only model until a grasp, then on the tool model."""
        env = self.env
        prefix = env.run_arm(targets, keep) if self.arm_first else env.prefix(keep)
        if prefix.done:
            return prefix.outcome()
        return self._run_tools(targets, keep, prefix)

    def _hand_over(self, targets: np.ndarray, prefix: ArmPrefix) -> None:
        """Put the tool world at control step `prefix.step`, the arm in the arm-only world's
        state (the tools at rest: nothing has moved them yet)."""
        world, arm = self.tools, self.env.arm_world
        d = world.data
        world.control(targets[prefix.step - 1])  # (the gripper state before the step)
        assert prefix.state is not None
        qpos, qvel, warmstart, time = prefix.state
        d.qpos[world.joint_qpos] = qpos[arm.joint_qpos]
        d.qvel[self._tool_dofs] = qvel[self.env.arm_dofs]
        d.qacc_warmstart[self._tool_dofs] = warmstart[self.env.arm_dofs]
        d.time = time

    def _run_tools(self, targets: np.ndarray, keep: list[bool], prefix: ArmPrefix) -> Outcome:
        """The rest of a movement that may grasp, from control step `prefix.step` on, on the
        tool model with the rules (rows [0, prefix.rows) of the prefix's hand and joints are
        the arm-only model's)."""
        env = self.env
        hand, joints, start, j = prefix.hand, prefix.joints, prefix.step, prefix.rows
        n, dim = len(hand), env.scene.dim
        world = self.tools
        world.reset()
        if start:
            self._hand_over(targets, prefix)
        m, d = world.model, world.data
        k = env.physics.substeps
        servo = env.servo
        speed_limit = env.physics.speed_limit is not None
        ends = {s.name: np.empty((n, dim)) for s in env.scene.sticks}
        handles = {s.name: np.empty((n, dim)) for s in env.scene.sticks}
        objects = {o.name: np.empty((n, dim)) for o in world.objects}
        moved_at: dict[str, int] = {}  # item -> first recorded row where it has moved
        for t in range(start, N_STEPS):
            world.control(targets[t])
            held = bool(world.held.any())
            if speed_limit and servo.limited(world, targets[t]):
                servo.step(world, servo.plan(targets, t, held), held)
            else:
                mujoco.mj_step(m, d, k)
            world.apply_rules()
            if keep[t]:
                world.kinematics()
                hand[j] = d.site_xpos[world.hand, :dim]
                joints[j] = d.qpos[world.joint_qpos]
                for s, stick in enumerate(env.scene.sticks):
                    if world.grasped[s]:
                        moved_at.setdefault(stick.name, j)
                        ends[stick.name][j] = d.site_xpos[world.stick_ends[s], :dim]
                        handles[stick.name][j] = d.site_xpos[world.stick_handles[s], :dim]
                for o, item in enumerate(world.objects):
                    if world.caught[o]:
                        moved_at.setdefault(item.name, j)
                        objects[item.name][j] = d.xpos[world.object_bodies[o].body, :dim]
                j += 1
        world.check("a movement")
        moved = {}
        for name, track in (ends | objects).items():
            if name in moved_at:
                track[: moved_at[name]] = env.rest_positions[name]
                moved[name] = track
        for name, track in handles.items():
            if name in moved_at:
                track[: moved_at[name]] = env.rest_handles[name]
            else:
                track[:] = env.rest_handles[name]
        return hand, moved, handles, joints / np.pi

    def frames(
        self, m: np.ndarray, size: tuple[int, int], camera: str | None, steps: Sequence[int] | None
    ) -> np.ndarray:
        """Frames of one clipped command by kinematic playback of its simulated trajectory."""
        return playback(self.env, m, size, camera, steps)
