"""The `macob sweep` command: a study on local workers or a Dask cluster, or with --emit-slurm /
--trial a SLURM job array's script and one of its tasks."""

from __future__ import annotations

import argparse
import os
import sys

from macob.cli_inputs import CommandError, security_of
from macob.slurm import emit_slurm, run_indexed_trial
from macob.sweep import SweepInterrupted, sweep


def cmd_sweep(args: argparse.Namespace) -> int:
    if args.trial is not None or args.emit_slurm is not None:
        return _sweep_array(args)
    if args.workers is not None and args.workers < 1:
        raise CommandError(f"--workers must be >= 1, got {args.workers}")
    workers = args.workers or os.cpu_count() or 1
    try:
        result = sweep(
            args.file,
            args.out,
            workers=workers,
            scheduler=args.scheduler,
            progress=not args.quiet,
            security=security_of(args),
        )
    except SweepInterrupted as interrupted:
        print(f"macob: {interrupted}", file=sys.stderr)
        return 130
    ran = len(result.results)
    meanwhile = (
        f", {result.meanwhile} finished by another process meanwhile" if result.meanwhile else ""
    )
    print(
        f"{result.done} of {result.total} trials finished in {result.out} ({result.skipped} "
        f"already done, {ran} run now{meanwhile}, {result.seconds:.0f} s)"
    )
    if result.failures:
        label, message = next(iter(result.failures.items()))
        raise CommandError(
            f"{len(result.failures)} trial(s) failed, first {label}: {message}; "
            "run the same command again to retry them"
        )
    print(f"next: macob report {args.out}")
    return 0


def _sweep_array(args: argparse.Namespace) -> int:
    """`--emit-slurm FILE` (the job array's script) or `--trial INDEX` (one array task)."""
    given = [
        o
        for o, v in (
            ("--trial", args.trial),
            ("--emit-slurm", args.emit_slurm),
            ("--scheduler", args.scheduler),
            ("--workers", args.workers),
        )
        if v is not None
    ]
    if len(given) > 1:
        raise CommandError(
            f"{given[0]} and {given[1]} do not go together: --emit-slurm writes "
            "a job array whose tasks each run one --trial"
        )
    if args.emit_slurm is not None:
        indices = emit_slurm(args.file, args.out, args.emit_slurm)
        print(
            f"wrote {args.emit_slurm}: a job array of {len(indices)} task(s), one per "
            f"unfinished trial; submit it with: sbatch {args.emit_slurm}"
        )
        return 0
    spec, summary, ran = run_indexed_trial(args.file, args.out, args.trial)
    if not ran:
        print(f"{spec.label} is finished: left alone")
        return 0
    cells = " ".join(f"{k} {v}" for k, v in summary["cells"].items())
    errors = " ".join(f"{k} {v:.3f}" for k, v in summary["competence"].items())
    print(
        f"done {spec.label} (trial {args.trial}, seed {spec.seed}, "
        f"{summary['explore_seconds']:.0f} s): cells {cells}; median error {errors}"
    )
    return 0
