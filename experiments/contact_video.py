"""Render docs/results/contact/push_and_magnet.mp4: three movements of the contact world, one
after the other (the simulated state, 50 frames each, from the top camera):

  1. the hook-and-loop stick, held, pushes magnetic1 (no attachment: contact only);
  2. the magnetic stick, held, pulls magnetic1 to its end (the magnet's force law);
  3. the hook-and-loop stick touches hookloop1, which sticks to its end.

The movements are the first tool-using commands (`probe.tool_commands(0, 60, 0)`, found through
the reference env) with these outcomes.

    PYTHONPATH=$PWD python experiments/contact_video.py [--out docs/results/contact]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from macob import make_env
from macob.envs.probe import tool_commands
from macob.envs.render import write_video


def held(trajectory, stick: str) -> bool:
    """Whether the hand held the stick at some step (its handle at the hand)."""
    gap = trajectory.positions["hand"] - trajectory.handles[stick]
    return bool((np.linalg.norm(gap, axis=1) < 1e-3).any())


def pick(env, motor):
    """(push, magnet, hook-and-loop) commands: the first of each outcome."""
    found = {}
    for m in motor:
        tr = env.trajectory(m)
        p = tr.positions
        one, two = held(tr, "stick1"), held(tr, "stick2")
        moved = np.linalg.norm(p["magnetic1"][-1] - p["magnetic1"][0])
        if two and not one and 0.1 < moved and np.abs(p["magnetic1"][-1]).max() < 1.4:
            found.setdefault("push", m)
        if one and not two and moved > 0.02 and \
                np.linalg.norm(p["magnetic1"][-1] - p["stick1"][-1]) < 0.07:
            found.setdefault("magnet", m)
        if two and not one and env.rules.stuck[0]:
            found.setdefault("hookloop", m)
    return [found[k] for k in ("push", "magnet", "hookloop")]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="docs/results/contact")
    args = parser.parse_args()
    env = make_env("mujoco-contact", seed=0)
    _, motor = tool_commands(0, 60, 0)
    chosen = pick(env, motor)
    frames = np.concatenate([env.render_frames(m, size=(480, 480)) for m in chosen])
    path = write_video(frames, Path(args.out) / "push_and_magnet.mp4", fps=20)
    np.savetxt(Path(args.out) / "video_commands.csv", np.array(chosen), delimiter=",",
               fmt="%.6f", header="motor commands of the video: push, magnet, hook-and-loop")
    print(path)


if __name__ == "__main__":
    main()
