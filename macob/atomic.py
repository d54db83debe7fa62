"""Atomic, durable file writes: a temporary file in the same folder, fsync, `os.replace`, fsync
of the folder.

A crash or a signal never leaves a half-written file under the final name, and once a write
returns the file survives a power cut. Files get the mode the umask allows (0666 & ~umask), like
`open()`, not the temporary file's private 0600.
"""

from __future__ import annotations

import errno
import io
import json
import os
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

PAUSE_ENV = "MACOB_TEST_PAUSE_AT"
PAUSE_SECONDS_ENV = "MACOB_TEST_PAUSE_SECONDS"
_passed: dict[str, int] = {}


def _read_umask() -> int:
    """The process umask, read without changing it where /proc allows (no race with threads)."""
    try:
        with open("/proc/self/status") as status:
            for line in status:
                if line.startswith("Umask:"):
                    return int(line.split()[1], 8)
    except OSError:
        pass
    mask = os.umask(0o022)  # set-and-restore at import, before any thread writes a file
    os.umask(mask)
    return mask


FILE_MODE = 0o666 & ~_read_umask()


def pause_at(point: str) -> None:
    """Test hook: block here when MACOB_TEST_PAUSE_AT names `point` (or `point@k`, its k-th pass).

    Prints "macob-test: paused at <point>" to stderr, then sleeps MACOB_TEST_PAUSE_SECONDS
    (default 30), so a test can signal or kill a writer at a known instant. A no-op otherwise.
    """
    wanted = os.environ.get(PAUSE_ENV)
    if not wanted:
        return
    _passed[point] = _passed.get(point, 0) + 1
    name, _, nth = wanted.partition("@")
    if name == point and _passed[point] == int(nth or 1):
        sys.stderr.write(f"macob-test: paused at {point}\n")
        sys.stderr.flush()
        time.sleep(float(os.environ.get(PAUSE_SECONDS_ENV, "30")))


def fsync_dir(path: Path) -> None:
    """Make a rename or unlink in folder `path` durable."""
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


class WriteError(OSError):
    """A file could not be written (full disk, I/O error): "cannot write <path>: <reason>".
    errno and strerror are the OSError's; nothing is left under the final name."""

    def __init__(self, path: Path, error: OSError) -> None:
        super().__init__(error.errno, error.strerror, str(path))

    def __str__(self) -> str:
        full = self.errno in (errno.ENOSPC, errno.EDQUOT)
        return f"cannot write {self.filename}: {'the disk is full' if full else self.strerror}"


def write_with(path: Path, write: Callable[[Path], None], tmp_suffix: str = "") -> Path:
    """Write `path` atomically and durably through `write(tmp)`, which writes the temporary file
    `.<name>.<random>.tmp<tmp_suffix>` beside it (a writer that picks the format from the file
    name, such as ffmpeg, gets tmp_suffix=".mp4"). A missing folder is a ValueError naming it;
    an OSError while writing is a WriteError naming `path`.
    """
    path = Path(path)
    if not path.parent.is_dir():
        raise ValueError(f"output folder does not exist: {path.parent}")
    try:
        fd, name = tempfile.mkstemp(
            dir=path.parent, prefix=f".{path.name}.", suffix=f".tmp{tmp_suffix}"
        )
    except OSError as error:
        raise WriteError(path, error) from None
    tmp = Path(name)
    try:
        os.fchmod(fd, FILE_MODE)
        os.close(fd)
        write(tmp)
        with open(tmp, "rb") as handle:
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except OSError as error:
        tmp.unlink(missing_ok=True)
        raise WriteError(path, error) from None
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    fsync_dir(path.parent)
    return path


def write_bytes(path: Path, payload: bytes, point: str | None = None) -> Path:
    """Write `payload` to `path` atomically and durably.

    point: a name for `pause_at`: "<point>-partial" halfway through the temporary file,
        "<point>-written" once the file is durable under its final name.
    """

    def write(tmp: Path) -> None:
        with open(tmp, "wb") as handle:
            half = len(payload) // 2
            handle.write(payload[:half])
            if point:
                handle.flush()
                pause_at(f"{point}-partial")
            handle.write(payload[half:])

    write_with(path, write)
    if point:
        pause_at(f"{point}-written")
    return path


def json_bytes(data: Any) -> bytes:
    """JSON as written by `write_json` (sorted keys, indented)."""
    return json.dumps(data, indent=2, sort_keys=True).encode()


def write_json(path: Path, data: Any) -> Path:
    """Write JSON atomically (sorted keys, indented)."""
    return write_bytes(path, json_bytes(data))


def write_text(path: Path, text: str) -> Path:
    """Write `text` (UTF-8) atomically."""
    return write_bytes(path, text.encode())


def npz_bytes(compressed: bool = False, **arrays: ArrayLike) -> bytes:
    """The bytes of an .npz file holding `arrays` (zlib-compressed members if `compressed`)."""
    buffer = io.BytesIO()
    save: Callable[..., None] = np.savez_compressed if compressed else np.savez  # arrays by name
    save(buffer, **arrays)
    return buffer.getvalue()


def save_npz(path: Path, **arrays: ArrayLike) -> Path:
    """Save arrays to an uncompressed .npz atomically."""
    return write_bytes(path, npz_bytes(False, **arrays))  # uncompressed


class DamagedRecordError(ValueError):
    """A JSON record that is not JSON, or not of the shape its reader expects."""

    def __init__(self, path: Path, reason: str) -> None:
        super().__init__(f"{path} is damaged: {reason}")
        self.path, self.reason = Path(path), reason


def check_object(value: object) -> None:
    """A `read_json` check: the record is a JSON object."""
    if not isinstance(value, dict):
        raise ValueError(f"expected a JSON object, got {type(value).__name__}")


def read_json(path: Path, check: Callable[[object], None] | None = None) -> Any:
    """The JSON value in `path`, checked by `check(value)` (which raises ValueError saying what
    is wrong). Anything but JSON of the expected shape is a DamagedRecordError naming the file;
    a missing file is FileNotFoundError."""
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except UnicodeDecodeError as error:
        raise DamagedRecordError(
            path, f"not valid JSON (byte {error.start} is not UTF-8)"
        ) from None
    except json.JSONDecodeError as error:
        raise DamagedRecordError(path, f"not valid JSON ({error})") from None
    except RecursionError:
        raise DamagedRecordError(path, "not valid JSON (nested too deeply)") from None
    if check is not None:
        try:
            check(data)
        except ValueError as error:
            raise DamagedRecordError(path, str(error)) from None
    return data
