"""The shapes of a trial's JSON records, checked on every read (`atomic.read_json(path, check)`).

    config.json   what defines the trial: arch, env {env, noise, dmp, ...}, iterations, seed,
                  interest_form, sigma_ratio, modules, motor_dim, sensory_dim, checkpoint_every
    state.json    iterations, chunks (contiguous "chunk_<a>_<b>.npz" names from 0 to iterations),
                  rng (the Generators' states; null before the first chunk), checkpoints
                  ({chunk: {"sha256": hex, "rng": ...}}; absent in stores older than checksums)

Each check raises ValueError naming the first key that is missing or wrong, with what was
expected; read_json turns it into a DamagedRecordError naming the file.
"""

from __future__ import annotations

import re
from typing import Any

CHUNK_NAME = re.compile(r"chunk_(\d{8,})_(\d{8,})\.npz")
SHA256 = re.compile(r"[0-9a-f]{64}")
CONFIG_INTS = {"iterations": 1, "seed": 0, "motor_dim": 1, "sensory_dim": 1}
# Keys added to config.json over time: checked when present (older trials lack them).
OPTIONAL_INTS = {"checkpoint_every": 1}


def _show(value: object) -> str:
    text = repr(value)
    return text if len(text) <= 40 else f"{text[:37]}..."


def _table(value: object, where: str) -> dict:
    if not isinstance(value, dict):
        raise ValueError(f"{where} must be a JSON object, got {_show(value)}")
    return value


def _get(table: dict, key: str, where: str = "") -> Any:
    if key not in table:
        raise ValueError(f"{where}{key!r} is missing")
    return table[key]


def _integer(table: dict, key: str, low: int, where: str = "") -> int:
    value = _get(table, key, where)
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        raise ValueError(f"{where}{key!r} must be an integer >= {low}, got {_show(value)}")
    return value


def _number(table: dict, key: str, where: str = "") -> float:
    value = _get(table, key, where)
    if isinstance(value, bool) or not isinstance(value, int | float) or not value >= 0:
        raise ValueError(f"{where}{key!r} must be a number >= 0, got {_show(value)}")
    return value


def _string(table: dict, key: str, where: str = "") -> str:
    value = _get(table, key, where)
    if not isinstance(value, str):
        raise ValueError(f"{where}{key!r} must be a string, got {_show(value)}")
    return value


def check_config(config: object) -> None:
    """config.json: the keys `macob.exploration.trial.trial_record` writes, of their types (those
    that older trials lack, interest_form, sigma_ratio and checkpoint_every, when present)."""
    config = _table(config, "the trial configuration")
    _string(config, "arch")
    if "interest_form" in config:
        _string(config, "interest_form")
    if "sigma_ratio" in config:
        _number(config, "sigma_ratio")
    if "regression" in config:
        _string(config, "regression")
    for key, low in CONFIG_INTS.items():
        _integer(config, key, low)
    for key, low in OPTIONAL_INTS.items():
        if key in config:
            _integer(config, key, low)
    env = _table(_get(config, "env"), "'env'")
    _string(env, "env", "env ")
    _string(env, "dmp", "env ")
    _number(env, "noise", "env ")
    modules = _get(config, "modules")
    if not (isinstance(modules, list) and modules and all(isinstance(m, str) for m in modules)):
        raise ValueError(f"'modules' must be a non-empty list of names, got {_show(modules)}")


def check_rng(rng: object, where: str = "'rng'") -> None:
    """The states of the explorer's and the environment's Generators."""
    rng = _table(rng, where)
    for name in ("explorer", "env"):
        generator = _table(_get(rng, name, f"{where} "), f"{where} {name!r}")
        _string(generator, "bit_generator", f"{where} {name} ")
        _table(_get(generator, "state", f"{where} {name} "), f"{where} {name} 'state'")


def check_state(state: object) -> None:
    """state.json: a count, contiguous chunk names inside the directory, RNG states, checksums."""
    state = _table(state, "the trial state")
    iterations = _integer(state, "iterations", 0)
    chunks = _get(state, "chunks")
    if not isinstance(chunks, list):
        raise ValueError(f"'chunks' must be a list of chunk file names, got {_show(chunks)}")
    end = 0
    for name in chunks:
        match = CHUNK_NAME.fullmatch(name) if isinstance(name, str) else None
        if match is None:
            raise ValueError(
                f"'chunks' holds {_show(name)}, not a chunk file name (chunk_<start>_<stop>.npz)"
            )
        start, stop = map(int, match.groups())
        if start != end or stop <= start:
            raise ValueError(
                f"'chunks': {name} does not continue the chunks before it "
                f"(iterations [{start}, {stop}) after {end})"
            )
        end = stop
    if end != iterations:
        raise ValueError(f"'iterations' is {iterations} but the chunks end at iteration {end}")
    if _get(state, "rng") is not None:  # null: not resumable, still readable
        check_rng(state["rng"], "'rng'")
    checkpoints = _table(state.get("checkpoints", {}), "'checkpoints'")
    for name, checkpoint in checkpoints.items():
        where = f"'checkpoints' {name}"
        checkpoint = _table(checkpoint, where)
        digest = checkpoint.get("sha256")
        if digest is not None and not (isinstance(digest, str) and SHA256.fullmatch(digest)):
            raise ValueError(f"{where} 'sha256' must be 64 hex digits, got {_show(digest)}")
        if checkpoint.get("rng") is not None:
            check_rng(checkpoint["rng"], f"{where} 'rng'")
