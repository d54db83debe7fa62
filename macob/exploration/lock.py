"""One writer per trial directory: an exclusive `flock` on `<trial dir>.lock`.

The lock file holds one line, "<host> <pid>", naming the holder for humans and for the refusal
message. The kernel drops the lock when its process dies (even by SIGKILL), so a lock left by a
dead process is simply taken over and its line rewritten. The lock is re-entrant within one
thread (the sweep holds it around `explore`, which takes it too).
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import platform
import threading
from collections.abc import Iterator
from pathlib import Path

from macob.atomic import FILE_MODE

_held = threading.local()


class TrialLocked(RuntimeError):
    """Another process is writing this trial directory."""

    def __init__(self, path: Path, holder: str) -> None:
        super().__init__(
            f"{path} is being written by another process ({holder}); wait for it "
            "to finish, or pass --wait (wait=True) to wait for it"
        )
        self.path, self.holder = path, holder


def lock_path(path: Path) -> Path:
    """Where the lock of trial directory `path` lives: beside it, `<name>.lock`."""
    path = Path(path).resolve()  # "." or "runs/t3/" name their folder too
    return path.with_name(path.name + ".lock")


def holder(path: Path) -> str:
    """ "host H, PID P" of the process named in the lock file of `path`, or "unknown"."""
    try:
        host, pid = lock_path(path).read_text().split()
    except (OSError, ValueError):
        return "unknown holder"
    return f"host {host}, PID {pid}"


@contextlib.contextmanager
def trial_lock(path: Path, wait: bool = True) -> Iterator[None]:
    """Hold the exclusive lock of trial directory `path` (its parent must exist).

    wait: block until the holder is gone; else raise TrialLocked naming it.
    """
    key = str(Path(path).resolve())
    held = _held.__dict__.setdefault("paths", set())
    if key in held:
        yield
        return
    fd = os.open(lock_path(path), os.O_RDWR | os.O_CREAT, FILE_MODE)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | (0 if wait else fcntl.LOCK_NB))
        except BlockingIOError:
            raise TrialLocked(Path(path), holder(path)) from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{platform.node()} {os.getpid()}\n".encode(), 0)
        held.add(key)
        try:
            yield
        finally:
            held.discard(key)
            fcntl.flock(fd, fcntl.LOCK_UN)
    finally:
        os.close(fd)


def locked(path: Path) -> bool:
    """Whether a process holds the lock of trial directory `path` now (a read-only probe: a
    shared lock tried without waiting and dropped at once; no lock file: False). A writer that
    asks for the lock in the same microseconds waits for the probe (`trial_lock(wait=True)`, as
    a sweep's workers do) or, without waiting, is refused as if the trial were busy."""
    try:
        fd = os.open(lock_path(path), os.O_RDONLY)
    except FileNotFoundError:
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
    except BlockingIOError:
        return True
    finally:
        os.close(fd)  # closing the descriptor drops a shared lock it took
    return False
