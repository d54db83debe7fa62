"""Atomic file writes: a temporary file in the same folder, then `os.replace`.

A crash or Ctrl-C never leaves a half-written file under the final name.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path

import numpy as np


def _replace_with(path: Path, write) -> Path:
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as handle:
            write(handle)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def write_json(path: Path, data) -> Path:
    """Write JSON atomically (sorted keys, indented)."""
    payload = json.dumps(data, indent=2, sort_keys=True).encode()
    return _replace_with(path, lambda handle: handle.write(payload))


def write_text(path: Path, text: str) -> Path:
    return _replace_with(path, lambda handle: handle.write(text.encode()))


def save_npz(path: Path, **arrays) -> Path:
    """Save arrays to an uncompressed .npz atomically."""
    return _replace_with(path, lambda handle: np.savez(handle, **arrays))


def read_json(path: Path):
    return json.loads(Path(path).read_text())
