"""The colour key of the videos: what each colour and shape of a scene is, read from its model.

    arm                        the links' colour (a bar)
    magnetic: stick, objects   the colour of the magnetic objects (squares)
    hook-and-loop: ...         the colour of the hook-and-loop objects
    static objects             the objects nothing moves
    animals (ovals): cat, dog  each animal's colour (ovals)

The colours are the rendered model's (`macob.envs.render.player`), so a scene with other colours
gets its own key.
"""

from __future__ import annotations

import mujoco
import numpy as np
from matplotlib import font_manager
from PIL import Image, ImageDraw, ImageFont

from macob.envs.render import player
from macob.scene import KIND_LABELS, KINDS

KEY_HEIGHT = 30     # pixels of the key band
KEY_FONT = 14       # pixels
BACKGROUND = (236, 236, 232)   # light: the black static objects show


def _colour(model: mujoco.MjModel, body: str) -> tuple[int, int, int]:
    """The RGB (0-255) of a body's first geom."""
    geom = int(model.body(body).geomadr[0])
    return tuple(int(round(255 * v)) for v in model.geom_rgba[geom, :3])


def key_entries(scene, model: mujoco.MjModel) -> list[tuple[str, str, tuple]]:
    """(label, shape, colours) of each family of the scene: shape "bar", "square" or "oval";
    colours: one RGB per swatch."""
    arm = model.joint(scene.arm.joints[0]).bodyid[0]
    entries = [("arm", "bar", [_colour(model, model.body(arm).name)])]
    for kind in KINDS:
        objects = [o.name for o in scene.objects if o.kind == kind]
        if objects:
            entries.append((f"{KIND_LABELS[kind]}: stick, objects", "square",
                            [_colour(model, objects[0])]))
    if scene.statics:
        entries.append(("static objects", "square", [_colour(model, scene.statics[0].name)]))
    if scene.animals:
        names = ", ".join(a.name for a in scene.animals)
        entries.append((f"animals (ovals): {names}", "oval",
                        [_colour(model, a.name) for a in scene.animals]))
    return entries


def key_band(scene, model: mujoco.MjModel, width: int, height: int = KEY_HEIGHT) -> np.ndarray:
    """A light band (height, width, 3) uint8: one swatch and label per family, on one line,
    the text shrunk to fit the width."""
    entries = key_entries(scene, model)
    path = font_manager.findfont("DejaVu Sans")
    size = KEY_FONT

    def layout(font, swatch):
        return sum(len(c) * (swatch + 3) + 4 + font.getlength(label) + 16
                   for label, _, c in entries)

    font = ImageFont.truetype(path, size)
    while size > 7 and layout(font, size) > width - 12:
        size -= 1
        font = ImageFont.truetype(path, size)
    image = Image.new("RGB", (width, height), BACKGROUND)
    draw = ImageDraw.Draw(image)
    draw.line((0, 0, width, 0), fill=(170, 170, 170))   # the frame above may be white too
    x, top = 8.0, (height - size) / 2
    for label, shape, colours in entries:
        for colour in colours:
            box = (x, top + 1, x + size, top + size - 1)
            if shape == "oval":
                draw.ellipse((x, top + size * 0.2, x + size, top + size * 0.8), fill=colour)
            elif shape == "bar":
                draw.rectangle((x, top + size * 0.35, x + size, top + size * 0.65), fill=colour)
            else:
                draw.rectangle(box, fill=colour, outline=(120, 120, 120))
            x += size + 3
        draw.text((x + 1, top - 1), label, fill=(25, 25, 25), font=font)
        x += 4 + font.getlength(label) + 16
    return np.asarray(image)


def with_key(env, frames: np.ndarray) -> np.ndarray:
    """Frames (T, height, width, 3) uint8 of `env`'s scene with its colour key below:
    (T, height + KEY_HEIGHT, width, 3)."""
    key = key_band(env.scene, player(env).world.model, frames.shape[2])
    return np.concatenate([frames, np.broadcast_to(key, (len(frames), *key.shape))], axis=1)
