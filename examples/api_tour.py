"""A tour of the Python API: an environment, one movement, a short trial, its exploration.

python examples/api_tour.py [OUT_DIR]        (default: a temporary directory)
"""

import sys
import tempfile
from pathlib import Path

import numpy as np

import macob


def main(out: Path):
    env = macob.make_env("reference")  # the paper's kinematic world
    m = np.random.default_rng(0).uniform(-1, 1, env.motor_dim)  # a motor command, (12,)
    s = env.execute(m)  # its outcome, (93,)
    print(
        f"motor {env.motor_dim}-D -> sensory {s.shape[0]}-D, "
        f"{len(env.layout.names)} sensory spaces: {', '.join(env.layout.names)}"
    )
    hand = env.layout.project(s, "hand")  # x, y at 3 sample steps, then 3 gripper
    print(f"hand (x, y) at the 3 sample steps: {hand[:6].reshape(3, 2).round(3).tolist()}")

    trial = macob.explore(
        arch="M-NN-AMB", env="reference", iterations=1500, seed=0, out=out / "amb-0"
    )
    again = macob.load_trial(out / "amb-0")  # what is on disk, bit for bit
    assert np.array_equal(trial.sensory, again.sensory)
    for space in ("magnetic1", "hookloop1"):
        cells = macob.exploration_cells(again.layout.project(again.sensory, space))
        print(f"{space}: {cells} cells reached in {again.iterations} iterations")
    shares = np.bincount(again.module_index, minlength=len(again.module_names)) / again.iterations
    top = np.argsort(-shares)[:3]
    print(
        "most chosen modules: " + ", ".join(f"{again.module_names[i]} {shares[i]:.0%}" for i in top)
    )


if __name__ == "__main__":
    with tempfile.TemporaryDirectory() as tmp:
        main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(tmp))
