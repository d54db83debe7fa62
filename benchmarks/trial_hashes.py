"""Hashes of short trials of every architecture: the check that a change keeps trials bit-identical.

    python benchmarks/trial_hashes.py --json new.json           # this checkout's trials
    PYTHONPATH=OLD python benchmarks/trial_hashes.py --json old.json   # another checkout's
    python benchmarks/trial_hashes.py --compare old.json new.json
    python benchmarks/trial_hashes.py --envs mujoco-3d mujoco-contact mujoco-3d-contact \
        --iterations 300 --json worlds.json   # opt-in: short trials of the 3-D and contact worlds

Every (environment, noise, architecture) is one trial of `--iterations` iterations (seed 0,
checkpoints every 700 iterations, so a trial also resumes from its own chunks) in a temporary
directory; its hash is the SHA-256 of its motor, sensory, module, goal and interest arrays as
loaded back. `--compare` prints the trials whose hashes differ and exits 1 if any does (a
benchmark script: it asserts nothing else).
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import tempfile

import numpy as np

from macob.envs import BACKENDS
from macob.exploration.architectures import ARCHITECTURES


def trial_digest(trial) -> str:
    """The SHA-256 (hex) of a loaded trial's motor, sensory, module, goal and interest arrays."""
    digest = hashlib.sha256()
    for array in (trial.motor, trial.sensory, trial.module_index, trial.goals, trial.interests):
        digest.update(np.ascontiguousarray(array).tobytes())
    return digest.hexdigest()


def trial_hash(arch: str, env: str, noise: float, iterations: int) -> str:
    """`trial_digest` of one trial run here in a temporary directory."""
    from macob import explore

    with tempfile.TemporaryDirectory() as out:
        return trial_digest(
            explore(
                arch=arch,
                env=env,
                iterations=iterations,
                seed=0,
                noise=noise,
                out=f"{out}/trial",
                checkpoint_every=700,
            )
        )


def compare(old: dict, new: dict) -> int:
    """Print the trials whose hashes differ (or that only one file has); 1 if any, else 0."""
    differ = [key for key in sorted(set(old) | set(new)) if old.get(key) != new.get(key)]
    for key in differ:
        print(f"differs: {key}")
    print(
        f"{len(set(old) & set(new)) - len(set(differ) & set(old) & set(new))} identical, "
        f"{len(differ)} differ"
    )
    return 1 if differ else 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", help="write the hashes to this file")
    parser.add_argument("--compare", nargs=2, metavar=("OLD", "NEW"))
    parser.add_argument("--iterations", type=int, default=1500)
    parser.add_argument(
        "--envs",
        nargs="+",
        default=["reference", "mujoco"],
        choices=list(BACKENDS),
        help="the worlds (default: reference mujoco)",
    )
    parser.add_argument("--noise", nargs="+", type=float, default=[0.0, 0.1])
    parser.add_argument("--archs", nargs="+", default=list(ARCHITECTURES))
    args = parser.parse_args(argv)
    if args.compare:
        old, new = (json.load(open(path)) for path in args.compare)
        return compare(old, new)
    hashes = {}
    for env in args.envs:
        for noise in args.noise:
            for arch in args.archs:
                key = f"{env}/{arch}/noise-{noise:g}"
                hashes[key] = trial_hash(arch, env, noise, args.iterations)
                print(f"{key:40s} {hashes[key][:16]}", flush=True)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(hashes, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
