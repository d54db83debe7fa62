"""The kinematic reference environment: the original system's semantics, exactly (spec 2).

Per control step: the arm's hand follows the clipped DMP joint targets (angles in units of pi,
shift 0.5 so that zero joints point up); the gripper state is +1 (command >= 0) or -1 and
starts at 0; a free stick is grasped when the gripper goes open -> closed (change == +1) with
the hand strictly within the stick's tolerance of its handle; a held stick follows the hand
(angle = hand angle + noise * N(0, 1), wrapped) while the gripper does not change and is
released, keeping its previous pose, on any change; an object whose tolerance is > 0 is caught
by the end of the stick of its kind once within tolerance and follows it until the reset;
animals random-walk; statics never move.

Movements are vectorised over commands. The stick rules run event by event (gripper
transitions), and only for commands whose hand closes the gripper near a handle: all the
others leave every tool at rest, bit-identically.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from macob.dmp import DEFAULT_VARIANT, N_STEPS
from macob.envs.base import Backend, Environment, Trajectory, wrap
from macob.envs.render import RenderMixin
from macob.scene import Scene, Stick, stick_end


class ReferenceEnv(RenderMixin, Environment):
    """`make_env("reference")`: exact, fast, numpy (renders by replaying its trajectories).

    noise: stick-angle std (units of pi); seed: of `env.rng`; dmp: "A", "B" or "G"; scene: a
    planar scene (default `tool_arm_2d`); backend: the registry entry (`REFERENCE`).
    """

    def __init__(
        self,
        noise: float = 0.0,
        seed: Any = None,
        dmp: str = DEFAULT_VARIANT,
        scene: Scene | str | Path | None = None,
        *,
        backend: Backend | None = None,
    ) -> None:
        super().__init__(
            REFERENCE if backend is None else backend, scene, noise=noise, seed=seed, dmp=dmp
        )
        scene = self.scene
        arm = scene.arm
        self._lengths = np.array(arm.lengths)
        self._sticks = scene.sticks
        self._objects = [
            (o, scene.stick_of_kind(str(o.kind)).name) for o in scene.objects if o.tolerance > 0
        ]
        self._animals = np.array([a.position for a in scene.animals])
        rest = {s.name: s.end for s in scene.sticks}
        rest.update({i.name: i.position for i in scene.items})
        self._rest_positions = rest
        gaps = np.diff(np.r_[-1, self._steps])
        self._sample_std = np.broadcast_to(
            scene.animal_step_std * np.sqrt(gaps)[:, None, None], (len(gaps),) + self._animals.shape
        ).copy()
        hand = self.layout["hand"]
        self._hand_index = np.arange(hand.start, hand.start + 2 * hand.n_samples).reshape(2, -1)
        self._gripper_index = np.arange(hand.start + 2 * hand.n_samples, hand.stop)
        self._animal_index = np.array(
            [
                np.arange(self.layout[a.name].start, self.layout[a.name].stop).reshape(2, -1)
                for a in scene.animals
            ]
        )
        self._rest = self.sample(
            {k: np.broadcast_to(v, (1, N_STEPS, 2)) for k, v in rest.items()},
            np.zeros((1, N_STEPS)),
            out=np.zeros((1, self.sensory_dim)),
        )[0]

    def _hand(
        self, targets: np.ndarray, with_angle: bool = True
    ) -> tuple[np.ndarray, np.ndarray | None]:
        """Hand position (..., 2) and absolute hand angle (...,) of joint targets (..., dofs)."""
        arm = self.scene.arm
        angles = np.cumsum(targets[..., :-1], axis=-1)
        angles += arm.angle_shift
        hand = (np.exp(1j * np.pi * angles) @ self._lengths).view(float).reshape(
            angles.shape[:-1] + (2,)
        ) + arm.base
        return hand, (wrap(angles[..., -1]) if with_angle else None)

    @staticmethod
    def _gripper(targets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Gripper state (+1 open, -1 closed) and change (prev - new) / 2, (..., T); starts at 0."""
        state = np.where(targets[..., -1] >= 0.0, 1.0, -1.0)
        previous = np.concatenate([np.zeros_like(state[..., :1]), state[..., :-1]], axis=-1)
        return state, (previous - state) / 2.0

    def _grasp_rows(self, targets: np.ndarray, is_open: np.ndarray) -> np.ndarray:
        """Commands whose gripper closes within tolerance of a stick's rest handle.

        Only those can move a stick (a first grasp is always at the rest handle), so the
        hand is computed only at the closing steps (open at t - 1, closed at t; never t = 0).
        """
        rows, steps = np.nonzero(is_open[:, :-1] & ~is_open[:, 1:])
        if rows.size == 0:
            return rows
        hand, _ = self._hand(targets[rows, steps + 1], with_angle=False)
        near = np.zeros(rows.size, dtype=bool)
        for stick in self._sticks:
            near |= ((hand - stick.handle) ** 2).sum(axis=-1) < stick.tolerance**2
        return np.unique(rows[near])

    def _stick_track(
        self, stick: Stick, hand: np.ndarray, hand_angle: np.ndarray, change: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Handle (T, 2) and angle (T,) of one stick over a movement, event by event."""
        steps = len(change)
        handle = np.empty((steps, 2))
        angle = np.empty(steps)
        current_handle, current_angle = stick.handle, stick.angle
        written, held_from = 0, None
        tol2 = stick.tolerance**2
        for t in np.flatnonzero(change != 0.0).tolist():
            if held_from is not None:
                self._follow(handle, angle, hand, hand_angle, held_from, t)
                current_handle, current_angle = handle[t - 1], angle[t - 1]
                written, held_from = t, None
            elif change[t] == 1.0 and ((hand[t] - current_handle) ** 2).sum() < tol2:
                handle[written:t] = current_handle
                angle[written:t] = current_angle
                held_from = t
        if held_from is not None:
            self._follow(handle, angle, hand, hand_angle, held_from, steps)
        else:
            handle[written:] = current_handle
            angle[written:] = current_angle
        return handle, angle

    def _follow(
        self,
        handle: np.ndarray,
        angle: np.ndarray,
        hand: np.ndarray,
        hand_angle: np.ndarray,
        start: int,
        stop: int,
    ) -> None:
        """A held stick over steps [start, stop): at the hand, along the last segment + noise."""
        handle[start:stop] = hand[start:stop]
        noise = self.noise * self.rng.standard_normal(stop - start) if self.noise else 0.0
        angle[start:stop] = wrap(hand_angle[start:stop] + noise)

    def _tools(
        self, hand: np.ndarray, hand_angle: np.ndarray, change: np.ndarray
    ) -> tuple[dict, dict, dict]:
        """Stick ends, handles and object tracks (T, 2) of one movement."""
        ends, handles = {}, {}
        for stick in self._sticks:
            handle, angle = self._stick_track(stick, hand, hand_angle, change)
            handles[stick.name] = handle
            ends[stick.name] = stick_end(handle, angle, stick.length)
        objects = {}
        for obj, stick_name in self._objects:
            end = ends[stick_name]
            caught = ((end - obj.position) ** 2).sum(axis=-1) < obj.tolerance**2
            if caught.any():
                track = end.copy()
                track[: np.argmax(caught)] = obj.position
                objects[obj.name] = track
        return ends, handles, objects

    def _animal_walks(self, steps: int) -> np.ndarray:
        """Per-step random walks of the animals from their start, (T, n_animals, 2)."""
        walk = self.rng.normal(0.0, self.scene.animal_step_std, (steps,) + self._animals.shape)
        return self._animals + np.cumsum(walk, axis=0)

    def _animal_samples(self, n: int) -> np.ndarray:
        """The animals at the sample steps only, (n, n_samples, n_animals, 2).

        A sum of k steps of N(0, std^2) is N(0, k std^2): drawing the increments between
        samples gives exactly the distribution of the per-step walk at a fraction of the cost.
        """
        walk = self.rng.standard_normal((n,) + self._sample_std.shape)
        walk *= self._sample_std
        return np.cumsum(walk, axis=1, out=walk) + self._animals

    def _execute(self, motor: np.ndarray) -> np.ndarray:
        targets = self.targets(motor)
        is_open = targets[..., -1] >= 0.0
        n = len(motor)
        s = np.tile(self._rest, (n, 1))
        for i in self._grasp_rows(targets, is_open):
            hand, hand_angle = self._hand(targets[i])
            assert hand_angle is not None
            state, change = self._gripper(targets[i])
            ends, _, objects = self._tools(hand, hand_angle, change)
            self.sample(
                {k: v[None] for k, v in (ends | objects).items()}, state[None], out=s[i : i + 1]
            )
        hand, _ = self._hand(targets[:, self._steps], with_angle=False)
        s[:, self._hand_index] = hand.transpose(0, 2, 1)
        s[:, self._gripper_index] = np.where(is_open[:, self._steps], 1.0, -1.0)
        s[:, self._animal_index] = self._animal_samples(n).transpose(0, 2, 3, 1)
        return s

    def _trajectory(self, m: np.ndarray) -> Trajectory:
        targets = self.targets(m[None])[0]
        hand, hand_angle = self._hand(targets)
        assert hand_angle is not None
        state, change = self._gripper(targets)
        steps = len(state)
        ends, handles, objects = self._tools(hand, hand_angle, change)
        walks = self._animal_walks(steps)
        positions = {
            name: np.broadcast_to(pos, (steps, 2)) for name, pos in self._rest_positions.items()
        }
        positions |= ends | objects | {"hand": hand}
        positions |= {a.name: walks[:, k] for k, a in enumerate(self.scene.animals)}
        positions = {name: positions[name] for name in self.layout.names}
        sensory = self.sample({k: v[None] for k, v in positions.items()}, state[None])[0]
        return Trajectory(
            joints=targets[:, :-1],
            gripper=state,
            positions=positions,
            handles=handles,
            sensory=sensory,
        )


REFERENCE = Backend(
    name="reference",
    scene="tool_arm_2d",
    environment=ReferenceEnv,
    simulation=None,
    semantics={2: 1},
)
