"""A video of what a trial discovered: its first movements that moved each tool and object,
replayed and captioned, with the colour key (the report's tool_use.mp4 for one trial).

    python examples/trial_video.py [OUT_DIR]     (default: a temporary directory)
"""

import sys
import tempfile
from pathlib import Path

import macob
from macob.report import montage


def main(out: Path):
    trial = macob.explore(arch="M-NN-AMB", iterations=1500, seed=0, out=out / "trial")
    env = macob.make_env("reference")  # the trial's world, without noise; renders headless
    segments = montage.discoveries(env, trial.motor, trial.sensory, limit=3)
    for segment in segments:
        print(f"iteration {segment.iteration + 1}: first to move {', '.join(segment.first)}")
    written = montage.write_montage(
        env,
        segments,
        out / "discoveries.mp4",
        "M-NN-AMB (no noise), seed 0",
        size=(320, 240),
        fps=20,
    )
    print(f"wrote {written.path.name}: {sum(written.lengths)} frames")


if __name__ == "__main__":
    with tempfile.TemporaryDirectory() as tmp:
        main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(tmp))
