"""A trial directory on disk: configuration, checkpointed chunks of arrays, and the state.

    config.json          what defines the trial (architecture, environment, seed, ...) + versions
    chunk_<a>_<b>.npz    iterations [a, b), zlib-compressed (lossless): motor (n, motor_dim),
                         sensory (n, sensory_dim), module (n,) chosen module index, goal
                         (n, sensory_dim) (NaN outside the chooser's dims, all NaN for random
                         iterations), interest (n, n_modules)
    state.json           the committed iteration count, the chunk files in order, the RNG states
                         after the last chunk ("rng"), and per chunk its sha256 and the RNG states
                         after it ("checkpoints": {file: {"sha256": hex, "rng": {...}}})

A commit writes the chunk durably (fsync of the file and the folder), then the state that names
it, each atomically: the state only ever names complete chunks, and a chunk the state does not
name (or a `.tmp` file) is a leftover of an interrupted write, removed on the next run. Reading
verifies every chunk against its checksum; a damaged or missing chunk raises DamagedTrialError
naming it and the last intact checkpoint, from which `heal` lets the trial be recomputed. The
JSON records are checked on every read (macob.exploration.records): DamagedRecordError names one
that is not JSON or not of a trial's shape.
States written before checksums existed (uncompressed chunks, no "checkpoints") are read as they
are: the zip CRC of each member still catches damage, and healing such a trial recomputes it
from iteration 0, since the RNG states of its inner checkpoints were not kept.
"""

from __future__ import annotations

import errno
import hashlib
import io
import json
import shutil
import zipfile
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from macob.atomic import (
    DamagedRecordError,
    fsync_dir,
    json_bytes,
    npz_bytes,
    read_json,
    write_bytes,
)
from macob.exploration.records import CHUNK_NAME, check_config, check_rng, check_state
from macob.exploration.state import TrialState, chunk_range
from macob.layout import SensoryLayout, layout_of
from macob.scene import load_scene, resolve_scene

ARRAYS = ("motor", "sensory", "module", "goal", "interest")


class DamagedTrialError(ValueError):
    """A chunk named by the state is missing or does not match its checksum."""

    def __init__(self, file: Path, reason: str, intact: int) -> None:
        super().__init__(
            f"{file} is damaged ({reason}); the last intact checkpoint is at "
            f"iteration {intact}; run `macob explore` (or the sweep) with the same "
            "options again to recompute the rest"
        )
        self.file, self.reason, self.intact = Path(file), reason, intact


class NotATrialError(ValueError):
    """A directory that holds other files than a trial's."""


class StoreWriteError(RuntimeError):
    """A write to the trial directory failed (full disk, I/O error); the last checkpoint stands."""


def sha256(payload: bytes) -> str:
    return hashlib.sha256(payload).hexdigest()


def is_stray_tmp(path: Path) -> bool:
    """A temporary file left by an interrupted atomic write (".<name>.<random>.tmp")."""
    return path.name.startswith(".") and path.name.endswith(".tmp")


def _human(n: int) -> str:
    """A byte count in words: "512 B", "3.2 MB"."""
    size = float(n)
    for unit in ("B", "KB", "MB", "GB"):
        if size < 1024 or unit == "GB":
            return f"{size:.0f} {unit}" if unit == "B" else f"{size:.1f} {unit}"
        size /= 1024
    raise AssertionError


class TrialStore:
    """Reads and writes one trial directory."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)

    @property
    def config_path(self) -> Path:
        return self.path / "config.json"

    @property
    def state_path(self) -> Path:
        return self.path / "state.json"

    def exists(self) -> bool:
        return self.config_path.is_file()

    def config(self) -> dict:
        """config.json, checked (DamagedRecordError names it when it is not a trial's)."""
        return read_json(self.config_path, check_config)

    def state(self) -> TrialState:
        """state.json, checked (DamagedRecordError); the empty state when there is none."""
        if not self.state_path.is_file():
            return TrialState()
        return TrialState.from_json(read_json(self.state_path, check_state))

    def committed(self) -> int:
        """The committed iteration count; 0 without a config.json or when a record is damaged
        (`heal_records` restarts such a trial from iteration 0)."""
        try:
            return self.state().iterations if self.exists() and self.config() else 0
        except DamagedRecordError:
            return 0

    def _write(self, path: Path, payload: bytes, point: str, intact: int) -> None:
        """write_bytes, with a failure said in one line (StoreWriteError)."""
        try:
            write_bytes(path, payload, point)
        except OSError as error:
            free = _human(shutil.disk_usage(self.path).free)
            full = error.errno in (errno.ENOSPC, errno.EDQUOT)
            what = "the disk is full" if full else (error.strerror or type(error).__name__)
            fix = "free some space" if full else "fix that"
            raise StoreWriteError(
                f"cannot write {path}: {what} ({free} free); the last checkpoint, at iteration "
                f"{intact}, is intact; {fix} and run the same command again"
            ) from None

    def create(self, config: dict) -> None:
        self.path.mkdir(parents=True, exist_ok=True)
        self.write_config(config)

    def write_config(self, config: dict) -> None:
        self._write(self.config_path, json_bytes(config), "config", self.state().iterations)

    def restart(self, config: dict | None = None) -> None:
        """Forget every committed iteration (state.json removed) and write `config` if given:
        the trial starts again from iteration 0; its chunks, no longer named, are strays."""
        if self.state_path.exists():
            self.state_path.unlink()
            fsync_dir(self.path)
        if config is not None:
            self.write_config(config)

    def check_is_trial(self) -> None:
        """Refuse (NotATrialError) a directory that holds files but no trial record."""
        if (
            not (self.exists() or self.state_path.is_file())
            and self.path.is_dir()
            and any(not is_stray_tmp(p) for p in self.path.iterdir())
        ):
            raise NotATrialError(
                f"{self.path} exists and is not a trial directory; choose an empty or new directory"
            )

    def salvage(self) -> TrialState | None:
        """What a damaged state.json that still parses vouches for: the longest run of chunks
        from iteration 0 that its "checkpoints" name, each file matching its recorded sha256,
        with the RNG states after it. That state (checked), or None."""
        try:
            checkpoints = json.loads(self.state_path.read_text(encoding="utf-8"))["checkpoints"]
            names = sorted((chunk_range(n), n) for n in checkpoints if CHUNK_NAME.fullmatch(n))
        except (ValueError, KeyError, TypeError, RecursionError):
            return None
        state, end = None, 0
        for (start, stop), name in names:
            entry = checkpoints[name]
            try:
                check_rng(entry["rng"])
                payload = (self.path / name).read_bytes()
            except (ValueError, KeyError, TypeError, OSError):
                break
            if start != end or entry.get("sha256") != sha256(payload):
                break
            state = (state or TrialState()).committed(name, entry["sha256"], entry["rng"])
            end = stop
        return state

    def heal_records(self, config: dict) -> str | None:
        """Heal a damaged state.json, or a damaged or missing config.json beside a state. A
        state whose checkpoints still vouch for some chunks (`salvage`) is rebuilt from them;
        else, and for a config (nothing else says which chunks are the trial's), the record is
        rewritten (the config as `config`) and the trial restarts from iteration 0, its chunks
        left as strays. Returns the line that says so, or None. Only the lock holder may call
        this."""
        said = []
        try:
            self.state()
        except DamagedRecordError as damage:
            salvaged = self.salvage()
            if salvaged is None:
                self.restart()
            else:
                self._write(
                    self.state_path, json_bytes(salvaged.to_json()), "state", salvaged.iterations
                )
            start = 0 if salvaged is None else salvaged.iterations
            rebuilt = "" if salvaged is None else "rebuilt from the checkpoints it lists; "
            said.append(f"{damage}; {rebuilt}recomputing the trial from iteration {start}")
        try:
            if self.exists():
                self.config()
            elif self.state_path.is_file():
                raise DamagedRecordError(self.config_path, "missing beside a state.json")
        except DamagedRecordError as damage:
            self.restart(config)
            said.append(
                f"{damage}; rewritten from the options given, recomputing the trial "
                "from iteration 0"
            )
        return "; ".join(said) or None

    def write_chunk(
        self, arrays: dict[str, np.ndarray], state: TrialState, rng: dict | None
    ) -> TrialState:
        """Commit the iterations [state.iterations, + n) of `arrays` (n rows): the chunk,
        durably, then the state naming it, with `rng` the Generator states after the chunk.
        Returns the new state."""
        start, n = state.iterations, len(arrays["motor"])
        name = f"chunk_{start:08d}_{start + n:08d}.npz"
        payload = npz_bytes(compressed=True, **arrays)
        self._write(self.path / name, payload, "chunk", start)
        state = state.committed(name, sha256(payload), rng)
        self._write(self.state_path, json_bytes(state.to_json()), "state", start)
        return state

    def _chunk_bytes(self, state: TrialState, index: int) -> bytes:
        """The bytes of the index-th chunk of `state`, checked against its recorded checksum."""
        name = state.chunks[index]
        intact = chunk_range(name)[0]
        try:
            payload = (self.path / name).read_bytes()
        except FileNotFoundError:
            raise DamagedTrialError(self.path / name, "missing", intact) from None
        except OSError as error:
            raise DamagedTrialError(
                self.path / name, error.strerror or type(error).__name__, intact
            ) from None
        recorded = state.sha256(name)
        if recorded is not None and sha256(payload) != recorded:
            raise DamagedTrialError(self.path / name, "checksum mismatch", intact)
        return payload

    def _chunk_arrays(self, state: TrialState, index: int, keys: tuple[str, ...]) -> dict:
        """Arrays `keys` of the index-th chunk, verified (checksum, zip CRC, length)."""
        name = state.chunks[index]
        a, b = chunk_range(name)
        payload = self._chunk_bytes(state, index)
        try:
            with np.load(io.BytesIO(payload), allow_pickle=False) as chunk:
                arrays = {key: chunk[key] for key in keys}
        except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile) as error:
            reason = str(error).splitlines()[0] if str(error) else type(error).__name__
            raise DamagedTrialError(self.path / name, f"unreadable: {reason}", a) from None
        if any(len(v) != b - a for v in arrays.values()):
            raise DamagedTrialError(self.path / name, f"not {b - a} rows", a)
        return arrays

    def load(self, keys: tuple[str, ...] = ARRAYS) -> dict[str, np.ndarray]:
        """The committed arrays `keys`, verified and concatenated over the chunks ({} if none).

        Each chunk is decoded into its rows of the result, allocated once: the peak memory is
        the result and one chunk (a 100,000-iteration trial's arrays are about 170 MB)."""
        state = self.state()
        names = state.chunks
        if not names:
            return {}
        rows = sum(b - a for a, b in map(chunk_range, names))
        result, start = {}, 0
        for i, name in enumerate(names):
            a, b = chunk_range(name)
            part = self._chunk_arrays(state, i, keys)
            for key, values in part.items():
                if key not in result:
                    result[key] = np.empty((rows,) + values.shape[1:], values.dtype)
                elif (values.dtype, values.shape[1:]) != (result[key].dtype, result[key].shape[1:]):
                    raise DamagedTrialError(
                        self.path / name,
                        f"{key} is {values.dtype} {values.shape}, unlike the chunks before it",
                        a,
                    )
                result[key][start : start + b - a] = values
            start += b - a
        return result

    def verify(self) -> None:
        """Raise DamagedTrialError if a committed chunk is missing or damaged (checksums only;
        chunks without a recorded checksum are decoded, so their zip CRCs are checked)."""
        state = self.state()
        for i, name in enumerate(state.chunks):
            if state.sha256(name) is None:
                self._chunk_arrays(state, i, ARRAYS)
            else:
                self._chunk_bytes(state, i)

    def heal(self, damage: DamagedTrialError) -> TrialState:
        """Drop the damaged chunk and every chunk after it; commit the last intact checkpoint
        whose RNG states are known (iteration 0 if none) and return that state."""
        state = self.state()
        keep = state.chunks.index(damage.file.name)
        while keep and state.rng_after(state.chunks[keep - 1]) is None:
            keep -= 1
        healed = state.kept(keep)
        self._write(self.state_path, json_bytes(healed.to_json()), "state", healed.iterations)
        self.remove_strays()
        return healed

    def remove_strays(self) -> None:
        """Delete chunk files the committed state does not name and `.tmp` files (both left by
        interrupted writes). Only the lock holder may call this."""
        named = set(self.state().chunks)
        strays = [p for p in self.path.glob("chunk_*.npz") if p.name not in named]
        strays += [p for p in self.path.iterdir() if is_stray_tmp(p)]
        for path in strays:
            path.unlink(missing_ok=True)
        if strays:
            fsync_dir(self.path)


@dataclass
class Trial:
    """A trial read from disk: the database of (m, s), module choices, goals and interests."""

    path: Path
    config: dict
    motor: np.ndarray
    sensory: np.ndarray
    module_index: np.ndarray
    goals: np.ndarray
    interests: np.ndarray

    @property
    def module_names(self) -> list[str]:
        return list(self.config["modules"])

    @cached_property
    def modules(self) -> np.ndarray:
        """Name of the module chosen at every iteration, (n,)."""
        return np.array(self.module_names)[self.module_index]

    @property
    def iterations(self) -> int:
        return len(self.motor)

    @property
    def finished(self) -> bool:
        return self.iterations >= self.config["iterations"]

    @cached_property
    def layout(self) -> SensoryLayout:
        return layout_of(load_scene(resolve_scene(self.config["env"], self.path)))


def trial_of(path: str | Path, config: dict, arrays: dict[str, np.ndarray]) -> Trial:
    """A Trial from its configuration and arrays (`TrialStore.load`; {} for no iterations)."""
    if not arrays:
        n_modules = len(config["modules"])
        motor_dim, sensory_dim = config["motor_dim"], config["sensory_dim"]
        arrays = {
            "motor": np.empty((0, motor_dim)),
            "sensory": np.empty((0, sensory_dim)),
            "module": np.empty(0, dtype=np.int16),
            "goal": np.empty((0, sensory_dim)),
            "interest": np.empty((0, n_modules)),
        }
    return Trial(
        path=Path(path),
        config=config,
        motor=arrays["motor"],
        sensory=arrays["sensory"],
        module_index=arrays["module"],
        goals=arrays["goal"],
        interests=arrays["interest"],
    )


def load_trial(path: str | Path) -> Trial:
    """Load a trial directory written by `macob.explore` (finished or not), verifying every
    chunk (DamagedTrialError names a damaged one)."""
    store = TrialStore(path)
    if not store.exists():
        raise FileNotFoundError(f"{path} is not a trial directory (no config.json)")
    return trial_of(path, store.config(), store.load())
