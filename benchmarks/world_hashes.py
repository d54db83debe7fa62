"""Hashes of what every registered world outputs: the check that a change of macob.envs keeps
every backend bit-identical (benchmarks/trial_hashes.py covers whole trials).

    python benchmarks/world_hashes.py --json new.json             # this checkout's worlds
    PYTHONPATH=OLD python benchmarks/world_hashes.py --json old.json   # another checkout's
    python benchmarks/trial_hashes.py --compare old.json new.json

Per backend of `macob.envs.BACKENDS` and noise (0 and 0.1 by default; seed 0): the sensory
vectors (n, sensory_dim) of `execute_many` on a fixed batch of random commands (in 2-D with
commands that grasp a stick or move an object, found by `macob.envs.probe.tool_commands`), the
arrays of `trajectory` of a command that grasps, and its frames (`render_frames`, 64 x 64);
then the control-step worlds: the dm_control task (`macob.envs.control.load`) and
`macob/ToolArm-v0` / `macob/ToolArm3D-v0` (`macob.gym.control.ToolArmEnv`), whose 50 actions are
the DMP targets of a command that grasps a stick. Each value is the SHA-256 of the arrays' bytes.
Compare runs with the same BLAS threads (`OMP_NUM_THREADS`) and kernels: the reference world's
`execute_many` rolls its DMPs out by one batched matrix product, whose last bits depend on
them (a trial runs with one BLAS thread, so its outputs do not).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys

import numpy as np

from macob.envs import BACKENDS, make_env
from macob.envs.probe import moved, tool_commands


def digest(*arrays) -> str:
    """The SHA-256 (hex) of arrays' bytes, in order (dicts by their sorted keys)."""
    h = hashlib.sha256()
    for array in arrays:
        if isinstance(array, dict):
            for key in sorted(array):
                h.update(key.encode())
                h.update(np.ascontiguousarray(array[key]).tobytes())
        else:
            h.update(np.ascontiguousarray(array).tobytes())
    return h.hexdigest()


def commands(name: str, n: int) -> np.ndarray:
    """The fixed batch of one backend: n random commands, in 2-D plus 20 tool commands."""
    env = make_env(name)
    random = np.random.default_rng(7).uniform(-1, 1, (n, env.motor_dim))
    if env.scene.dim != 2:
        return random
    return np.vstack([random, tool_commands(0, 20, seed=3)[1]])


def world_hashes(name: str, noise: float, n: int, frames: bool) -> dict[str, str]:
    """The hashes of one backend at one noise level (see the module docstring)."""
    motor = commands(name, n)
    env = make_env(name, noise=noise, seed=0)
    sensory = env.execute_many(motor)
    grasps = np.flatnonzero(moved(make_env(name), sensory).any(axis=1))
    key = f"{name}/noise-{noise:g}"
    out = {f"{key}/execute_many": digest(sensory)}
    print(f"{key}: {len(motor)} commands, {len(grasps)} move a tool", flush=True)
    if not len(grasps):
        return out
    m = motor[grasps[0]]
    env.reset_rng(1)
    t = env.trajectory(m)
    out[f"{key}/trajectory"] = digest(t.joints, t.gripper, t.positions, t.handles, t.sensory)
    if frames:
        env.reset_rng(1)
        out[f"{key}/frames"] = digest(env.render_frames(m, size=(64, 64)))
    return out


def grasping_targets(name: str, n: int) -> np.ndarray:
    """The DMP targets (50, n_joints + 1) of the first command of `commands(name, n)` that
    moves a tool: the actions of the control-step worlds."""
    env = make_env(name)
    motor = commands(name, n)
    first = np.flatnonzero(moved(env, env.execute_many(motor)).any(axis=1))[0]
    return env.targets(motor[first : first + 1])[0]


def control_hashes(n: int) -> dict[str, str]:
    """The control-step worlds over the DMP targets of a movement that grasps a stick."""
    from macob.envs.control import load
    from macob.gym.control import ToolArmEnv

    out = {}
    for scene, name in (("tool_arm_2d", "mujoco"), ("tool_arm_3d", "mujoco-3d")):
        actions = grasping_targets(name, n)
        for noise in (0.0, 0.1):
            dm = load(noise=noise, seed=0, scene=scene, task="bring")
            observations = [dm.reset().observation]
            observations += [dm.step(a).observation for a in actions]
            out[f"control/{scene}/noise-{noise:g}"] = digest(
                *[o[k] for o in observations for k in o]
            )
            gym = ToolArmEnv(scene=scene, noise=noise, reward_type="dense")
            obs, _ = gym.reset(seed=0)
            record = [obs]
            for a in actions:
                obs, reward, *_ = gym.step(a.astype(np.float32))
                record += [obs, np.array(reward)]
            out[f"gym-control/{scene}/noise-{noise:g}"] = digest(
                *[
                    r if not isinstance(r, dict) else np.concatenate([r[k] for k in sorted(r)])
                    for r in record
                ]
            )
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", help="write the hashes to this file")
    parser.add_argument("--envs", nargs="+", default=list(BACKENDS))
    parser.add_argument("--noise", nargs="+", type=float, default=[0.0, 0.1])
    parser.add_argument("--commands", type=int, default=200)
    parser.add_argument("--no-frames", action="store_true", help="skip the rendered frames")
    args = parser.parse_args(argv)
    hashes = {}
    for name in args.envs:
        for noise in args.noise:
            hashes |= world_hashes(name, noise, args.commands, not args.no_frames)
    hashes |= control_hashes(args.commands)
    for key, value in hashes.items():
        print(f"{key:45s} {value[:16]}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(hashes, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
