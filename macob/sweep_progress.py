"""A sweep's progress: iterations across the running trials, and an estimate that says what a busy
machine does to it.

A worker reports its trial's iteration count to a small file beside the trial's lock
(`<condition>/trial-<i>.progress`, one integer, replaced at most once a second; on a cluster the
sweep directory is shared, so this works for Dask workers too); the sweep polls those files and
shows "iterations done / total" and "trials done / total" beside a bar filled by the trials'
estimated CPU time (an LWLR iteration costs ten times an NN one). The load average
(`os.getloadavg`, processes running or waiting for a core) says whether the workers get whole cores.
A resumed sweep also says how long its finished trials took against their estimate, so the time
left is read at the rate this machine has shown.
"""

from __future__ import annotations

import contextlib
import os
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from macob.atomic import DamagedRecordError
from macob.conditions import TrialSpec
from macob.sweep_record import TRIAL_RECORD, read_trial_record

POLL_SECONDS = 2.0
BUSY_SLOWDOWN = 1.25  # the first line says so when the workers are expected this much slower
WRITE_SECONDS = 1.0


def progress_file(out: Path, spec: TrialSpec) -> Path:
    """Where a worker reports the iterations of `spec`'s trial (beside its lock file)."""
    return Path(out) / spec.path.parent / f"{spec.path.name}.progress"


class ProgressWriter:
    """A trial's progress reporter (`explore(progress=...)`): writes the iteration count to its
    progress file, at most every WRITE_SECONDS (the first call and the last always)."""

    def __init__(self, path: Path, iterations: int) -> None:
        self.path, self.iterations, self._last = Path(path), iterations, -float("inf")

    def __call__(self, t: int) -> None:
        now = time.monotonic()
        if now - self._last < WRITE_SECONDS and t < self.iterations:
            return
        self._last = now
        tmp = self.path.with_name(f".{self.path.name}.{os.getpid()}.tmp")
        tmp.write_text(str(int(t)))
        os.replace(tmp, self.path)  # a reader sees the old count or the new one

    def remove(self) -> None:
        with contextlib.suppress(FileNotFoundError):
            self.path.unlink()


def read_progress(path: Path) -> int:
    """The iteration count of a progress file (0 when absent or being replaced)."""
    try:
        return int(path.read_text())
    except (OSError, ValueError):
        return 0


def _scaled(seconds: float) -> tuple[float, str]:
    minutes = seconds / 60
    if minutes < 90:
        return round(minutes), "minutes"
    if minutes < 72 * 60:
        return round(minutes / 60, 1), "hours"
    return round(minutes / 60 / 24, 1), "days"


def duration(seconds: float) -> str:
    """A wall time in words: "8 min", "1.5 hours" (from 90 minutes), "3.2 days" (from 72 hours)."""
    value, unit = _scaled(seconds)
    return f"{value:g} {'min' if unit == 'minutes' else unit}"


def cpu_duration(seconds: float) -> str:
    """A CPU time in words: "15 CPU-minutes", "1 CPU-minute", "49.6 CPU-hours", "3.2 CPU-days"."""
    value, unit = _scaled(seconds)
    return f"{value:g} CPU-{unit.removesuffix('s') if value == 1 else unit}"


def core_share(load: float, cores: int, workers: int) -> float:
    """The share of a core each of `workers` new processes gets when `load` processes already
    run or wait on `cores` cores, all at the same priority: min(1, cores / (load + workers))."""
    return min(1.0, cores / (load + workers))


def measured_rate(
    out: Path, finished: list[TrialSpec], estimate: dict[str, float]
) -> tuple[int, float] | None:
    """How long the finished trials of a sweep directory took against their estimate: (the
    number of trials counted, their recorded seconds / their estimated CPU seconds), or None
    when none counts.

    A trial counts when its record (sweep.json in its directory) has a run that explored it
    from iteration 0 to its end and evaluated it: an interrupted run records nothing, so a
    resumed trial's time is partly unknown and it does not count. The recorded seconds are the
    worker's wall time (explore + evaluate), so the rate holds the machine's load as it was.
    """
    counted, seconds, estimated = 0, 0.0, 0.0
    for spec in finished:
        try:
            runs = read_trial_record(Path(out) / spec.path / TRIAL_RECORD).get("runs", [])
        except (OSError, DamagedRecordError):
            continue
        whole = [
            run
            for run in runs
            if run["from_iteration"] == 0
            and run.get("to_iteration") == spec.condition.iterations
            and run["evaluate_seconds"] > 0
        ]
        if whole:
            counted += 1
            seconds += whole[-1]["explore_seconds"] + whole[-1]["evaluate_seconds"]
            estimated += estimate[spec.label]
    return (counted, seconds / estimated) if counted and estimated > 0 else None


def start_line(
    trials: int,
    cpu_seconds: float,
    workers: int | None,
    load: float | None,
    cores: int,
    measured: tuple[int, float] | None = None,
) -> str:
    """The sweep's first line: what is left, in CPU time and (locally, workers given) in wall
    time; when the load already on the machine leaves the workers less than a core each (by more
    than BUSY_SLOWDOWN), by how much that stretches the time; when finished trials were
    measured (`measured_rate`: how many, their rate), the time left at their rate."""
    line = (
        f"{trials} trial(s) to run: about {cpu_duration(cpu_seconds)} (estimated from "
        "docs/results/speed.md)"
    )
    wall = None
    if workers is not None:
        wall = cpu_seconds / workers
        line += f", about {duration(wall)} on {workers} worker(s)"
        share = core_share(load, cores, workers) if load is not None else 1.0
        if 1 / share > BUSY_SLOWDOWN:
            line += (
                f"; the machine is busy (load average {load:.1f} on {cores} cores before "
                f"this sweep): each worker gets about {share:.0%} of a core, so about "
                f"{duration(wall / share)}"
            )
    if measured is not None:
        counted, rate = measured
        line += (
            f"; the {counted} trial(s) finished here in one run took {rate:.2g} times their "
            "estimate (a worker's wall time)"
        )
        if wall is not None:
            line += f", so about {duration(wall * rate)} at that rate"
    return line


def load_average() -> float | None:
    """The 1-minute load average, or None where the system has none."""
    try:
        return os.getloadavg()[0]
    except OSError:
        return None


class SweepProgress:
    """The sweep's bar: its fill in estimated CPU seconds (finished trials whole, running ones
    by their share of iterations), its postfix the iterations and trials done.

    bar: a tqdm bar whose total is the sum of `estimate`; specs: every trial of the study;
    finished: the labels already done; out: the sweep directory.
    """

    def __init__(
        self,
        bar: Any,
        out: Path,
        specs: list[TrialSpec],
        estimate: dict[str, float],
        finished: set[str],
        cores: int,
    ) -> None:
        self.bar, self.out, self.cores = bar, Path(out), cores
        self.specs = {spec.label: spec for spec in specs}
        self.estimate = estimate
        self.done = set(finished)
        self.failed: set[str] = set()
        self.total_iterations = sum(s.condition.iterations for s in specs)
        self._iterations = {label: self.specs[label].condition.iterations for label in finished}
        self._lock = threading.Lock()

    def finished(self, label: str, failed: bool = False) -> None:
        with self._lock:
            (self.failed if failed else self.done).add(label)
            if not failed:
                self._iterations[label] = self.specs[label].condition.iterations
            self._show()

    def poll(self) -> None:
        """Read the running trials' progress files and redraw."""
        with self._lock:
            for label, spec in self.specs.items():
                if label not in self.done:  # never back (a file removed as its trial ends)
                    now = min(
                        read_progress(progress_file(self.out, spec)), spec.condition.iterations
                    )
                    self._iterations[label] = max(now, self._iterations.get(label, 0))
            self._show()

    def iterations(self) -> int:
        return sum(self._iterations.values())

    def _show(self) -> None:
        fill = sum(
            self.estimate[label] * min(1.0, n / self.specs[label].condition.iterations)
            for label, n in self._iterations.items()
        )
        self.bar.n = min(fill, self.bar.total)
        failed = f", {len(self.failed)} failed" if self.failed else ""
        load = load_average()
        busy = f", load {load:.1f} on {self.cores} cores" if load and load > self.cores else ""
        self.bar.set_postfix_str(
            f"{self.iterations():,}/{self.total_iterations:,} iterations, "
            f"{len(self.done) + len(self.failed)}/{len(self.specs)} trials{failed}{busy}"
        )

    @contextlib.contextmanager
    def polling(self) -> Iterator[SweepProgress]:
        """Poll every POLL_SECONDS in a thread while the sweep runs."""
        stop = threading.Event()

        def loop() -> None:
            while not stop.wait(POLL_SECONDS):
                self.poll()

        thread = threading.Thread(target=loop, name="macob-sweep-progress", daemon=True)
        thread.start()
        try:
            yield self
        finally:
            stop.set()
            thread.join()
