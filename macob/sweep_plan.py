"""A sweep's plan: what each trial of a study needs in a sweep directory, from one answer per
trial (`TrialDir.status`), before anything runs.

    plan(study, out)        refuses an `out` that cannot hold the study (a file, a single
                            trial's directory, read-only, trials of other settings), then
                            gives every trial's status and need
    Plan.pending            the trials to run, in run order (`run_order`)

A trial needs nothing when it is evaluated as the study asks and its sweep record (its
sweep.json) reads; else it is run (`macob.sweep.run_trial`), which explores what is missing,
heals what is damaged and evaluates.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from macob.atomic import DamagedRecordError
from macob.conditions import Study, TrialSpec
from macob.estimate import trial_seconds
from macob.exploration.trialdir import TrialDir, TrialStatus
from macob.sweep_record import SWEEP_FILE, read_trial_record, trial_status


@dataclass(frozen=True)
class PlannedTrial:
    """One trial of the plan: its status and whether its sweep record reads."""

    spec: TrialSpec
    status: TrialStatus
    record_intact: bool = True

    @property
    def done(self) -> bool:
        """Nothing to do: evaluated as asked, with an intact record."""
        return self.status is TrialStatus.EVALUATED and self.record_intact


@dataclass(frozen=True)
class Plan:
    """Every trial of a study in a sweep directory `out`, with what it needs."""

    out: Path
    trials: tuple[PlannedTrial, ...]

    @property
    def pending(self) -> list[TrialSpec]:
        """The trials to run, in `run_order`."""
        return sorted((t.spec for t in self.trials if not t.done), key=run_order)

    def counts(self) -> dict[TrialStatus, int]:
        """How many trials are in each status."""
        return {s: sum(t.status is s for t in self.trials) for s in TrialStatus}


def run_order(spec: TrialSpec) -> tuple[int, float]:
    """Trials run round by round (every condition's trial 0, then every trial 1, ...), so a sweep
    stopped part-way holds the same number of trials of every condition; within a round the
    longest start first."""
    return spec.index, -trial_seconds(spec)


def check_out(out: Path) -> None:
    """Refuse, before writing anything, an `out` that is a file, a trial directory or read-only."""
    existing = next(p for p in (out, *out.parents) if p.exists())
    if not existing.is_dir():
        raise ValueError(f"{existing} is a file, not a directory; give a sweep directory")
    if (out / "config.json").is_file():
        raise ValueError(
            f"{out} is the directory of a single trial (macob explore); give the "
            "sweep a directory of its own"
        )
    if not os.access(existing, os.W_OK | os.X_OK):
        raise ValueError(f"{existing} is not writable; give another --out directory")


def record_intact(out: Path, spec: TrialSpec) -> bool:
    """Whether the trial's sweep.json is absent or reads (a damaged one is rewritten by a run)."""
    record = out / spec.path / SWEEP_FILE
    try:
        if record.is_file():
            read_trial_record(record)
    except DamagedRecordError:
        return False
    return True


def planned(out: Path, spec: TrialSpec) -> PlannedTrial:
    """One trial's status in `out` and whether its record reads."""
    return PlannedTrial(spec, trial_status(out, spec), record_intact(out, spec))


def _conflict(out: Path, spec: TrialSpec) -> str:
    """How a CONFLICTING trial directory differs from the trial of `spec`."""
    trial = TrialDir(out / spec.path)
    if not trial.store.exists():
        return "not a trial directory"
    return ", ".join(trial.conflicts(spec.config))


def plan(study: Study, out: Path, specs: list[TrialSpec] | None = None) -> Plan:
    """The plan of `study` (or of its trials `specs`) in the sweep directory `out`; refuses
    (ValueError, one line) an `out` that cannot hold it, naming the first conflicting trial."""
    check_out(out)
    trials = tuple(planned(out, spec) for spec in (study.trials() if specs is None else specs))
    bad = [
        f"{t.spec.label}: {_conflict(out, t.spec)}"
        for t in trials
        if t.status is TrialStatus.CONFLICTING
    ]
    if bad:
        more = f" (and {len(bad) - 1} more)" if len(bad) > 1 else ""
        raise ValueError(
            f"{out} holds trials of another study: {bad[0]}{more}; use another --out directory"
        )
    return Plan(out, trials)
