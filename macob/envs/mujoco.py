"""The MuJoCo environment: the paper's world simulated in MuJoCo physics, one class for every
MuJoCo backend (`make_env("mujoco")`, "mujoco-3d", "mujoco-contact", "mujoco-3d-contact").

A backend is an entry of the registry (`macob.envs.base.Backend`): a default scene, a
simulation strategy and a semantics version. `MujocoEnv` holds one `PhysicsSettings`, the
scene's simulated model, its arm-only copy and the strategy, which runs a movement:

- `macob.envs.rulebased.RuleSimulation` ("mujoco", "mujoco-3d"): the paper's grasp and attach
  rules on the simulated hand, a held stick passing through everything;
- `macob.envs.contact.ContactSimulation` ("mujoco-contact", "mujoco-3d-contact"): tools push,
  a magnet pulls, hook-and-loop sticks on contact.

Positions are the scene's `dim` world coordinates (x, y or x, y, z); the arm chain, its joint
axes and the grasp alignment come from the model. Per control step (one of the 50 DMP samples)
the hinge servos (position actuators) get the clipped DMP joint targets (units of pi -> rad),
then `substeps` physics steps of `timestep` each run (`macob.envs.physics`; under the scene's
speed limit, a ramp of more steps: `macob.envs.servo`). Animals random-walk in x and y from
`env.rng` (std 0.01 per step; on the table in 3-D); statics are fixed; there is no gravity in
the rule-based worlds.

Both strategies start a movement on the arm-only model (`run_arm`: tools, animals and statics
removed; they are decoupled from the arm while nothing is grasped, so the arm moves the same,
to rounding) until the simulated hand closes the gripper within tolerance of a stick's rest
handle. Sensory vectors are read from the simulation at the scene's sample steps; an item that
has not moved yet reports the scene's exact rest constants, so unmoved items are bit-identical
from call to call (and, in 2-D, equal to the reference env's). Animals are the random walk
itself (nothing in the physics depends on them). `execute`, `execute_many` and `trajectory`
take the same path for the same command and consume `env.rng` in the same order (the animals'
walk, then the stick noise step by step): their results are bit-identical for the same seed.

A movement whose simulation blows up (`SimulationError`: MuJoCo warned of a diverging
acceleration, or the state is not finite) is simulated again from its start at half the
timestep with twice the substeps (`MujocoEnv.finer`, the same control steps, the gains and
solrefs derived from the timestep), its stick-noise draws made again from the same point of
`env.rng`, up to `REFINEMENTS` times (h / 2, then h / 4); only then is the error raised. Every
movement that does not blow up is simulated exactly as before (today's trials are unchanged);
one that does no longer ends its trial. Seen in `mujoco-3d-contact`, where a held stick driven
into the table with a hook-and-loop object stuck to its end can diverge at h = 2 ms. Rendering
refines the same way (a contact world's frames are its own simulation of the movement).
MuJoCo's own warning printer is off while a movement runs (`macob.envs.physics.warnings_counted`):
a refined movement leaves no "simulation is unstable" lines on stderr and no MUJOCO_LOG.TXT.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import asdict, replace
from pathlib import Path
from typing import Any, TypeVar

import mujoco
import numpy as np

from macob.dmp import DEFAULT_VARIANT, N_STEPS
from macob.envs.base import Backend, Environment, Trajectory
from macob.envs.physics import (
    PhysicsSettings,
    SimulationError,
    physics_settings,
    scene_numeric,
    warnings_counted,
)
from macob.envs.prefix import ArmPrefix, Outcome
from macob.envs.render import RenderMixin
from macob.envs.rulebased import RuleSimulation
from macob.envs.servo import Servo
from macob.envs.world import ToolWorld
from macob.scene import Scene

__all__ = [
    "MUJOCO",
    "MUJOCO_3D",
    "Mujoco3DEnv",
    "MujocoEnv",
    "PhysicsSettings",
    "SimulationError",
    "ToolWorld",
]

T = TypeVar("T")
REFINEMENTS = 2  # times a blown-up movement is simulated again, each at half the timestep


def _hinge_dofs(model: mujoco.MjModel, joints: tuple[str, ...]) -> np.ndarray:
    """The dof addresses (n,) of the arm's joints, which must be hinges or slides."""
    ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j) for j in joints]
    kinds = (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE))
    if any(model.jnt_type[i] not in kinds for i in ids):
        raise ValueError(f"the arm's joints {joints} must be hinges or slides")
    return model.jnt_dofadr[ids].copy()


class MujocoEnv(RenderMixin, Environment):
    """`make_env("mujoco")` and the other MuJoCo backends: the paper's world in MuJoCo physics,
    the same interface as "reference".

    noise: stick-angle std (units of pi); seed: of `env.rng` (animals, noise); dmp: "A", "B" or
    "G"; scene: a shipped scene name, an MJCF path or a `Scene` (default: the backend's);
    physics: a `PhysicsSettings`, or its fields as keywords (timestep (s), substeps (per control
    step), servo_kp, servo_kv, solref, solimp, speed_limit: see `macob.envs.physics`);
    backend: the registry entry (default `MUJOCO`).

    `model` / `data` / `world` are the whole scene's simulated model (what a dm_control episode
    of `macob.envs.control` steps); movements start on `arm_model`. `simulation` is the
    backend's strategy; `servo` the speed-limited servo. `fast_movements` counts the movements
    that ran on `arm_model` alone (no grasp), for tests and benchmarks of that path;
    `refined_movements` those simulated again at a finer timestep (`finer`) after a blow-up,
    `refinements` how many times more a movement may be refined (`REFINEMENTS`).
    """

    def __init__(
        self,
        noise: float = 0.0,
        seed: Any = None,
        dmp: str = DEFAULT_VARIANT,
        scene: Scene | str | Path | None = None,
        *,
        backend: Backend | None = None,
        physics: PhysicsSettings | None = None,
        **keywords: Any,
    ) -> None:
        super().__init__(
            MUJOCO if backend is None else backend, scene, noise=noise, seed=seed, dmp=dmp
        )
        scene = self.scene
        strategy = self.backend.simulation
        self.physics = physics_settings(physics, **keywords)
        self.model, self.arm_model = strategy.compile(scene, self.physics)
        if self.physics.speed_limit is None:  # (the scene's, if it declares one)
            self.physics = replace(
                self.physics, speed_limit=scene_numeric(self.model, "speed_limit")
            )
        self.data = mujoco.MjData(self.model)
        self.world = ToolWorld(scene, self.model, self.data, noise=self.noise, rng=self.rng)
        mujoco.mj_forward(self.model, self.data)  # the rest state, cameras and lights included
        self.arm_world = ToolWorld(
            replace(scene, sticks=(), items=()), self.arm_model, mujoco.MjData(self.arm_model)
        )
        self.steps_per_movement = N_STEPS * self.physics.substeps
        self._dim = dim = scene.dim
        self._handles = np.array([s.handle for s in scene.sticks]).reshape(-1, dim)
        self._tol2 = np.array([s.tolerance for s in scene.sticks]) ** 2
        self.arm_dofs = _hinge_dofs(self.arm_model, scene.arm.joints)
        self._animal_start = np.array([a.position for a in scene.animals]).reshape(-1, dim)
        self._index = {
            sub.name: np.arange(sub.start, sub.start + dim * sub.n_samples).reshape(dim, -1)
            for sub in self.layout.subspaces
        }
        hand = self.layout["hand"]
        self._hand_index = self._index["hand"]
        self._gripper_index = np.arange(hand.start + dim * hand.n_samples, hand.stop)
        self._animal_index = np.array([self._index[a.name] for a in scene.animals])
        self._sample_step = np.zeros(N_STEPS, dtype=bool)
        self._sample_step[self._steps] = True
        self.rest_positions = {s.name: s.end for s in scene.sticks} | {
            i.name: i.position for i in scene.items
        }
        self._rest = np.zeros(self.sensory_dim)
        for name, position in self.rest_positions.items():
            self._rest[self._index[name]] = np.asarray(position)[:, None]
        self.rest_handles = {s.name: s.handle for s in scene.sticks}
        self.fast_movements = 0
        self.refinements = REFINEMENTS
        self.refined_movements = 0
        self._finer: MujocoEnv | None = None
        self.servo = Servo(
            scene, self.physics, self.model, self.data, self.world.hand, strategy.tools_touch
        )
        self.simulation = strategy(self)
        for world in (self.arm_world, self.world, *self.simulation.worlds):
            self.servo.watch(world)

    def reset_rng(self, seed: Any = None) -> None:
        super().reset_rng(seed)
        for world in (self.world, *self.simulation.worlds):
            world.rng = self.rng  # the worlds draw the stick noise from it

    def config(self) -> dict[str, Any]:
        physics = asdict(self.physics)
        physics["solref"] = list(self.physics.solref_resolved)
        physics["solimp"] = list(self.physics.solimp)
        servo = self.world.servo
        physics["servo_kp"] = self.model.actuator_gainprm[servo, 0].tolist()
        physics["servo_kv"] = (-self.model.actuator_biasprm[servo, 2]).tolist()
        if self.physics.speed_limit is None:
            del physics["speed_limit"]  # (the rule-based 2-D world's records stay as they were)
        return super().config() | {"physics": physics} | self.simulation.config()

    # -- one movement -----------------------------------------------------------------------
    def prefix(self, keep: list[bool]) -> ArmPrefix:
        """A movement before its first control step: room for the steps marked in `keep`."""
        n = sum(keep)
        return ArmPrefix(
            0, 0, None, np.empty((n, self._dim)), np.empty((n, len(self.scene.arm.joints)))
        )

    def run_arm(self, targets: np.ndarray, keep: list[bool]) -> ArmPrefix:
        """Run a movement (targets (N_STEPS, n_joints + 1)) on the arm-only model, recording
        the hand and joints (rad) of the steps marked in `keep`, until the simulated hand
        closes the gripper within tolerance of a stick's rest handle (see `ArmPrefix`)."""
        prefix = self.prefix(keep)
        hand, joints = prefix.hand, prefix.joints
        world = self.arm_world
        m, d = world.model, world.data
        world.rewind()
        ctrl = np.zeros((N_STEPS, m.nu))
        ctrl[:, world.servo] = np.pi * targets[:, :-1]
        is_open = targets[:, -1] >= 0.0
        ctrl[:, world.fingers] = np.where(
            is_open[:, None], world.finger_open, world.finger_closed
        )  # (none if frozen)
        closing = np.zeros(N_STEPS, dtype=bool)
        closing[1:] = is_open[:-1] & ~is_open[1:]
        closing_steps = closing.tolist()
        dim, site, k, j = self._dim, world.hand, self.physics.substeps, 0
        step, kinematics = mujoco.mj_step, mujoco.mj_kinematics
        position = d.site_xpos[site, :dim]  # (a view, up to date after kinematics)
        qpos, joint_qpos = d.qpos, world.joint_qpos
        speed_limit = self.physics.speed_limit is not None
        for t in range(N_STEPS):
            d.ctrl = ctrl[t]
            if closing_steps[t]:
                state = (qpos.copy(), d.qvel.copy(), d.qacc_warmstart.copy(), d.time)
            if speed_limit and self.servo.limited(world, targets[t]):
                self.servo.step(world, self.servo.plan(targets, t, held=False), held=False)
            else:
                step(m, d, k)
            if closing_steps[t]:
                kinematics(m, d)
                if (((position - self._handles) ** 2).sum(axis=1) < self._tol2).any():
                    world.check("a movement")
                    return ArmPrefix(t, j, state, hand, joints)
            elif keep[t]:
                kinematics(m, d)
            if keep[t]:
                hand[j] = position
                joints[j] = qpos[joint_qpos]
                j += 1
        world.check("a movement")
        self.fast_movements += 1
        return ArmPrefix(N_STEPS, j, None, hand, joints)

    def _run(self, targets: np.ndarray, record: bool = False) -> Outcome:
        """One movement: the hand (n, dim), {moved item: track (n, dim)}, the stick handles
        {name: (n, dim)} (None: all at rest) and the joints (n, n_joints), at the samples (or
        every step with `record`), run by the backend's simulation; a movement whose simulation
        blows up is simulated again by `finer` (module docstring)."""
        keep = (np.ones(N_STEPS, dtype=bool) if record else self._sample_step).tolist()
        outcome, refined = self._refined(lambda env: env.simulation.run(targets, keep))
        self.refined_movements += refined
        return outcome

    def _refined(self, simulate: Callable[[MujocoEnv], T]) -> tuple[T, bool]:
        """(simulate(self), False), or, when that blows up, (simulate(finer), True): `finer`
        (itself refining while it can) run from the point of `env.rng` the attempt started at,
        so that its draws are made again (module docstring)."""
        before = self.rng.bit_generator.state
        try:
            with warnings_counted():
                return simulate(self), False
        except SimulationError:
            if self.refinements == 0:
                raise
        finer = self.finer()
        finer.reset_rng(self.rng)  # the stream of this environment, its draws made again
        self.rng.bit_generator.state = before
        return finer._refined(simulate)[0], True

    def finer(self) -> MujocoEnv:
        """This world with half the timestep and twice the substeps (the same control steps;
        the derived gains and solrefs follow the timestep), built on first use; it refines
        once less."""
        if self._finer is None:
            physics = replace(
                self.physics, timestep=self.physics.timestep / 2, substeps=2 * self.physics.substeps
            )
            self._finer = MujocoEnv(
                self.noise, None, self.dmp, self.scene, backend=self.backend, physics=physics
            )
            self._finer.refinements = self.refinements - 1
        return self._finer

    def walk(self) -> np.ndarray:
        """The animals' random walks over one movement, (T, n_animals, dim): steps of
        N(0, std^2) in x and y (on the table in 3-D, where z stays at the start)."""
        steps = self.rng.normal(
            0.0, self.scene.animal_step_std, (N_STEPS, len(self._animal_start), 2)
        )
        if self._dim > 2:
            steps = np.concatenate([steps, np.zeros(steps.shape[:2] + (self._dim - 2,))], axis=-1)
        return self._animal_start + np.cumsum(steps, axis=0)

    def _movement(self, targets: np.ndarray) -> np.ndarray:
        walk = self.walk()
        hand, moved, _, _ = self._run(targets)
        s = self._rest.copy()
        for name, track in moved.items():
            s[self._index[name]] = track.T
        s[self._hand_index] = hand.T
        s[self._gripper_index] = np.where(targets[self._steps, -1] >= 0.0, 1.0, -1.0)
        s[self._animal_index] = walk[self._steps].transpose(1, 2, 0)
        return np.clip(s, -self.layout.bound, self.layout.bound, out=s)

    def _execute(self, motor: np.ndarray) -> np.ndarray:
        # one command at a time, DMP rollout included: bit-identical to repeated `execute`,
        # random stream included (a batched rollout can differ in the last bit)
        s = np.empty((len(motor), self.sensory_dim))
        for i in range(len(motor)):
            targets = self.targets(motor[i : i + 1])
            try:
                s[i] = self._movement(targets[0])
            except SimulationError as error:
                raise SimulationError(f"{error} Motor command: {motor[i].tolist()}") from None
        return s

    def _trajectory(self, m: np.ndarray) -> Trajectory:
        targets = self.targets(m[None])[0]
        walk = self.walk()
        try:
            hand, moved, handles, joints = self._run(targets, record=True)
        except SimulationError as error:
            raise SimulationError(f"{error} Motor command: {m.tolist()}") from None
        if handles is None:
            handles = {
                name: np.broadcast_to(h, (N_STEPS, self._dim))
                for name, h in self.rest_handles.items()
            }
        positions = {
            name: np.broadcast_to(pos, (N_STEPS, self._dim))
            for name, pos in self.rest_positions.items()
        }
        positions |= moved | {"hand": hand}
        positions |= {a.name: walk[:, k] for k, a in enumerate(self.scene.animals)}
        positions = {name: positions[name] for name in self.layout.names}
        gripper = np.where(targets[:, -1] >= 0.0, 1.0, -1.0)
        sensory = self.sample({k: v[None] for k, v in positions.items()}, gripper[None])[0]
        return Trajectory(
            joints=joints, gripper=gripper, positions=positions, handles=handles, sensory=sensory
        )

    def _frames(
        self, m: np.ndarray, size: tuple[int, int], camera: str | None, steps: Sequence[int] | None
    ) -> np.ndarray:
        return self._refined(lambda env: env.simulation.frames(m, size, camera, steps))[0]


MUJOCO = Backend(
    name="mujoco",
    scene="tool_arm_2d",
    environment=MujocoEnv,
    simulation=RuleSimulation,
    semantics={2: 1, 3: 2},
)
MUJOCO_3D = Backend(
    name="mujoco-3d",
    scene="tool_arm_3d",
    environment=MujocoEnv,
    simulation=RuleSimulation,
    semantics={3: 2},
)
Mujoco3DEnv = MUJOCO_3D  # (the name of the world's class before the registry: it builds it)
