"""Connecting a sweep to a Dask distributed cluster (the cluster extra).

connect(scheduler, security=None)   a distributed.Client for an address ("tcp://host:8786"),
                                    a scheduler file or a cluster object (dask-jobqueue)
quiet_dask_logs()                   distributed's own error logs silenced while a sweep runs
"""

from __future__ import annotations

import contextlib
import json
import logging
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from macob.extras import MissingExtra


def connect(scheduler: object, security: object = None) -> Any:
    """A distributed.Client for an address, a scheduler file or a cluster object.

    The connection timeout is Dask's distributed.comm.timeouts.connect (30 s by default).
    """
    try:
        import dask  # lazy, as distributed: only for a Dask cluster (the cluster extra)
        from distributed import Client
    except ImportError:
        raise MissingExtra("cluster", "--scheduler (a Dask cluster)") from None

    address = getattr(scheduler, "scheduler_address", scheduler)
    if security is None:
        security = getattr(scheduler, "security", None)
    if isinstance(address, str | Path) and Path(address).is_file():
        address = scheduler_file_address(Path(address))
    timeout = dask.config.get("distributed.comm.timeouts.connect")
    try:
        return Client(address, timeout=timeout, security=security)
    except Exception as error:  # noqa: BLE001 - distributed raises many kinds; one line
        message = str(error).splitlines()[0] if str(error) else type(error).__name__
        raise RuntimeError(f"cannot reach the Dask scheduler {address}: {message}") from None


def scheduler_file_address(file: Path) -> str:
    """The address in a scheduler file (`dask scheduler --scheduler-file`)."""
    try:
        address = json.loads(file.read_text())["address"]
    except (ValueError, KeyError, TypeError):
        raise RuntimeError(
            f'{file} is not a Dask scheduler file (JSON with an "address", '
            "as `dask scheduler --scheduler-file` writes)"
        ) from None
    if not isinstance(address, str):
        raise RuntimeError(f"{file}: the scheduler address must be a string, got {address!r}")
    return address


@contextlib.contextmanager
def quiet_dask_logs() -> Iterator[None]:
    """Silence distributed's own error logs (tracebacks of a lost scheduler) while a sweep runs:
    the sweep reports every trial's outcome in one line itself."""
    names = [
        "distributed",
        *(n for n in logging.root.manager.loggerDict if n.startswith("distributed.")),
    ]
    levels = {name: logging.getLogger(name).level for name in names}
    for name in names:
        logging.getLogger(name).setLevel(logging.CRITICAL)
    try:
        yield
    finally:
        for name, level in levels.items():
            logging.getLogger(name).setLevel(level)
