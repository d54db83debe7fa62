"""Per-trial time and peak memory of each architecture (issue figures; prints, asserts nothing).

    python benchmarks/bench_trials.py                          # reference + mujoco, 100k
    python benchmarks/bench_trials.py --envs reference --iterations 20000 --archs RmB M-NN-AMB
    python benchmarks/bench_trials.py --envs reference --iterations 10000 --baseline DIR

Every (environment, architecture) is one real trial (`macob.explore`, checkpoints on disk, seed
0) in a fresh process on one core. The process's CPU time is read at every checkpoint (every 2,000
iterations), so one 100,000-iteration trial also gives the time of its first 20,000 iterations,
and the cost of an iteration at 10k, 50k and 100k points (the CPU time of the 2,000 iterations
that end there, divided by 2,000): how the cost grows with the database. CPU time rather than
wall time: the machine may be shared, and the trial is single-threaded, so on an idle machine
the two agree. Peak memory is the child's maximum resident set size (the library, the
environment, the explorer's models and one checkpoint buffer).

--baseline DIR (a checkout of another commit, e.g. `git archive COMMIT | tar -x -C DIR`) runs
every trial twice, the baseline's code then this checkout's, one after the other in fresh
processes, so that old and new are timed under the same load; each row also gives a hash of
the trial's arrays (motor, sensory, module, goal, interest), equal when the two codes give
bit-identical trials.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time

from trial_hashes import trial_digest  # this folder is on sys.path when run as a script

from macob.exploration.architectures import ARCHITECTURES

MARKS = (20_000, 100_000)
POINTS = (10_000, 50_000, 100_000)
STEP = 2_000  # checkpoint interval


def child(arch: str, env: str, iterations: int) -> dict:
    """Run one trial here and return its CPU times at the checkpoints and its peak memory."""
    from macob import explore
    from macob.exploration import store

    cpu = {}
    write_chunk = store.TrialStore.write_chunk

    def timed_write_chunk(self, arrays, state, rng):
        committed = write_chunk(self, arrays, state, rng)
        cpu[committed.iterations] = time.process_time() - begin
        return committed

    store.TrialStore.write_chunk = timed_write_chunk
    with tempfile.TemporaryDirectory() as out:
        begin, wall = time.process_time(), time.perf_counter()
        trial = explore(
            arch=arch,
            env=env,
            iterations=iterations,
            seed=0,
            out=f"{out}/trial",
            checkpoint_every=STEP,
        )
        wall = time.perf_counter() - wall
        digest = trial_digest(trial)
    return {
        "arch": arch,
        "env": env,
        "iterations": iterations,
        "cpu": cpu,
        "wall": wall,
        "max_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
        "hash": digest[:16],
    }


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--envs", nargs="+", default=["reference", "mujoco"])
    parser.add_argument("--archs", nargs="+", default=list(ARCHITECTURES))
    parser.add_argument("--iterations", type=int, default=max(MARKS))
    parser.add_argument("--baseline", help="also time the code of this checkout, row by row")
    parser.add_argument("--json", help="also write the rows to this file")
    parser.add_argument("--child", nargs=3, help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child:
        print(json.dumps(child(args.child[0], args.child[1], int(args.child[2]))))
        return
    rows = []
    print(
        f"{'env':>9} {'architecture':>12} {'code':>8} "
        + " ".join(
            f"{f'{m // 1000}k it. (s)':>13} {'ms / it.':>9}" for m in _marks(args.iterations)
        )
        + "".join(f" {f'at {p // 1000}k':>8}" for p in POINTS if p <= args.iterations)
        + f" {'peak MB':>8} {'hash':>16}  load",
        flush=True,
    )
    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    codes = ([("baseline", os.path.abspath(args.baseline))] if args.baseline else []) + [
        ("this", here)
    ]
    for env in args.envs:
        for arch in args.archs:
            for code, root in codes:
                rows.append(_run(arch, env, args.iterations, code, root))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=1)


def _marks(iterations: int) -> list[int]:
    """The iteration counts whose cumulated CPU time is shown: MARKS within the trial, its end."""
    return sorted({m for m in MARKS if m <= iterations} | {iterations})


def _run(arch: str, env: str, iterations: int, code: str, root: str) -> dict:
    """One trial in a child process importing macob from `root`; prints and returns its row."""
    environ = dict(os.environ, PYTHONPATH=root)
    run = subprocess.run(
        [sys.executable, __file__, "--child", arch, env, str(iterations)],
        capture_output=True,
        text=True,
        check=True,
        env=environ,
    )
    row = json.loads(run.stdout.strip().splitlines()[-1])
    row["code"], row["root"] = code, root
    cells = []
    for mark in _marks(iterations):
        seconds = row["cpu"][str(mark)]
        cells.append(f"{seconds:>13.1f} {seconds / mark * 1e3:>9.3f}")
    for p in POINTS:
        if p <= iterations:
            ms = (row["cpu"][str(p)] - row["cpu"].get(str(p - STEP), 0.0)) / STEP * 1e3
            cells.append(f"{ms:>8.3f}")
    row["load"] = os.getloadavg()
    print(
        f"{env:>9} {arch:>12} {code:>8} " + " ".join(cells) + f" {row['max_rss_mb']:>8.0f} "
        f"{row['hash']:>16}  " + " ".join(f"{x:.1f}" for x in row["load"]),
        flush=True,
    )
    return row


if __name__ == "__main__":
    main()
