"""The videos' colour key, the 2-D frame's crop below the hand's reach, the 3-D arm's emphasis."""

import os
import subprocess
import sys
from pathlib import Path

import imageio.v2 as imageio
import mujoco
import numpy as np
import pytest

from macob.envs import make_env, render
from macob.report.key import BACKGROUND, LINE_HEIGHT, key_band, key_entries


@pytest.fixture(scope="module")
def env2d():
    env = make_env("mujoco", seed=0)
    try:
        render.render_frames(env, np.zeros(12), size=(16, 16))
    except render.RenderError as error:
        pytest.skip(f"no headless OpenGL here: {error}")
    return env


def test_the_key_names_every_family_in_the_model_colours(env2d):
    model = render.player(env2d).world.model
    entries = key_entries(env2d.scene, model)
    assert [(label, shape) for label, shape, _ in entries] == [
        ("arm", "bar"),
        ("magnetic", "square"),
        ("hook-and-loop", "square"),
        ("static", "square"),
        ("animals (ovals)", "oval"),
    ]
    # models/tool_arm_2d.xml: links 0.8 0.12 0.1, magnetic 0.12 0.35 0.85, hook-and-loop
    # 0.15 0.65 0.2, static 0.05 0.05 0.05, cat 0.95 0.55 0.1, dog 0.6 0.3 0.1 (float32 x 255)
    assert [c for _, _, c in entries] == [
        [(204, 31, 26)],
        [(31, 89, 217)],
        [(38, 166, 51)],
        [(13, 13, 13)],
        [(242, 140, 26), (153, 76, 26)],
    ]
    band = key_band(env2d.scene, model, 640)
    assert band.shape == (LINE_HEIGHT + 2, 640, 3) and band.dtype == np.uint8  # one line
    assert key_band(env2d.scene, model, 320).shape == (2 * LINE_HEIGHT + 2, 320, 3)  # two
    pixels = {tuple(p) for p in band.reshape(-1, 3)}
    for _, _, colours in entries:
        assert set(colours) <= pixels  # every swatch is drawn
    assert (band[1:, -40:] == BACKGROUND).all()  # it fits in the width (row 0: a line)


def test_the_2d_frame_is_cropped_below_the_hand_reach_and_3d_frames_are_not(env2d):
    # the top camera sees y in [-1.55, 1.65]; the hand reaches y = -1.0; 5 cm more: -1.05
    assert render.reach_rows(env2d, (640, 480)) == 406  # ceil(2.7 / 3.2 * 480) = 405, even
    assert render.reach_rows(make_env("mujoco-3d"), (640, 480)) == 480


def test_the_3d_arm_is_drawn_thick_above_a_see_through_table():
    env = make_env("mujoco-3d", seed=0)
    try:
        model = render.player(env).world.model
    except render.RenderError as error:
        pytest.skip(f"no headless OpenGL here: {error}")
    links = [model.joint(j).bodyid[0] for j in env.scene.arm.joints]
    radii = [
        model.geom_size[g, 0]
        for b in links
        for g in range(model.body_geomadr[b], model.body_geomadr[b] + model.body_geomnum[b])
        if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_CAPSULE
    ]
    assert radii and all(r == render.ARM_RADIUS_3D for r in radii)
    assert model.geom_rgba[model.geom("table").id, 3] == render.TABLE_ALPHA_3D
    assert env.world.model.geom_size[env.world.model.geom("link1").id, 0] == 0.02  # physics
    m = np.random.default_rng(1).uniform(-1, 1, env.motor_dim)  # an arm above the table
    frame = env.render_frames(m, size=(480, 480))[25].astype(int)
    red = (frame[..., 0] > 150) & (frame[..., 1] < 60) & (frame[..., 2] < 60)
    assert red.sum() > 1000, red.sum()  # 1195 pixels; 661 with the simulated radius


def test_macob_render_puts_the_key_below_a_3d_frame(tmp_path):
    env = make_env("mujoco-3d", seed=0)
    try:
        model = render.player(env).world.model
    except render.RenderError as error:
        pytest.skip(f"no headless OpenGL here: {error}")
    root = Path(__file__).resolve().parent.parent
    for name, extra in (("key", []), ("plain", ["--no-key"])):
        ran = subprocess.run(
            [
                sys.executable,
                "-m",
                "macob",
                "render",
                "--env",
                "mujoco-3d",
                "--random",
                "1",
                "--size",
                "240",
                "--out",
                str(tmp_path / name) + ".png",
                *extra,
            ],
            capture_output=True,
            text=True,
            timeout=300,
            env={**os.environ, "PYTHONPATH": str(root)},
        )
        assert ran.returncode == 0, ran.stderr
    keyed = imageio.imread(tmp_path / "key.png")
    plain = imageio.imread(tmp_path / "plain.png")
    key = key_band(env.scene, model, 240)
    assert plain.shape == (240, 240, 3) and keyed.shape == (240 + len(key), 240, 3)
    assert np.array_equal(keyed[:240], plain) and np.array_equal(keyed[240:], key)
