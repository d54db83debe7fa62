"""What state is this trial directory in? One answer, `TrialDir(path).status(config, evaluation)`,
for the sweep, the report and the CLI.

    ABSENT        nothing there yet (no directory, or an empty one)
    CONFLICTING   another trial (other settings, more iterations than asked), or not a trial
    DAMAGED       a record (config.json, state.json) or a committed chunk is damaged or missing:
                  running the trial heals it (macob.exploration.store)
    PARTIAL       the same trial, explored to fewer iterations than asked: running it resumes
    EXPLORED      explored to the end, every chunk intact, not evaluated as asked
    EVALUATED     explored and evaluated as asked (`evaluation` given)

The store does not know how a trial is evaluated: `evaluation` is any object with
`holds(path, stored_config) -> bool` (the sweep's is `macob.sweep_record.StudyEvaluation`).
"""

from __future__ import annotations

import enum
from pathlib import Path
from typing import Any, Protocol

from macob.atomic import DamagedRecordError
from macob.exploration.config import TrialConfig
from macob.exploration.store import DamagedTrialError, NotATrialError, TrialStore


class TrialStatus(enum.Enum):
    """A trial directory's state (see the module docstring)."""

    ABSENT = "absent"
    PARTIAL = "partial"
    DAMAGED = "damaged"
    EXPLORED = "explored"
    EVALUATED = "evaluated"
    CONFLICTING = "conflicting"


class EvaluationCheck(Protocol):
    """An evaluation a trial directory may hold."""

    def holds(self, path: Path, config: dict[str, Any]) -> bool:
        """Whether the trial at `path`, whose config.json is `config`, holds its result."""
        ...


class TrialDir:
    """One trial directory, asked what state it is in for a wanted TrialConfig."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.store = TrialStore(self.path)

    def conflicts(self, config: TrialConfig) -> list[str]:
        """How the stored trial differs from `config`: `TrialConfig.conflicts`, and "iterations"
        when it holds more than asked; [] without a config.json. A damaged config.json raises
        DamagedRecordError."""
        if not self.store.exists():
            return []
        stored = self.store.config()
        try:
            have = TrialConfig.from_json(stored, self.path)
        except ValueError as error:
            return [f"its config.json ({error})"]
        diff = have.conflicts(config)
        if have.iterations > config.iterations:
            diff.append(f"iterations {have.iterations!r} (wanted {config.iterations!r})")
        return diff

    def verify(self) -> None:
        """Raise what makes the trial DAMAGED, named in one line (DamagedRecordError for a
        record, DamagedTrialError for a chunk); nothing when the records and chunks are
        intact or absent."""
        if not self.store.exists():
            if self.store.state_path.is_file():
                raise DamagedRecordError(self.store.config_path, "missing beside a state.json")
            return
        self.store.config()
        self.store.verify()

    def status(self, config: TrialConfig, evaluation: EvaluationCheck | None = None) -> TrialStatus:
        """The directory's state for a trial of `config` (evaluated by `evaluation`, if given:
        without one, a finished trial is EXPLORED). Every committed chunk is verified."""
        store = self.store
        try:
            store.check_is_trial()
        except NotATrialError:
            return TrialStatus.CONFLICTING
        if not (store.exists() or store.state_path.is_file()):
            return TrialStatus.ABSENT
        try:
            self.verify()
            if self.conflicts(config):
                return TrialStatus.CONFLICTING
            state = store.state()
        except (DamagedRecordError, DamagedTrialError):
            return TrialStatus.DAMAGED
        if state.iterations < config.iterations:
            return TrialStatus.PARTIAL
        if evaluation is not None and evaluation.holds(self.path, store.config()):
            return TrialStatus.EVALUATED
        return TrialStatus.EXPLORED
