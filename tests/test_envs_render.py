"""Headless frames, videos and snapshots of movements (skipped where no OpenGL is available)."""

import imageio.v2 as imageio
import mujoco
import numpy as np
import pytest

from macob import make_env
from macob.envs import render
from macob.envs.render import RenderError

SIZE = (160, 160)
ARM_RGB = (255, 36, 30)  # the links' red as rendered (rgba 0.8 0.12 0.1 under the scene's light)
# grasps stick 1, releases it and grasps it again (variant G): the arm sweeps the frame
MOTOR = [
    0.391272,
    0.568385,
    0.03312,
    -0.008692,
    -0.039015,
    0.167355,
    0.214293,
    0.680982,
    -0.02723,
    -0.777544,
    -0.200845,
    -0.639103,
]


@pytest.fixture(scope="module")
def env():
    env = make_env("mujoco", seed=0)
    try:
        render.render_frames(env, np.zeros(12), size=(16, 16))
    except RenderError as error:
        pytest.skip(f"no headless OpenGL here: {error}")
    return env


@pytest.fixture(scope="module")
def frames(env):
    return env.render_frames(MOTOR, size=SIZE)


def arm_pixels(frames):
    """Where the arm's links are: their red, (..., height, width) bool."""
    return np.abs(frames.astype(int) - ARM_RGB).max(axis=-1) < 40


def pixel(model, x, y, size=SIZE):
    """Pixel (row, column) of a world point (x, y) in the orthographic top camera."""
    camera = model.camera("top")
    height = model.cam_fovy[camera.id]
    width = height * size[0] / size[1]
    cx, cy = model.cam_pos[camera.id, :2]
    return (int((0.5 - (y - cy) / height) * size[1]), int(((x - cx) / width + 0.5) * size[0]))


def test_frames_shape_and_motion(frames):
    assert frames.shape == (50,) + SIZE[::-1] + (3,) and frames.dtype == np.uint8
    changed = [not np.array_equal(a, b) for a, b in zip(frames[:-1], frames[1:], strict=True)]
    assert sum(changed) >= 40  # frames differ over time


def test_the_arm_pixels_move(frames):
    arm = arm_pixels(frames)
    first, last = arm[0], arm[-1]
    assert first.sum() > 50 and last.sum() > 50
    overlap = (first & last).sum() / (first | last).sum()
    assert overlap < 0.5
    centroid = [np.argwhere(g).mean(axis=0) for g in (arm[0], arm[25], arm[-1])]
    assert np.linalg.norm(centroid[0] - centroid[-1]) > 5


def test_scene_colours(env, frames):
    """Fig. 1 colours: magnetic blue, hook-and-loop green, statics black, animals apart."""
    model = env.model
    start = frames[0].astype(int)

    def colour(name):
        return start[pixel(model, *model.body(name).pos[:2])]

    for name in ("magnetic2", "magnetic3"):
        r, g, b = colour(name)
        assert b > r + 60 and b > g + 30, (name, r, g, b)
    for name in ("hookloop2", "hookloop3"):
        r, g, b = colour(name)
        assert g > r + 60 and g > b + 60, (name, r, g, b)
    for name in ("static1", "static4"):
        assert colour(name).max() < 70, name
    floor = start[pixel(model, 1.0, -0.6)]
    assert floor.min() > 200  # a light background
    assert np.abs(colour("cat") - colour("dog")).max() > 40


def test_video_is_written_with_the_expected_frame_count(env, tmp_path):
    path = env.render_video(MOTOR, tmp_path / "movie.mp4", fps=25, size=SIZE)
    assert path.stat().st_size > 1000
    with imageio.get_reader(path) as reader:
        meta = reader.get_meta_data()
        count = reader.count_frames()
        first = reader.get_data(0)
    assert count == 50 and meta["fps"] == 25 and meta["codec"] == "h264"
    assert first.shape == SIZE[::-1] + (3,)
    assert not list(tmp_path.glob(".*"))  # no temporary file left behind


def test_a_missing_folder_is_refused(env, tmp_path):
    with pytest.raises(ValueError, match="folder"):
        env.render_png(np.zeros(12), tmp_path / "missing" / "snap.png")


def test_reference_env_renders_through_the_same_functions(env):
    ref = make_env("reference", seed=0)
    frames = render.render_frames(ref, MOTOR, size=SIZE)
    sim = env.render_frames(MOTOR, size=SIZE)
    assert frames.shape == sim.shape
    # the same movement: the arm and sticks land on the same pixels (animals walk differently)
    arm = [arm_pixels(f[-1]) for f in (frames, sim)]
    assert (arm[0] & arm[1]).sum() / (arm[0] | arm[1]).sum() > 0.8


def test_backend_choice(monkeypatch):
    monkeypatch.setenv("MUJOCO_GL", "osmesa")
    assert render.gl_backend() == "osmesa"
    monkeypatch.delenv("MUJOCO_GL")
    monkeypatch.setattr(render.ctypes.util, "find_library", lambda name: None)
    with pytest.raises(RenderError, match="apt-get install libegl1"):
        render.gl_backend()
    monkeypatch.setenv("MUJOCO_GL", "wgl")
    with pytest.raises(RenderError, match="not a headless backend"):
        render.Offscreen(mujoco.MjModel.from_xml_string("<mujoco/>"), (8, 8))
