"""Render docs/results/contact/push_and_magnet.mp4: three movements of the contact world, one
after the other (the simulated state, 50 frames each, from the top camera, 640 x 480 under a
two-line caption band; each movement's first frame held 0.6 s, its last 1.2 s):

  1. the hook-and-loop stick, held, pushes magnetic1 (no attachment: contact only);
  2. the magnetic stick, held, pulls magnetic1 to its end (the magnet's force law);
  3. the hook-and-loop stick touches hookloop1, which sticks to its end.

The movements are the first tool-using commands (`probe.tool_commands(0, 60, 0)`, found through
the reference env) with these outcomes; their commands go to video_commands.csv.

    PYTHONPATH=$PWD python experiments/contact_video.py [--out docs/results/contact]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from macob import make_env
from macob.envs.probe import tool_commands
from macob.envs.render import write_video
from macob.report.montage import CAPTION_HEIGHT, caption_band

SIZE = (640, 480)   # (width, height) of the scene's part of a frame
FPS = 20
LEAD, HOLD = 0.6, 1.2   # seconds the first and the last frame of a movement are held
CAPTIONS = {
    "push": ("1/3 push: the held hook-and-loop stick (green) hits magnetic1 (blue)",
             "nothing attaches: magnetic1 slides away and stops (contact and friction only)"),
    "magnet": ("2/3 magnet: the held magnetic stick (blue) comes near magnetic1",
               "the magnet's force pulls magnetic1 (4 cm) onto the stick's end and holds it there"),
    "hookloop": ("3/3 hook-and-loop: the held hook-and-loop stick touches hookloop1 (green)",
                 "hookloop1 sticks to the stick's end where it touched and is carried away"),
}


def held(trajectory, stick: str) -> bool:
    """Whether the hand held the stick at some step (its handle at the hand)."""
    gap = trajectory.positions["hand"] - trajectory.handles[stick]
    return bool((np.linalg.norm(gap, axis=1) < 1e-3).any())


def still(positions, item: str) -> bool:
    """Whether an item stayed where it was through the movement."""
    return bool((positions[item] == positions[item][0]).all())


def pick(env, motor) -> dict[str, np.ndarray]:
    """{"push", "magnet", "hookloop": command (motor_dim,)}: the first of each outcome."""
    found = {}
    for m in motor:
        tr = env.trajectory(m)
        p = tr.positions
        one, two = held(tr, "stick1"), held(tr, "stick2")
        moved = np.linalg.norm(p["magnetic1"][-1] - p["magnetic1"][0])
        if two and not one and 0.1 < moved and np.abs(p["magnetic1"][-1]).max() < 1.4:
            found.setdefault("push", m)
        if one and not two and moved > 0.02 and still(p, "hookloop1") and \
                np.linalg.norm(p["magnetic1"][-1] - p["stick1"][-1]) < 0.07:
            found.setdefault("magnet", m)
        if two and not one and env.simulation.rules.stuck[0]:
            found.setdefault("hookloop", m)
    missing = set(CAPTIONS) - set(found)
    if missing:
        raise ValueError(f"no movement with outcome {sorted(missing)} among {len(motor)}")
    return {k: found[k] for k in CAPTIONS}


def captioned(env, m: np.ndarray, lines) -> np.ndarray:
    """(n, CAPTION_HEIGHT + height, width, 3) uint8: one movement's frames, held at both ends,
    under its caption."""
    frames = env.render_frames(m, size=SIZE)
    frames = np.concatenate([np.repeat(frames[:1], round(LEAD * FPS), axis=0), frames,
                             np.repeat(frames[-1:], round(HOLD * FPS), axis=0)])
    band = np.broadcast_to(caption_band(lines, SIZE[0]), (len(frames), CAPTION_HEIGHT, SIZE[0], 3))
    return np.concatenate([band, frames], axis=1)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="docs/results/contact")
    args = parser.parse_args()
    env = make_env("mujoco-contact", seed=0)
    _, motor = tool_commands(0, 60, 0)
    chosen = pick(env, motor)
    frames = np.concatenate([captioned(env, m, CAPTIONS[k]) for k, m in chosen.items()])
    path = write_video(frames, Path(args.out) / "push_and_magnet.mp4", fps=FPS)
    np.savetxt(Path(args.out) / "video_commands.csv", np.array(list(chosen.values())),
               delimiter=",", fmt="%.6f",
               header="motor commands of the video: push, magnet, hook-and-loop")
    print(path)


if __name__ == "__main__":
    main()
