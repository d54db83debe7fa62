"""The report's tool-use video: a captioned montage of a trial's first tool and object discoveries.

`discoveries(env, motor, sensory)` finds, among a trial's stored movements, the first one that
moved each tool and each object (the sticks and objects of the scene; the animals walk by
themselves), re-executes it in `env` (the trial's environment without noise) and keeps it if it
still moves that item there. `write_montage(env, segments, path)` renders every movement (50
frames), holds its first and last frames a moment, draws its caption in a band above the frame
and the colour key (macob.report.key) below it, and writes one video.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib import font_manager
from PIL import Image, ImageDraw, ImageFont

from macob.envs import Environment
from macob.envs.probe import moved, tool_items
from macob.envs.render import reach_rows, write_video
from macob.report.key import with_key
from macob.scene import Scene

MAX_SEGMENTS = 6
CAPTION_HEIGHT = 56  # pixels of the caption band above each frame
FONT_SIZE = 17  # pixels


@dataclass(frozen=True)
class Segment:
    """One movement of the montage.

    iteration: its index in the trial (0-based); motor: (motor_dim,) its command; first: the
    items it was the first to move; moved: every tool and object it moves when re-executed.
    """

    iteration: int
    motor: np.ndarray
    first: tuple[str, ...]
    moved: tuple[str, ...]


@dataclass(frozen=True)
class Written:
    """A written montage: its path, its segments and each one's first frame and frame count."""

    path: Path
    segments: tuple[Segment, ...]
    starts: tuple[int, ...]
    lengths: tuple[int, ...]
    captions: tuple[tuple[str, str], ...]


def discoveries(
    env: Environment,
    motor: np.ndarray,
    sensory: np.ndarray,
    limit: int = MAX_SEGMENTS,
    candidates: int = 20,
) -> list[Segment]:
    """The first movements of a trial that moved each tool and object, in iteration order.

    motor: (n, motor_dim), sensory: (n, sensory_dim) a trial's stored arrays. For each item the
    first of its `candidates` earliest movements that still moves it when re-executed in `env`
    is kept; items first moved by the same movement share one segment; at most `limit`.
    """
    items = tool_items(env)
    stored = moved(env, sensory, items)  # (n, items)
    chosen: dict[int, list[str]] = {}
    replayed: dict[int, tuple[str, ...]] = {}
    for j, name in enumerate(items):
        for t in np.flatnonzero(stored[:, j])[:candidates]:
            t = int(t)
            if t not in replayed:
                again = moved(env, env.execute(motor[t]), items)[0]
                replayed[t] = tuple(n for n, hit in zip(items, again, strict=True) if hit)
            if name in replayed[t]:
                chosen.setdefault(t, []).append(name)
                break
    return [
        Segment(t, np.asarray(motor[t], dtype=float), tuple(chosen[t]), replayed[t])
        for t in sorted(chosen)[:limit]
    ]


def caption(scene: Scene, segment: Segment, title: str) -> tuple[str, str]:
    """The two caption lines of a segment: where it comes from, and what moved."""

    def names(items: Iterable[str]) -> str:
        return ", ".join(scene.label(n) for n in items)

    also = [n for n in segment.moved if n not in segment.first]
    return (
        f"{title}, iteration {segment.iteration + 1}",
        f"first to move: {names(segment.first)}"
        + (f" (also moved: {names(also)})" if also else ""),
    )


def caption_band(lines: Sequence[str], width: int, height: int = CAPTION_HEIGHT) -> np.ndarray:
    """A dark band (height, width, 3) uint8 with two lines of white text, shrunk to fit."""
    path = font_manager.findfont("DejaVu Sans")
    size = FONT_SIZE
    font = ImageFont.truetype(path, size)
    while size > 8 and max(font.getlength(line) for line in lines) > width - 20:
        size -= 1
        font = ImageFont.truetype(path, size)
    image = Image.new("RGB", (width, height), (30, 30, 36))
    draw = ImageDraw.Draw(image)
    for i, line in enumerate(lines):
        draw.text((10, 6 + i * (FONT_SIZE + 8)), line, fill=(245, 245, 245), font=font)
    return np.asarray(image)


def write_montage(
    env: Environment,
    segments: list[Segment],
    path: str | Path,
    title: str,
    size: tuple[int, int] = (640, 480),
    fps: float = 25,
    lead: float = 0.6,
    hold: float = 1.2,
) -> Written:
    """Render the segments one after the other into one captioned video (.mp4 or .gif).

    size: (width, height) of the scene's part of a frame (the caption band is added above, the
    colour key below; a 2-D scene's frame is cropped below the hand's reach, `reach_rows`);
    each movement's first frame is shown for `lead` seconds and its last for `hold` seconds.
    """
    if not segments:
        raise ValueError("a montage needs at least one segment, got none")
    if not hasattr(env, "render_frames"):
        raise ValueError(f"a montage needs an environment that renders, got {type(env).__name__}")
    width, height = (int(v) for v in size)
    rows = reach_rows(env, (width, height))
    parts: list[np.ndarray] = []
    starts: list[int] = []
    lengths: list[int] = []
    captions: list[tuple[str, str]] = []
    for segment in segments:
        frames = env.render_frames(segment.motor, size=(width, height))[:, :rows]
        frames = np.concatenate(
            [
                np.repeat(frames[:1], round(lead * fps), axis=0),
                frames,
                np.repeat(frames[-1:], round(hold * fps), axis=0),
            ]
        )
        lines = caption(env.scene, segment, title)
        band = np.broadcast_to(caption_band(lines, width), (len(frames), CAPTION_HEIGHT, width, 3))
        starts.append(sum(lengths))
        lengths.append(len(frames))
        captions.append(lines)
        parts.append(np.concatenate([band, with_key(env, frames)], axis=1))
    written = write_video(np.concatenate(parts), path, fps=fps)
    return Written(written, tuple(segments), tuple(starts), tuple(lengths), tuple(captions))
