"""What a sweep directory holds now (`macob status DIR`), read without touching it: a sweep
running in the background, on this machine or on a cluster, says nothing while `--quiet`.

Per trial of the study (its sweep.json): finished and evaluated, running (a process holds its
lock: `macob.exploration.lock.locked`), or waiting. A running trial shows its iterations from its
progress file (`macob.sweep_progress`), or "evaluating" once its exploration is done; a waiting
one that an interrupted run left part-way shows its checkpointed iterations. The time left is
the estimate of what is not done (`macob.estimate`, the running and part-way trials counted by
their share of iterations), and, where finished trials were measured (`measured_rate`), that
time at their rate on the running workers.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from macob.estimate import trial_seconds
from macob.exploration.lock import locked
from macob.exploration.store import TrialStore
from macob.sweep_plan import plan
from macob.sweep_progress import cpu_duration, duration, measured_rate, progress_file, read_progress
from macob.sweep_record import read_sweep


@dataclass(frozen=True)
class Unfinished:
    """A trial not yet finished and evaluated: its label, whether a process runs it, its
    iterations done (progress file or checkpoint) and its length; `explored`: its exploration is
    complete (what is left is its evaluation)."""

    label: str
    running: bool
    iterations: int
    length: int
    explored: bool


@dataclass(frozen=True)
class SweepStatus:
    """A sweep directory now: the study's name, the directory, how many trials it has and how
    many are finished, the fewest and most finished trials of a condition, the unfinished
    trials, the estimated CPU seconds left and the finished trials' rate (`measured_rate`)."""

    study: str
    out: Path
    total: int
    finished: int
    per_condition: tuple[int, int]
    unfinished: tuple[Unfinished, ...]
    cpu_left: float
    measured: tuple[int, float] | None

    @property
    def running(self) -> list[Unfinished]:
        return [t for t in self.unfinished if t.running]


def sweep_status(out: str | Path) -> SweepStatus:
    """The status of the sweep directory `out` (FileNotFoundError / ValueError: not a sweep
    directory, or a damaged sweep.json)."""
    out = Path(out)
    study, specs = read_sweep(out)
    waiting = {spec.label for spec in plan(study, out, specs).pending}
    estimate = {spec.label: trial_seconds(spec) for spec in specs}
    unfinished = []
    for spec in specs:
        if spec.label not in waiting:
            continue
        length = spec.condition.iterations
        committed = TrialStore(out / spec.path).committed()
        running = locked(out / spec.path)
        reported = read_progress(progress_file(out, spec)) if running else 0
        done = min(length, max(committed, reported))
        unfinished.append(Unfinished(spec.label, running, done, length, committed >= length))
    counts = [
        sum(s.condition == c and s.label not in waiting for s in specs) for c in study.conditions
    ]
    left = sum(estimate[t.label] * (1 - t.iterations / t.length) for t in unfinished)
    finished = [s for s in specs if s.label not in waiting]
    return SweepStatus(
        study.name,
        out,
        len(specs),
        len(finished),
        (min(counts), max(counts)),
        tuple(unfinished),
        left,
        measured_rate(out, finished, estimate),
    )


def _rounds(low: int, high: int) -> str:
    if high == 0:
        return ""
    if low == high:
        return f" ({low} per condition: rounds 1-{low})" if low > 1 else " (1 per condition)"
    return f" ({low} to {high} per condition: {low} whole round(s))"


def status_lines(status: SweepStatus) -> list[str]:
    """`macob status`'s lines: what is finished, what runs (with its iterations), what waits,
    and the time left."""
    running, unfinished = status.running, status.unfinished
    lines = [
        f"{status.study} in {status.out}: {status.finished} of {status.total} trials finished "
        f"and evaluated{_rounds(*status.per_condition)}"
    ]
    lines += [f"running now: {len(running)}"] + [
        f"  {t.label}: "
        + ("evaluating" if t.explored else f"{t.iterations:,} of {t.length:,} iterations")
        for t in running
    ]
    part_way = [t for t in unfinished if not t.running and t.iterations > 0]
    lines.append(
        f"waiting: {len(unfinished) - len(running)}"
        + (f" ({len(part_way)} explored part-way, resumed where they stopped)" if part_way else "")
    )
    if not unfinished:
        return lines
    left = f"left: about {cpu_duration(status.cpu_left)} by the estimate"
    if status.measured is not None:
        counted, rate = status.measured
        left += (
            f"; the {counted} trial(s) finished here in one run took {rate:.2g} times their "
            "estimate"
        )
        if running:
            wall = status.cpu_left * rate / len(running)
            left += f", so about {duration(wall)} on the {len(running)} running worker(s)"
    return [*lines, left]
