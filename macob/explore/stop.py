"""SIGINT and SIGTERM during a trial: stop between whole iterations, never inside a commit.

While `deferring`, a signal is only noted (`signum`) and the trial loop stops at the next
iteration boundary, after committing; outside it (waiting for the lock, replaying a stored
trial, where nothing is written) the signal raises `Stopped` at once. Handlers are installed
only in the main thread (elsewhere, e.g. a Dask worker thread, signals never reach the trial),
and not for a signal the process ignores (a pool worker at rest, a background job).
"""

from __future__ import annotations

import contextlib
import signal
import threading

SIGNALS = (signal.SIGINT, signal.SIGTERM)


class Stopped(KeyboardInterrupt):
    """A signal stopped the trial before anything was written."""

    def __init__(self, signum: int):
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


class StopSignals:
    """Context manager: SIGINT / SIGTERM noted (deferred) or raised as Stopped."""

    def __init__(self):
        self.signum: int | None = None
        self.deferring = True
        self._previous: dict[int, object] = {}

    def __enter__(self) -> StopSignals:
        if threading.current_thread() is threading.main_thread():
            for signum in SIGNALS:
                if signal.getsignal(signum) is not signal.SIG_IGN:
                    self._previous[signum] = signal.signal(signum, self._handle)
        return self

    def __exit__(self, *exc):
        for signum, handler in self._previous.items():
            signal.signal(signum, handler)

    def _handle(self, signum, frame):
        self.signum = signum
        if not self.deferring:
            raise Stopped(signum)

    @contextlib.contextmanager
    def immediate(self):
        """A stretch where a signal (also one noted before) raises Stopped at once."""
        if self.signum is not None:
            raise Stopped(self.signum)
        self.deferring = False
        try:
            yield
        finally:
            self.deferring = True
