"""The captioned tool-use montage (macob.report.montage): its segments, captions and frames."""

from __future__ import annotations

import imageio.v2 as imageio
import numpy as np
import pytest

from macob.envs import make_env, render
from macob.envs.probe import tool_commands
from macob.report import montage
from macob.report.key import key_band


@pytest.fixture(scope="module")
def tool_trial():
    """Stored arrays of a made-up trial: random movements, then ones that use the tools."""
    env = make_env("reference", seed=0)
    random, tools = tool_commands(300, 12, seed=3)
    motor = np.concatenate([random, tools])
    return env, motor, env.execute_many(motor)


def test_discoveries_are_the_first_movements_that_moved_each_tool(tool_trial):
    env, motor, sensory = tool_trial
    segments = montage.discoveries(env, motor, sensory)
    firsts = [n for s in segments for n in s.first]
    assert sorted(firsts) == sorted(set(firsts)) and {"stick1", "stick2"} <= set(firsts)
    assert [s.iteration for s in segments] == sorted(s.iteration for s in segments)
    rest = env.execute(np.zeros(12))
    for segment in segments:
        np.testing.assert_array_equal(segment.motor, motor[segment.iteration])
        for name in segment.first:
            changed = (
                np.abs(sensory[:, env.layout.slice(name)] - rest[env.layout.slice(name)]).max(
                    axis=1
                )
                > 0
            )
            assert np.argmax(changed) == segment.iteration, name
            assert name in segment.moved
    assert len(montage.discoveries(env, motor, sensory, limit=2)) == 2


def test_the_montage_has_one_captioned_segment_per_discovery(tool_trial, tmp_path):
    env, motor, sensory = tool_trial
    try:
        render.render_frames(env, np.zeros(12), size=(16, 16))
    except render.RenderError as error:
        pytest.skip(f"no headless OpenGL here: {error}")
    segments = montage.discoveries(env, motor, sensory, limit=3)
    written = montage.write_montage(
        env,
        segments,
        tmp_path / "m.mp4",
        "M-NN-AMB, trial 0",
        size=(320, 240),
        fps=10,
        lead=0.5,
        hold=1.0,
    )
    assert written.lengths == (5 + 50 + 10,) * 3 and written.starts == (0, 65, 130)
    for segment, (first, second) in zip(segments, written.captions, strict=True):
        assert first == f"M-NN-AMB, trial 0, iteration {segment.iteration + 1}"
        assert second.startswith("first to move: ")
        also = [n for n in segment.moved if n not in segment.first]
        assert ("(also moved: " in second) == bool(also)
    assert "magnetic stick" in " ".join(c[1] for c in written.captions)
    bands = [montage.caption_band(c, 320).astype(float) for c in written.captions]
    key = key_band(env.scene, render.player(env).world.model, 320).astype(float)
    top = montage.CAPTION_HEIGHT
    with imageio.get_reader(written.path) as reader:
        assert reader.count_frames() == 195
        for k, start in enumerate(written.starts):
            for t in (start, start + 30, start + 64):  # lead, movement, hold
                frame = reader.get_data(t)
                # the 2-D frame cropped 5 cm below the hand's reach, y from 1.65 to -1.05
                # (2.7 of the camera's 3.2 m: 203 of 240 rows, made even), the key below
                assert frame.shape == (top + 204 + len(key), 320, 3)
                assert np.abs(frame[-len(key) :].astype(float) - key).mean() < 4
                distances = [np.abs(frame[:top].astype(float) - band).mean() for band in bands]
                assert int(np.argmin(distances)) == k and distances[k] < 4, distances
        moving = [reader.get_data(t)[top:] for t in (5, 54)]
    assert np.abs(moving[0].astype(int) - moving[1]).max() > 100  # the arm moved
    with pytest.raises(ValueError, match="at least one segment"):
        montage.write_montage(env, [], tmp_path / "none.mp4", "x")
