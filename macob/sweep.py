"""Sweeps: every (condition, trial index) of a study is one independent trial, run then evaluated.

    sweep(study, out, workers=2)                       a local process pool
    sweep(study, out, scheduler="tcp://host:8786")     a Dask distributed cluster

On disk (`out`):

    sweep.json                    the study (conditions, evaluation) and every trial's seed
    conditions.toml               a copy of the conditions file
    <condition>/trial-<i>/        one trial directory (macob.explore): config.json (arch, env,
                                  seed, ...), state.json, chunk_*.npz, then competence.npz /
                                  competence.json (macob.evaluate.competence) and sweep.json
                                  (condition, index, seed, the run times)
    <condition>/trial-<i>.lock    held while a process works on that trial
    <condition>/trial-<i>.progress   its iteration count while it runs (macob.sweep_progress)

`sweep()` reads top to bottom in three steps: the plan (macob.sweep_plan: each trial's
`TrialDir.status`, a conflicting directory refused before anything is written), the progress
(`start_progress`: the first line and the bar) and the execution (inline, a process pool or
Dask), each trial by `run_trial`.

A trial is a pure function of its specification: its seed comes from the condition name and
index, and `explore` resumes a checkpointed trial bit-identically. So re-running a sweep skips
the finished trials and resumes the others, and a trial whose worker died is simply run again
(locally: in a fresh worker, up to `POOL_RETRIES` times, macob.pool; on Dask: rescheduled by the
scheduler, with `retries` for errors); it continues from its last checkpoint. The lock file makes
a second process wait instead of writing the same trial at the same time (a worker that the
scheduler thinks dead may still be running). SIGTERM stops a sweep like Ctrl-C.
"""

from __future__ import annotations

import contextlib
import functools
import os
import platform
import signal
import sys
import threading
import time
import uuid
from collections.abc import Callable, Iterator
from contextlib import AbstractContextManager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tqdm import tqdm

from macob.atomic import DamagedRecordError, write_json
from macob.conditions import Study, TrialSpec, load_study
from macob.dask_client import connect, quiet_dask_logs
from macob.estimate import trial_seconds
from macob.evaluate.competence import evaluate_trial, load_competence, stored_settings
from macob.evaluate.summary import exploration_summary
from macob.exploration.lock import trial_lock
from macob.exploration.plugins import import_plugins
from macob.exploration.store import TrialStore
from macob.exploration.trial import explore_config
from macob.pool import run_pool
from macob.sweep_plan import plan, planned
from macob.sweep_progress import (
    ProgressWriter,
    SweepProgress,
    load_average,
    measured_rate,
    progress_file,
    start_line,
)
from macob.sweep_record import TRIAL_RECORD, append_run, read_trial_record, write_sweep_record

# what the sweep calls as a trial ends: (label, its summary or None, the error or None)
Finished = Callable[[str, dict | None, BaseException | None], None]
POOL_RETRIES = 2  # fresh workers a trial gets when its local worker dies


class SweepInterrupted(KeyboardInterrupt):
    """Ctrl-C during a sweep: checkpoints are on disk; the same command resumes."""

    def __init__(self, out: Path, done: int, total: int) -> None:
        super().__init__(
            f"interrupted: {done} of {total} trials finished in {out}; "
            "run the same command again to resume"
        )


@dataclass
class SweepResult:
    """What a sweep did: trial counts, per-trial summaries, failures (label -> message)."""

    out: Path
    total: int
    skipped: int = 0
    results: list[dict] = field(default_factory=list)
    meanwhile: int = 0  # trials another process finished while this sweep waited for them
    failures: dict[str, str] = field(default_factory=dict)
    seconds: float = 0.0

    @property
    def done(self) -> int:
        return self.skipped + len(self.results) + self.meanwhile


# ---------------------------------------------------------------------------------------------
# One trial (runs in a worker)


def _trial_lock(path: Path) -> AbstractContextManager[object]:
    """The trial's exclusive lock (macob.exploration.lock, shared with `macob explore`); a worker
    waits while another process holds it."""
    return trial_lock(path, wait=True)


def run_trial(spec: TrialSpec, out: str) -> dict:
    """Run (or resume) one trial of a sweep, then evaluate it; idempotent. Returns a summary,
    with "meanwhile": True when another process finished the trial while this one waited."""
    path = Path(out) / spec.path
    path.parent.mkdir(parents=True, exist_ok=True)
    c, e = spec.condition, spec.evaluation
    with _trial_lock(path):
        import_plugins(c.imports)  # a worker process registers the condition's architecture
        if planned(Path(out), spec).done:  # by another process (a second sweep) since the plan
            return {**trial_summary(spec, out), "meanwhile": True}
        before = TrialStore(path).committed()
        start = time.perf_counter()
        report = ProgressWriter(progress_file(Path(out), spec), c.iterations)
        trial = explore_config(spec.config, path, progress=report)
        report.remove()
        explored = time.perf_counter()
        had = stored_settings(path)
        competence = evaluate_trial(path, e.goals, e.models, e.checkpoints)
        evaluated = time.perf_counter()
        record = _trial_record(path / TRIAL_RECORD)
        healed = record is None and (path / TRIAL_RECORD).is_file()
        record = record or {
            "study": spec.study,
            "condition": c.name,
            "index": spec.index,
            "seed": spec.seed,
            "runs": [],
        }
        run = {
            "host": platform.node(),
            "pid": os.getpid(),
            "from_iteration": before,
            "to_iteration": trial.iterations,
            "explore_seconds": explored - start if before < c.iterations else 0.0,
            "evaluate_seconds": evaluated - explored if had != competence.settings else 0.0,
        }
        if run["explore_seconds"] or run["evaluate_seconds"]:
            record["runs"].append(run)
        if run["explore_seconds"] or run["evaluate_seconds"] or healed:
            write_json(path / TRIAL_RECORD, record)
        return trial_summary(spec, out, run)


def _trial_record(path: Path) -> dict | None:
    """A trial's sweep.json, or None when there is none or it is damaged (said in one line:
    the record of its earlier runs is started again)."""
    if not path.is_file():
        return None
    try:
        return read_trial_record(path)
    except DamagedRecordError as damage:
        print(
            f"macob: {damage}; started again (the record of its earlier runs is lost)",
            file=sys.stderr,
        )
        return None


def trial_summary(spec: TrialSpec, out: str | Path, run: dict | None = None) -> dict:
    """What a sweep reports of a finished trial: its seed, run, cells and median errors.

    run: this run's record; by default the trial's last recorded run (zeros when there is none).
    """
    path = Path(out) / spec.path
    if run is None:
        runs = (_trial_record(path / TRIAL_RECORD) or {}).get("runs", [])
        run = runs[-1] if runs else {"explore_seconds": 0.0, "evaluate_seconds": 0.0}
    competence = load_competence(path)
    if competence is None:
        raise ValueError(f"{path} holds no competence result; run the sweep again to evaluate it")
    medians = competence.medians()[-1]
    return {
        "label": spec.label,
        "seed": spec.seed,
        **run,
        "cells": exploration_summary(path)["cells"],
        "competence": dict(zip(competence.models, medians.tolist(), strict=True)),
    }


# ---------------------------------------------------------------------------------------------
# Running


def sweep(
    study: Study | str | Path,
    out: str | Path,
    workers: int = 1,
    scheduler: str | None = None,
    progress: bool = True,
    retries: int = 3,
    security: object = None,
) -> SweepResult:
    """Run every trial of a study that is not finished, then evaluate it.

    study: a Study or a conditions file
    out: the sweep directory (created; shared by all workers when on a cluster)
    workers: local processes (ignored with a scheduler); 1 runs in this process
    scheduler: a Dask scheduler address ("tcp://host:8786"), a scheduler file (JSON), or a
        cluster object with a `scheduler_address` (e.g. dask_jobqueue.SLURMCluster)
    retries: Dask retries of a trial that raised (a trial lost with its worker is rescheduled
        by the scheduler, up to distributed.scheduler.allowed-failures times)
    security: a distributed.security.Security for a TLS scheduler (default: the cluster
        object's, else Dask's configuration, distributed.comm.tls.*)
    Nothing is written before the study, `out` and the scheduler are checked.
    """
    if str(out) == "":
        raise ValueError("the sweep needs an output directory (out=...), got ''")
    study = load_study(study) if not isinstance(study, Study) else study
    out = Path(out).resolve()
    if workers < 1:
        raise ValueError(f"workers must be >= 1, got {workers}")
    specs = study.trials()
    pending = plan(study, out, specs).pending  # 1. plan: what each trial needs
    client = connect(scheduler, security) if scheduler is not None and pending else None
    healed = write_sweep_record(out, study)
    if healed:
        print(f"macob: {healed}", file=sys.stderr)
    result = SweepResult(out=out, total=len(specs), skipped=len(specs) - len(pending))
    if not pending:
        return result
    local = None if client is not None else min(workers, len(pending))
    shown = start_progress(study.name, out, specs, pending, local, progress)  # 2. progress
    report = _Finished(result, shown, progress)
    start = time.perf_counter()
    try:  # 3. execute
        with _terminate_interrupts(), shown.polling() if progress else contextlib.nullcontext():
            if client is not None:
                _run_dask(pending, out, client, retries, report)
            elif workers == 1:
                _run_inline(pending, out, report)
            else:
                _run_pool(pending, out, workers, report, shown.bar.write)
    except KeyboardInterrupt:
        shown.bar.close()
        raise SweepInterrupted(out, result.done, result.total) from None
    finally:
        result.seconds = time.perf_counter() - start
        _record_run(out, result, workers, scheduler)
    shown.bar.close()
    return result


def start_progress(
    name: str,
    out: Path,
    specs: list[TrialSpec],
    pending: list[TrialSpec],
    workers: int | None,
    progress: bool,
) -> SweepProgress:
    """The sweep's first line (what is left, `start_line`; workers: local ones, None on a
    cluster) and its bar (`SweepProgress`, drawn once), both only when `progress`."""
    estimate = {spec.label: trial_seconds(spec) for spec in specs}
    cores = os.cpu_count() or 1
    done = {s.label for s in specs} - {s.label for s in pending}
    if progress:
        left = sum(estimate[spec.label] for spec in pending)
        measured = measured_rate(out, [s for s in specs if s.label in done], estimate)
        line = start_line(len(pending), left, workers, load_average(), cores, measured)
        print(line, file=sys.stderr)
    bar = tqdm(
        total=sum(estimate.values()),
        disable=not progress,
        desc=name,
        dynamic_ncols=True,
        smoothing=0,
        bar_format="{desc}: {percentage:3.0f}%|{bar}| [{elapsed}<{remaining}{postfix}]",
    )
    shown = SweepProgress(bar, out, specs, estimate, done, cores)
    shown.poll()
    bar.initial = bar.n  # tqdm's rate is (n - initial) / elapsed: this run's work alone
    return shown


class _Finished:
    """What the sweep does as each trial ends: count it in the result, say it, redraw."""

    def __init__(self, result: SweepResult, shown: SweepProgress, progress: bool) -> None:
        self.result, self.shown, self.progress = result, shown, progress

    def __call__(self, label: str, summary: dict | None, error: BaseException | None) -> None:
        result, say = self.result, self.shown.bar.write
        if error is not None:
            first = str(error).strip().splitlines()[0] if str(error).strip() else ""
            result.failures[label] = f"{type(error).__name__}: {first}"
            say(f"failed {label}: {result.failures[label]}")
        elif summary is not None and summary.get("meanwhile"):
            result.meanwhile += 1
            if self.progress:
                say(f"done {label} by another process meanwhile")
        elif summary is not None:
            result.results.append(summary)
            if self.progress:
                cells = " ".join(f"{k} {v}" for k, v in summary["cells"].items())
                comp = " ".join(f"{k} {v:.3f}" for k, v in summary["competence"].items())
                say(
                    f"done {label} ({summary['explore_seconds']:.0f} s): cells {cells}; "
                    f"median error {comp}"
                )
        self.shown.finished(label, failed=error is not None)


def _record_run(out: Path, result: SweepResult, workers: int, scheduler: object) -> None:
    """Append this run (wall time, executor, counts) to the sweep's history in sweep.json."""
    where = (
        f"dask {getattr(scheduler, 'scheduler_address', scheduler)}"
        if scheduler
        else f"{workers} local worker(s)"
    )
    append_run(
        out,
        {
            "finished": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
            "seconds": round(result.seconds, 1),
            "executor": where,
            "host": platform.node(),
            "ran": len(result.results),
            "skipped": result.skipped,
            "meanwhile": result.meanwhile,
            "failed": len(result.failures),
            "total": result.total,
        },
    )


def _run_inline(pending: list[TrialSpec], out: Path, finished: Finished) -> None:
    for spec in pending:
        try:
            summary = run_trial(spec, str(out))
        except Exception as error:  # noqa: BLE001 - reported per trial
            finished(spec.label, None, error)
        else:
            finished(spec.label, summary, None)


@contextlib.contextmanager
def _terminate_interrupts() -> Iterator[None]:
    """SIGTERM raises KeyboardInterrupt (as Ctrl-C does) in the main thread while a sweep runs."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def interrupt(signum: int, frame: object) -> None:
        raise KeyboardInterrupt("terminated")

    previous = signal.signal(signal.SIGTERM, interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def _run_pool(
    pending: list[TrialSpec],
    out: Path,
    workers: int,
    finished: Finished,
    say: Callable[[str], None],
) -> None:
    run_pool(
        functools.partial(run_trial, out=str(out)),
        pending,
        workers,
        lambda spec, summary, error: finished(spec.label, summary, error),
        retries=POOL_RETRIES,
        describe=lambda spec: spec.label,
        say=say,
    )


def _run_dask(
    pending: list[TrialSpec], out: Path, client: Any, retries: int, finished: Finished
) -> None:
    """Run the trials on a connected client (closed at the end).

    A trial whose future the cluster cancelled or lost (the scheduler died, say) but that is
    finished on disk is reported as done: a worker completed it.
    """
    from distributed import as_completed  # lazy: only for a Dask cluster

    token = uuid.uuid4().hex[:8]
    futures = {}
    with quiet_dask_logs():
        try:
            for rank, spec in enumerate(pending):
                future = client.submit(
                    run_trial,
                    spec,
                    str(out),
                    pure=False,
                    retries=retries,
                    priority=len(pending) - rank,
                    key=f"macob-{token}-{spec.label.replace('/', '-')}",
                )
                futures[future] = spec
            for future in as_completed(futures):
                spec = futures[future]
                try:
                    summary = future.result() if future.status == "finished" else None
                except Exception:  # noqa: BLE001 - the result was lost with the scheduler
                    summary = None
                if summary is not None:
                    finished(spec.label, summary, None)
                elif planned(out, spec).done:
                    finished(spec.label, trial_summary(spec, out), None)
                elif future.status == "error":
                    finished(spec.label, None, future.exception())
                else:
                    lost = (
                        "the scheduler was lost"
                        if client.status != "running"
                        else (f"{future.status} by the cluster")
                    )
                    finished(spec.label, None, RuntimeError(f"{lost}; its last checkpoint is kept"))
        except BaseException:
            with contextlib.suppress(Exception):
                client.cancel(list(futures))
            raise
        finally:
            with contextlib.suppress(Exception):
                client.close()
