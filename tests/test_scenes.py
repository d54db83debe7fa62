"""A new scene as an input: docs/scenes.md's example through the CLI (explore, evaluate, sweep,
report), its record in config.json (relative path + SHA-256), moved studies, refused inputs."""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import imageio.v2 as imageio
import numpy as np
import pytest

from macob.conditions import ConditionsError, parse_study
from macob.envs import make_env, render
from macob.exploration.store import load_trial
from macob.scene import scene_sha256

ROOT = Path(__file__).resolve().parent.parent
EXAMPLES = ROOT / "examples"
SCENE = EXAMPLES / "scenes" / "tool_arm_2d_extra.xml"


def macob(*args, cwd=None):
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    return subprocess.run(
        [sys.executable, "-m", "macob", *map(str, args)],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=600,
    )


def test_the_example_scene_has_one_more_object_than_the_2d_scene():
    base, extra = make_env("reference"), make_env("reference", scene=str(SCENE))
    assert extra.sensory_dim == base.sensory_dim + 6
    assert [n for n in extra.layout.names if n not in base.layout.names] == ["magnetic4"]
    physics = make_env("mujoco", scene=str(SCENE))
    assert physics.layout.names == extra.layout.names


def test_the_example_study_runs_from_the_cli_through_sweep_and_report(tmp_path):
    study = tmp_path / "study"
    shutil.copytree(EXAMPLES / "scenes", study / "scenes")
    shutil.copy(EXAMPLES / "scene_study.toml", study)
    out = study / "runs"
    ran = macob(
        "sweep", "scene_study.toml", "--out", "runs", "--workers", "2", "--quiet", cwd=study
    )
    assert ran.returncode == 0, ran.stderr
    assert "4 of 4 trials finished" in ran.stdout
    config = json.loads((out / "M-NN-AMB/noise-0/trial-000/config.json").read_text())
    assert config["env"]["scene"] == "../../../../scenes/tool_arm_2d_extra.xml"
    assert config["env"]["scene_sha256"] == scene_sha256(SCENE)
    assert config["sensory_dim"] == 99 and "magnetic4" in config["modules"]
    report = macob("report", "runs", cwd=study)
    assert report.returncode == 0, report.stderr
    assert (out / "report.md").is_file() and (out / "tool_use.mp4").stat().st_size > 0
    assert "M-NN-AMB" in (out / "table1.csv").read_text()

    # the study moved to another place with its scene: its trials are recognised as done
    moved = tmp_path / "elsewhere" / "study"
    moved.parent.mkdir()
    study.rename(moved)
    again = macob("sweep", "scene_study.toml", "--out", "runs", "--quiet", cwd=moved)
    assert again.returncode == 0, again.stderr
    assert "(4 already done, 0 run now" in again.stdout
    assert macob("report", "runs", "--no-video", cwd=moved).returncode == 0


def test_a_moved_trial_is_relinked_to_its_scene_by_hash_and_a_changed_file_refused(tmp_path):
    scene = tmp_path / "scene.xml"
    shutil.copy(SCENE, scene)
    trial = tmp_path / "a" / "trial"
    ran = macob(
        "explore",
        "--arch",
        "M-NN-AMB",
        "--scene",
        scene,
        "--iterations",
        120,
        "--out",
        trial,
        "--quiet",
    )
    assert ran.returncode == 0, ran.stderr
    assert json.loads((trial / "config.json").read_text())["env"]["scene"] == "../../scene.xml"
    before = load_trial(trial)

    moved = tmp_path / "b" / "c" / "trial"
    moved.parent.mkdir(parents=True)
    trial.rename(moved)
    lost = macob("evaluate", moved, "--goals", 5, "--quiet")
    assert lost.returncode == 2 and lost.stderr.count("\n") == 1
    assert "--scene" in lost.stderr

    changed = tmp_path / "changed.xml"
    changed.write_text(scene.read_text().replace('pos="0 1.35 0"', 'pos="0 1.3 0"'))
    config = (moved / "config.json").read_bytes()
    refused = macob("evaluate", moved, "--goals", 5, "--quiet", "--scene", changed)
    assert refused.returncode == 2 and "SHA-256 differs" in refused.stderr
    assert (moved / "config.json").read_bytes() == config  # nothing changed

    relinked = macob("evaluate", moved, "--goals", 5, "--quiet", "--scene", scene)
    assert relinked.returncode == 0, relinked.stderr
    assert json.loads((moved / "config.json").read_text())["env"]["scene"] == "../../../scene.xml"
    resumed = macob(
        "explore",
        "--arch",
        "M-NN-AMB",
        "--scene",
        scene,
        "--iterations",
        120,
        "--out",
        moved,
        "--quiet",
    )
    assert resumed.returncode == 0, resumed.stderr
    assert np.array_equal(load_trial(moved).sensory, before.sensory)
    other = macob(
        "explore",
        "--arch",
        "M-NN-AMB",
        "--scene",
        changed,
        "--iterations",
        150,
        "--out",
        moved,
        "--quiet",
    )
    assert other.returncode == 2 and "scene_sha256" in other.stderr


def _study(scene, **extra):
    return {
        "study": {"name": "s", "scene": scene, **extra},
        "grid": {"architectures": ["RmB"], "noise": [0.0]},
    }


def test_a_study_scene_is_relative_to_its_file_and_checked_on_load(tmp_path):
    study = parse_study(_study("scenes/tool_arm_2d_extra.xml"), "s.toml", base=EXAMPLES)
    assert study.conditions[0].scene == str(SCENE)
    assert parse_study(_study("tool_arm_2d"), "s.toml").conditions[0].scene == "tool_arm_2d"
    with pytest.raises(ConditionsError, match=r"s.toml: \[study\] scene: scene file not found"):
        parse_study(_study("nowhere.xml"), "s.toml", base=tmp_path)
    with pytest.raises(ConditionsError, match="unknown scene 'tool_arm_9d'"):
        parse_study(_study("tool_arm_9d"), "s.toml")
    with pytest.raises(ConditionsError, match="is a 2-D scene; env 'mujoco-3d-contact'"):
        parse_study(
            _study("scenes/tool_arm_2d_extra.xml", env="mujoco-3d-contact"), "s.toml", base=EXAMPLES
        )


def test_a_condition_overrides_the_study_scene():
    data = {
        "study": {"name": "s", "scene": "scenes/tool_arm_2d_extra.xml"},
        "condition": [{"arch": "RmB"}, {"arch": "RmB", "name": "plain", "scene": "tool_arm_2d"}],
    }
    first, second = parse_study(data, "s.toml", base=EXAMPLES).conditions
    assert (first.scene, second.scene) == (str(SCENE), "tool_arm_2d")


def test_render_draws_the_scene_given(tmp_path):
    try:
        render.render_frames(make_env("mujoco"), np.zeros(12), size=(16, 16))
    except render.RenderError as error:
        pytest.skip(f"no headless OpenGL here: {error}")
    for name, scene in (("plain", []), ("extra", ["--scene", SCENE])):
        ran = macob(
            "render", "--random", 0, "--size", 160, "--out", tmp_path / f"{name}.png", *scene
        )
        assert ran.returncode == 0, ran.stderr
    plain, extra = (imageio.imread(tmp_path / f"{n}.png").astype(int) for n in ("plain", "extra"))
    # magnetic4 at (0, 1.35): the top camera sees y in [-1.55, 1.65], x in [-1.6, 1.6]
    row, column = int((1.65 - 1.35) / 3.2 * 160), 80
    assert (plain[row, column] > 200).all()  # the floor, nearly white
    assert extra[row, column, 2] > 150 > extra[row, column, 0]  # the magnetic object's blue
