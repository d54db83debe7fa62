"""The colour key of the videos: what each colour and shape of a scene is, read from its model.

    arm                        the links' colour (a bar)
    magnetic                   the colour of the magnetic stick and objects (squares)
    hook-and-loop              the colour of the hook-and-loop stick and objects
    static                     the objects nothing moves
    animals (ovals)            each animal's colour (ovals)

The colours are the rendered model's (`macob.envs.render.player`), so a scene with other colours
gets its own key.
"""

from __future__ import annotations

import mujoco
import numpy as np
from matplotlib import font_manager
from PIL import Image, ImageDraw, ImageFont

from macob.envs import Environment
from macob.envs.render import player
from macob.scene import KIND_LABELS, KINDS, Scene

RGB = tuple[int, int, int]

KEY_FONT = 12  # pixels
LINE_HEIGHT = 22  # pixels of one line of the key (an even number: mp4 frames)
GAP = 12  # pixels between two entries
BACKGROUND = (236, 236, 232)  # light: the black static objects show


def _colour(model: mujoco.MjModel, body: str) -> RGB:
    """The RGB (0-255) of a body's first geom."""
    geom = int(model.body(body).geomadr[0])
    red, green, blue = (int(round(255 * v)) for v in model.geom_rgba[geom, :3])
    return red, green, blue


def key_entries(scene: Scene, model: mujoco.MjModel) -> list[tuple[str, str, list[RGB]]]:
    """(label, shape, colours) of each family of the scene: shape "bar", "square" or "oval";
    colours: one RGB per swatch."""
    arm = model.joint(scene.arm.joints[0]).bodyid[0]
    entries = [("arm", "bar", [_colour(model, model.body(arm).name)])]
    for kind in KINDS:
        objects = [o.name for o in scene.objects if o.kind == kind]
        if objects:
            entries.append((KIND_LABELS[kind], "square", [_colour(model, objects[0])]))
    if scene.statics:
        entries.append(("static", "square", [_colour(model, scene.statics[0].name)]))
    if scene.animals:
        entries.append(("animals (ovals)", "oval", [_colour(model, a.name) for a in scene.animals]))
    return entries


def key_band(scene: Scene, model: mujoco.MjModel, width: int) -> np.ndarray:
    """A light band (height, width, 3) uint8: one swatch and label per family, on as many lines
    of KEY_FONT-pixel text as the width needs; its height is LINE_HEIGHT per line, plus 2."""
    font = ImageFont.truetype(font_manager.findfont("DejaVu Sans"), KEY_FONT)
    size = KEY_FONT
    lines: list[list[tuple[float, str, str, list[RGB]]]] = [[]]
    x = 8.0
    for label, shape, colours in key_entries(scene, model):
        advance = len(colours) * (size + 3) + 4 + font.getlength(label) + GAP
        if x + advance - GAP > width - 4 and lines[-1]:
            lines.append([])
            x = 8.0
        lines[-1].append((x, label, shape, colours))
        x += advance
    height = LINE_HEIGHT * len(lines) + 2
    image = Image.new("RGB", (width, height), BACKGROUND)
    draw = ImageDraw.Draw(image)
    draw.line((0, 0, width, 0), fill=(170, 170, 170))  # the frame above may be white too
    for row, entries in enumerate(lines):
        top = 2 + row * LINE_HEIGHT + (LINE_HEIGHT - size) / 2
        for x, label, shape, colours in entries:
            for colour in colours:
                if shape == "oval":
                    draw.ellipse((x, top + size * 0.2, x + size, top + size * 0.8), fill=colour)
                elif shape == "bar":
                    draw.rectangle((x, top + size * 0.35, x + size, top + size * 0.65), fill=colour)
                else:
                    draw.rectangle(
                        (x, top + 1, x + size, top + size - 1), fill=colour, outline=(120, 120, 120)
                    )
                x += size + 3
            draw.text((x + 1, top - 1), label, fill=(25, 25, 25), font=font)
    return np.asarray(image)


def with_key(env: Environment, frames: np.ndarray) -> np.ndarray:
    """Frames (T, height, width, 3) uint8 of `env`'s scene with its colour key below:
    (T, height + the key's height, width, 3)."""
    key = key_band(env.scene, player(env).world.model, frames.shape[2])
    return np.concatenate([frames, np.broadcast_to(key, (len(frames), *key.shape))], axis=1)
