"""A study as a plain SLURM job array, one trial per array task, without Dask.

    macob sweep STUDY --out DIR --emit-slurm FILE   write FILE, an `sbatch --array` script with
                                                    one task per unfinished trial
    sbatch FILE                                     array task i runs
    macob sweep STUDY --out DIR --trial i           trial i of the study (0-based, in the order
                                                    of `Study.trials()`), then evaluates it

A task is `run_trial` of one trial: it resumes from the last checkpoint, so a task killed by
`scancel`, a wall time or a node failure is resubmitted (`sbatch --array=i FILE`, or the script
emitted again: it lists the unfinished trials only) and ends bit-identical to an uninterrupted
run. SIGTERM (what SLURM sends first) makes the trial commit its whole iterations before it exits.
"""

from __future__ import annotations

import math
import shlex
import sys
from pathlib import Path

from macob.atomic import write_text
from macob.conditions import Study, TrialSpec, load_study
from macob.estimate import trial_seconds
from macob.sweep import run_trial, trial_summary
from macob.sweep_plan import plan
from macob.sweep_record import SWEEP_FILE, write_sweep_record

LOGS = "slurm-logs"
MEMORY = "4G"  # a 100k trial's peak memory is below it: docs/results/speed.md
TIME_FACTOR = 4  # wall time = 4 x the longest trial's estimate: a trial beside other work, or in
# a 3-D world, takes several times its estimate (docs/results/speed.md, sixteenth sitting)
MIN_MINUTES = 10


def trial_at(study: Study, index: int) -> TrialSpec:
    """Trial `index` of the study (0-based, file order); a one-line error outside the range."""
    specs = study.trials()
    if isinstance(index, bool) or not isinstance(index, int) or not 0 <= index < len(specs):
        raise ValueError(
            f"--trial must be a trial index from 0 to {len(specs) - 1} (study "
            f"{study.name!r} has {len(specs)} trials), got {index!r}"
        )
    return specs[index]


def run_indexed_trial(
    study: Study | str | Path, out: str | Path, index: int
) -> tuple[TrialSpec, dict, bool]:
    """Run (or resume) trial `index` of a study in the sweep directory `out`, then evaluate it.

    Returns (the trial, its summary as `macob.sweep.trial_summary`, whether anything was run:
    False when it was already finished). Nothing is written before `out` and the trial's
    directory are checked (`macob.sweep_plan.plan`).
    """
    study = load_study(study) if not isinstance(study, Study) else study
    spec = trial_at(study, index)
    out = Path(out).resolve()
    (planned,) = plan(study, out, [spec]).trials
    if not (out / SWEEP_FILE).is_file():
        write_sweep_record(out, study)
    if planned.done:
        return spec, trial_summary(spec, out), False
    return spec, run_trial(spec, str(out)), True


def array_ranges(indices: list[int]) -> str:
    """SLURM's --array syntax for sorted distinct indices: [0, 1, 2, 5, 7, 8] -> "0-2,5,7-8"."""
    parts, start = [], None
    for i, value in enumerate(indices):
        if start is None:
            start = value
        if i + 1 == len(indices) or indices[i + 1] != value + 1:
            parts.append(str(start) if start == value else f"{start}-{value}")
            start = None
    return ",".join(parts)


def wall_time(specs: list[TrialSpec]) -> str:
    """sbatch's --time (H:MM:SS) for a task of the longest trial: `TIME_FACTOR` times its
    estimate (macob.estimate), in whole minutes, at least `MIN_MINUTES`."""
    seconds = max(trial_seconds(spec) for spec in specs)
    minutes = max(MIN_MINUTES, math.ceil(TIME_FACTOR * seconds / 60))
    return f"{minutes // 60}:{minutes % 60:02d}:00"


def job_script(
    study: Study, conditions: Path, out: Path, indices: list[int], python: str = sys.executable
) -> str:
    """The text of an `sbatch` script whose array tasks run the trials `indices` (absolute paths:
    the jobs may start in any directory)."""
    specs = study.trials()
    command = [python, "-m", "macob", "sweep", str(conditions), "--out", str(out), "--trial"]
    return "\n".join(
        [
            "#!/bin/bash",
            f"# {len(indices)} of the {len(specs)} trials of study {study.name!r}, one per array "
            "task; submit with `sbatch THIS_FILE`.",
            "# Options given to sbatch override these "
            "(--partition, --account, --time, --array ...).",
            f"#SBATCH --job-name=macob-{study.name}",
            f"#SBATCH --array={array_ranges(indices)}",
            "#SBATCH --ntasks=1",
            "#SBATCH --cpus-per-task=1",
            f"#SBATCH --mem={MEMORY}",
            f"#SBATCH --time={wall_time([specs[i] for i in indices])}",
            f"#SBATCH --output={out / LOGS}/%A_%a.out",
            "export OMP_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 MKL_NUM_THREADS=1",
            f'exec {shlex.join(command)} "$SLURM_ARRAY_TASK_ID" --quiet',
            "",
        ]
    )


def emit_slurm(study: Study | str | Path, out: str | Path, file: str | Path) -> list[int]:
    """Write `file`, the `sbatch --array` script of the study's unfinished trials in `out`;
    returns their indices. The sweep record (sweep.json) and the log directory are written too,
    so `macob report DIR` reads the study while its tasks run. Refuses a study with every trial
    finished (nothing to submit)."""
    if not isinstance(study, Study):
        study = load_study(study)
    if study.source is None:
        raise ValueError(
            "--emit-slurm needs a study read from a conditions file (the jobs read "
            "it): give the file"
        )
    out, file = Path(out).resolve(), Path(file)
    trials = plan(study, out).trials
    if file.is_dir():
        raise ValueError(f"--emit-slurm: {file} is a directory; give the script's file name")
    indices = [i for i, trial in enumerate(trials) if not trial.done]
    if not indices:
        raise ValueError(
            f"every one of the {len(trials)} trials in {out} is finished: nothing "
            "to submit (macob report DIR)"
        )
    write_sweep_record(out, study)
    (out / LOGS).mkdir(exist_ok=True)
    write_text(file, job_script(study, Path(study.source).resolve(), out, indices))
    return indices
