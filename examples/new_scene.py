"""A new scene (docs/scenes.md): the 2-D scene with a fourth magnetic object, explored.

    python examples/new_scene.py [OUT_DIR]       (default: a temporary directory)

The same scene in a study: examples/scene_study.toml (`scene = "scenes/tool_arm_2d_extra.xml"`);
on the command line: `macob explore --scene examples/scenes/tool_arm_2d_extra.xml ...`.
"""

import sys
import tempfile
from pathlib import Path

import numpy as np

import macob
from macob.envs.probe import moved

SCENE = Path(__file__).resolve().parent / "scenes" / "tool_arm_2d_extra.xml"


def main(out: Path):
    scene = macob.load_scene(SCENE)
    added = next(item for item in scene.objects if item.name == "magnetic4")
    print(
        f"{SCENE.name}: {len(scene.order)} items; magnetic4 at {added.position} "
        f"(tolerance {added.tolerance})"
    )
    for name in ("reference", "mujoco"):
        env = macob.make_env(name, scene=str(SCENE))
        print(f"{name}: sensory {env.sensory_dim}-D, modules {len(env.layout.names)}")
    env = macob.make_env("reference", scene=str(SCENE), seed=0)
    babbled = env.execute_many(np.random.default_rng(0).uniform(-1, 1, (20000, env.motor_dim)))
    print(
        f"random motor babbling: {moved(env, babbled, ['magnetic4']).sum()} of 20000 "
        "movements move magnetic4 (through the magnetic stick)"
    )
    trial = macob.explore(arch="M-NN-AMB", env=env, iterations=1500, seed=0, out=out / "t")
    cells = macob.exploration_cells(trial.layout.project(trial.sensory, "magnetic4"))
    print(
        f"M-NN-AMB, {trial.iterations} iterations: {trial.config['sensory_dim']}-D outcomes, "
        f"magnetic4 in {cells} cell(s) of its space"
    )


if __name__ == "__main__":
    with tempfile.TemporaryDirectory() as tmp:
        main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path(tmp))
