"""A trial's committed state (state.json) as a frozen `TrialState`.

    iterations    the committed iteration count
    chunks        the chunk files in order, "chunk_<a>_<b>.npz", contiguous from 0 to iterations
    rng           the explorer's and the environment's Generator states after the last chunk
                  (None before the first)
    checkpoints   per chunk {"sha256": hex, "rng": the states after it}; empty in stores older
                  than checksums

`to_json` writes the layout `records.check_state` reads; `from_json` takes what it accepts.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from macob.exploration.records import CHUNK_NAME


def chunk_range(name: str) -> tuple[int, int]:
    """The iterations [a, b) of chunk file `name` ("chunk_<a>_<b>.npz")."""
    match = CHUNK_NAME.fullmatch(name)
    if match is None:
        raise ValueError(f"{name!r} is not a chunk file name (chunk_<start>_<stop>.npz)")
    return int(match.group(1)), int(match.group(2))


@dataclass(frozen=True)
class TrialState:
    """What a trial directory has committed (see the module docstring)."""

    iterations: int = 0
    chunks: tuple[str, ...] = ()
    rng: dict[str, Any] | None = None
    checkpoints: dict[str, dict[str, Any]] = field(default_factory=dict)

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> TrialState:
        """The state of a state.json already checked by `records.check_state`."""
        return cls(
            iterations=data["iterations"],
            chunks=tuple(data["chunks"]),
            rng=data["rng"],
            checkpoints=dict(data.get("checkpoints", {})),
        )

    def to_json(self) -> dict[str, Any]:
        return {
            "iterations": self.iterations,
            "chunks": list(self.chunks),
            "rng": self.rng,
            "checkpoints": self.checkpoints,
        }

    def sha256(self, name: str) -> str | None:
        """The recorded checksum of chunk `name` (None in stores older than checksums)."""
        value = self.checkpoints.get(name, {}).get("sha256")
        return None if value is None else str(value)

    def rng_after(self, name: str) -> dict[str, Any] | None:
        """The Generator states recorded after chunk `name` (None when not kept)."""
        return self.checkpoints.get(name, {}).get("rng")

    def committed(self, name: str, sha256: str, rng: dict[str, Any] | None) -> TrialState:
        """This state with chunk `name` (its checksum, the Generator states after it) added."""
        return TrialState(
            iterations=chunk_range(name)[1],
            chunks=(*self.chunks, name),
            rng=rng,
            checkpoints={**self.checkpoints, name: {"sha256": sha256, "rng": rng}},
        )

    def kept(self, count: int) -> TrialState:
        """The state of this state's first `count` chunks (the Generator states after the last
        of them as recorded; iteration 0 when count is 0)."""
        kept = self.chunks[:count]
        return TrialState(
            iterations=chunk_range(kept[-1])[1] if kept else 0,
            chunks=kept,
            rng=self.rng_after(kept[-1]) if kept else None,
            checkpoints={name: self.checkpoints[name] for name in kept if name in self.checkpoints},
        )
