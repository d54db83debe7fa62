"""Disk cost of a trial, compressed chunks vs the same arrays uncompressed (docs/study.md).

    python benchmarks/bench_disk.py --env reference --iterations 100000 --archs RmB M-NN-AMB

Each architecture is one real trial (seed 0, checkpoint_every 2000) in a temporary directory.
Prints bytes per iteration of its chunk files and of the same chunks written with np.savez, the
ratio, the size of config.json + state.json, and the CPU time of compressing one chunk.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time

import macob
from macob.atomic import npz_bytes
from macob.exploration.store import TrialStore

CHUNK = 2000


def measure(arch: str, env: str, iterations: int) -> str:
    with tempfile.TemporaryDirectory() as folder:
        out = os.path.join(folder, "t")
        macob.explore(
            arch=arch, env=env, iterations=iterations, seed=0, out=out, checkpoint_every=CHUNK
        )
        store = TrialStore(out)
        state = store.state()
        stored = sum(os.path.getsize(os.path.join(out, name)) for name in state.chunks)
        arrays = store.load()
        plain, seconds = 0, 0.0
        for a in range(0, iterations, CHUNK):
            part = {key: value[a : a + CHUNK] for key, value in arrays.items()}
            plain += len(npz_bytes(**part))
            start = time.process_time()
            npz_bytes(compressed=True, **part)
            seconds += time.process_time() - start
        small = os.path.getsize(store.state_path) + os.path.getsize(store.config_path)
    chunks = -(-iterations // CHUNK)
    return (
        f"{env} {arch} {iterations} it: compressed {stored / iterations:.0f} B/it, "
        f"uncompressed {plain / iterations:.0f} B/it, ratio {plain / stored:.2f}, "
        f"config+state {small} B, compressing {seconds / chunks * 1000:.0f} ms CPU per "
        f"{CHUNK}-iteration chunk (load {os.getloadavg()[0]:.1f})"
    )


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env", default="reference")
    parser.add_argument("--iterations", type=int, default=20_000)
    parser.add_argument("--archs", nargs="+", default=["RmB", "F-NN-RGB", "M-NN-AMB"])
    args = parser.parse_args()
    for arch in args.archs:
        print(measure(arch, args.env, args.iterations), flush=True)


if __name__ == "__main__":
    main()
