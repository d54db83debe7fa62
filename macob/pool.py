"""A local process pool that survives a dead worker and does not outlive its parent.

    run_pool(func, items, workers, finished, retries=2)

Each worker is a spawned process that runs `func(item)` for one item at a time, sent through its
own pipe. A worker that dies (kill -9, out of memory) costs its item one retry in a fresh worker
while the others go on; after `retries` deaths the item is reported as failed (`WorkerDied`).
Interrupting the pool (Ctrl-C, or SIGTERM turned into KeyboardInterrupt by the caller) sends
SIGINT once to every busy worker, waits for them to return, then stops them all. Workers run in
their own process group, so a Ctrl-C in a terminal reaches only the parent, which forwards it.
A worker whose parent dies (even by SIGKILL) interrupts itself: `func` sees a KeyboardInterrupt.
A worker leaves with `os._exit` once its work is over (what `func` wrote it made durable): the
interpreter's teardown of numpy, numba and MuJoCo would add most of a second. It holds no
named semaphore (tqdm's default lock is one, and a worker killed with it left a "leaked
semaphore" warning behind), so nothing is left for the resource tracker to clean up.

`func` and the items must be picklable (a module-level function, a functools.partial of one).
"""

from __future__ import annotations

import contextlib
import os
import pickle
import signal
import sys
import threading
import time
from collections import Counter, deque
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from multiprocessing import connection, get_context
from multiprocessing.connection import Connection
from multiprocessing.process import BaseProcess
from typing import Any

from threadpoolctl import threadpool_limits
from tqdm import tqdm

PARENT_POLL_SECONDS = 0.1  # how often a worker checks that its parent is alive
GRACE_SECONDS = 60.0  # how long an interrupted worker may take to return before it is killed


# finished(item, value, error): the value, or the exception the item raised (the other None)
Finished = Callable[[Any, Any, BaseException | None], None]
Reply = tuple[str, Any]  # ("done" | "error" | "interrupted", value) from a worker


class WorkerDied(RuntimeError):
    """The worker running an item died every time it was tried."""


# ---------------------------------------------------------------------------------------------
# In the worker


def _watch_parent(parent: int) -> None:
    """Interrupt this process when its parent is gone (it was re-parented)."""
    while os.getppid() == parent:
        time.sleep(PARENT_POLL_SECONDS)
    os.kill(os.getpid(), signal.SIGINT)
    time.sleep(GRACE_SECONDS)
    os._exit(1)


def _sendable(error: BaseException) -> BaseException:
    try:
        pickle.dumps(error)
    except Exception:  # noqa: BLE001 - any unpicklable exception becomes its message
        return RuntimeError(f"{type(error).__name__}: {error}")
    return error


def _worker(conn: Connection, parent: int, func: Callable[[Any], Any]) -> None:
    """Run items from `conn` until it is closed, then leave at once (`os._exit`)."""
    os.setpgid(0, 0)
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # idle workers ignore Ctrl-C
    threading.Thread(target=_watch_parent, args=(parent,), daemon=True).start()
    threadpool_limits(1)  # one BLAS thread per worker
    tqdm.set_lock(threading.RLock())  # not a multiprocessing lock: no named semaphore
    _serve(conn, func)
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(0)


def _serve(conn: Connection, func: Callable[[Any], Any]) -> None:
    """Run items from `conn` until it is closed or the parent is gone; reply ("done" | "error" |
    "interrupted", value) to each."""
    while True:
        try:
            item = conn.recv()
        except (EOFError, OSError):
            return
        signal.signal(signal.SIGINT, signal.default_int_handler)  # busy: interruptible
        try:
            reply = ("done", func(item))
        except KeyboardInterrupt as interrupted:
            reply = ("interrupted", str(interrupted))
        except Exception as error:  # noqa: BLE001 - reported to the parent per item
            reply = ("error", _sendable(error))
        finally:
            signal.signal(signal.SIGINT, signal.SIG_IGN)
        try:
            conn.send(reply)
        except OSError:  # the parent is gone
            return
        if reply[0] == "interrupted":
            return


# ---------------------------------------------------------------------------------------------
# In the parent


@dataclass
class _Slot:
    process: BaseProcess
    conn: Connection
    item: tuple[int, Any] | None = None  # (key, item) while busy


def _how(exitcode: int | None) -> str:
    if exitcode is not None and exitcode < 0:
        try:
            return f"killed by {signal.Signals(-exitcode).name}"
        except ValueError:
            return f"killed by signal {-exitcode}"
    return f"exit code {exitcode}"


def run_pool(
    func: Callable[[Any], Any],
    items: Iterable[Any],
    workers: int,
    finished: Finished,
    retries: int = 2,
    describe: Callable[[Any], str] = str,
    say: Callable[[str], None] = print,
) -> None:
    """Run `func(item)` for every item on `workers` processes; `finished(item, value, error)`.

    finished: called in this process once per item, with the value or the exception raised
    describe: item -> a short name for messages; say: prints one line (a worker died, a retry)
    Raises KeyboardInterrupt when interrupted (after the busy workers have returned).
    """
    context = get_context("spawn")
    queue = deque(enumerate(items))
    deaths: Counter[int] = Counter()

    def start() -> _Slot:
        ours, theirs = context.Pipe()
        process = context.Process(target=_worker, args=(theirs, os.getpid(), func), daemon=True)
        process.start()
        theirs.close()
        return _Slot(process, ours)

    slots = [start() for _ in range(min(workers, len(queue)))]

    def died(index: int) -> None:
        """The worker of slots[index] died: retry its item (a fresh worker starts when needed)."""
        slot = slots[index]
        slot.process.join()
        assert slot.item is not None  # a busy slot's
        (key, item), slot.item = slot.item, None
        deaths[key] += 1
        how = _how(slot.process.exitcode)
        if deaths[key] <= retries:
            queue.appendleft((key, item))
            say(
                f"worker {slot.process.pid} {how} while running {describe(item)}; retrying it "
                f"in a fresh worker ({deaths[key]} of {retries})"
            )
        else:
            finished(item, None, WorkerDied(f"its worker died {deaths[key]} times, last {how}"))

    def receive(index: int, timeout: float | None = 0.0) -> Reply | None:
        """The reply of a busy worker, or None when it died without one."""
        slot = slots[index]
        try:
            if slot.conn.poll(timeout):
                return slot.conn.recv()
        except (EOFError, OSError):
            pass
        return None

    try:
        while queue or any(s.item for s in slots):
            for index, slot in enumerate(slots):
                if slot.item is None and queue:
                    if not slot.process.is_alive():
                        slot.conn.close()
                        slots[index] = slot = start()
                    slot.item = queue.popleft()
                    with contextlib.suppress(OSError):  # it just died: its sentinel tells
                        slot.conn.send(slot.item[1])
            busy: dict[Any, int] = {
                w: i for i, s in enumerate(slots) if s.item for w in (s.conn, s.process.sentinel)
            }
            for index in sorted(set(busy[w] for w in connection.wait(list(busy)))):
                reply = receive(index)
                if reply is None:
                    died(index)
                    continue
                done = slots[index].item
                assert done is not None  # a busy slot's
                item, slots[index].item = done[1], None
                kind, value = reply
                if kind == "interrupted":
                    raise KeyboardInterrupt(value)
                finished(
                    item, value if kind == "done" else None, value if kind == "error" else None
                )
    except KeyboardInterrupt:
        _interrupt(slots, receive, finished)
        raise
    finally:
        _stop(slots)


def _interrupt(
    slots: list[_Slot], receive: Callable[[int, float], Reply | None], finished: Finished
) -> None:
    """SIGINT to every busy worker; report the items that still finished."""
    for slot in slots:
        if slot.item and slot.process.is_alive() and slot.process.pid is not None:
            os.kill(slot.process.pid, signal.SIGINT)
    end = time.monotonic() + GRACE_SECONDS
    for index, slot in enumerate(slots):
        if slot.item:
            reply = receive(index, max(0.0, end - time.monotonic()))
            if reply is not None and reply[0] == "done" and slot.item is not None:
                finished(slot.item[1], reply[1], None)


def _stop(slots: list[_Slot]) -> None:
    """Close every pipe (an idle worker leaves at once), then join, killing what is left."""
    for slot in slots:
        slot.conn.close()
    end = time.monotonic() + 10
    for slot in slots:
        slot.process.join(max(0.0, end - time.monotonic()))
        if slot.process.is_alive():
            slot.process.kill()
            slot.process.join()
