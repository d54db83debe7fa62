"""SIGINT and SIGTERM during a trial: stop between whole iterations, never inside a commit.

While `deferring`, a signal is only noted (`signum`) and the trial loop stops at the next
iteration boundary, after committing; outside it (waiting for the lock, replaying a stored
trial, where nothing is written) the signal raises `Stopped` at once. Handlers are installed
only in the main thread (elsewhere, e.g. a Dask worker thread, signals never reach the trial),
and not for a signal the process ignores (a pool worker at rest, a background job).

Python may run the handler where an exception cannot propagate (a weakref callback of the import
machinery, a finaliser): there `Stopped` is dropped silently instead of printed as "Exception
ignored in ...", and the noted `signum` stops the caller when the stretch ends.
"""

from __future__ import annotations

import contextlib
import signal
import sys
import threading
from collections.abc import Iterator
from typing import Any

SIGNALS = (signal.SIGINT, signal.SIGTERM)


class Stopped(KeyboardInterrupt):
    """A signal stopped the trial before anything was written."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


class StopSignals:
    """Context manager: SIGINT / SIGTERM noted (deferred) or raised as Stopped."""

    def __init__(self) -> None:
        self.signum: int | None = None
        self.deferring = True
        self._previous: dict[int, Any] = {}

    def __enter__(self) -> StopSignals:
        if threading.current_thread() is threading.main_thread():
            for signum in SIGNALS:
                if signal.getsignal(signum) is not signal.SIG_IGN:
                    self._previous[signum] = signal.signal(signum, self._handle)
        return self

    def __exit__(self, *exc: object) -> None:
        for signum, handler in self._previous.items():
            signal.signal(signum, handler)

    def _handle(self, signum: int, frame: object) -> None:
        self.signum = signum
        if not self.deferring:
            raise Stopped(signum)

    @contextlib.contextmanager
    def immediate(self) -> Iterator[None]:
        """A stretch where a signal (also one noted before) raises Stopped at once."""
        if self.signum is not None:
            raise Stopped(self.signum)
        self.deferring = False
        previous_hook = sys.unraisablehook

        def drop_stopped(unraisable: Any) -> None:
            if not isinstance(unraisable.exc_value, Stopped):
                previous_hook(unraisable)

        sys.unraisablehook = drop_stopped
        try:
            yield
        finally:
            sys.unraisablehook = previous_hook
            self.deferring = True
