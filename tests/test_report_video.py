"""The report's tool-use video (macob.report.video): the trial's first movements that moved each
tool, re-executed and rendered; one line when there is no video."""

from __future__ import annotations

from types import SimpleNamespace

import imageio.v2 as imageio
import numpy as np
import pytest

from macob import report
from macob.envs.probe import moved
from macob.envs.reference import ReferenceEnv
from macob.exploration.state import TrialState
from macob.exploration.store import TrialStore


@pytest.fixture
def moved_trial(tmp_path):
    """A hand-made trial whose database holds movements that moved magnetic1."""
    env = ReferenceEnv()
    motor = np.random.default_rng(0).uniform(-1, 1, (4000, 12))
    sensory = env.execute_many(motor)
    n = len(motor)
    store = TrialStore(tmp_path / "trial")
    store.create(
        {
            "arch": "RmB",
            "env": env.config(),
            "iterations": n,
            "seed": 1,
            "modules": ["flat"],
            "motor_dim": 12,
            "sensory_dim": 93,
        }
    )
    store.write_chunk(
        {
            "motor": motor,
            "sensory": sensory,
            "module": np.zeros(n, dtype=np.int16),
            "goal": np.full((n, 93), np.nan),
            "interest": np.zeros((n, 1)),
        },
        TrialState(),
        None,
    )
    trial = SimpleNamespace(
        path=store.path, cells={"magnetic1": 2, "hookloop1": 1}, spec=SimpleNamespace(index=0)
    )
    result = SimpleNamespace(
        condition=SimpleNamespace(noise=0.0, name="RmB/noise-0", arch="RmB"), trials=[trial]
    )
    return [result], motor, sensory


class RenderingEnv(ReferenceEnv):
    """The reference env with stand-in frames: each movement's frames a grey of its own."""

    rendered = []

    def render_frames(self, m, size=(480, 480)):
        self.rendered.append((np.array(m), size))
        grey = 40 * len(self.rendered) % 256
        return np.full((50, size[1], size[0], 3), grey, dtype=np.uint8)


def test_the_video_shows_the_first_movements_that_moved_each_tool(
    moved_trial, tmp_path, monkeypatch
):
    conditions, motor, sensory = moved_trial
    RenderingEnv.rendered = []
    monkeypatch.setattr("macob.report.video.make_env", lambda name, **kw: RenderingEnv(noise=0.0))
    line = report.render_tool_use(conditions, tmp_path / "tool_use.mp4")
    assert line.startswith("[tool_use.mp4](tool_use.mp4): ")
    env = ReferenceEnv()
    events = moved(env, sensory)  # sticks, then objects
    firsts = sorted(
        {int(np.argmax(events[:, j])) for j in range(events.shape[1]) if events[:, j].any()}
    )
    assert len(firsts) >= 3  # both sticks and magnetic1
    assert [(m.tolist(), size) for m, size in RenderingEnv.rendered] == [
        (motor[t].tolist(), (640, 480)) for t in firsts
    ]
    assert f"{len(firsts)} movements of RmB/noise-0 trial 0" in line
    assert f"iteration {firsts[0] + 1}: " in line
    with imageio.get_reader(tmp_path / "tool_use.mp4") as reader:
        assert reader.count_frames() == len(firsts) * (15 + 50 + 30)


class NoRenderEnv:
    """An environment without rendering."""

    def __init__(self):
        self._env = ReferenceEnv()
        self.layout, self.motor_dim, self.execute = (
            self._env.layout,
            self._env.motor_dim,
            self._env.execute,
        )


def test_without_rendering_the_report_says_so_in_one_line(moved_trial, tmp_path, monkeypatch):
    conditions, _, _ = moved_trial

    def unavailable(name, **kwargs):
        raise RuntimeError("no OpenGL context")

    monkeypatch.setattr("macob.report.video.make_env", unavailable)
    line = report.render_tool_use(conditions, tmp_path / "tool_use.mp4")
    assert line == (
        "Video not rendered: the reference environment is unavailable (no OpenGL context)."
    )
    monkeypatch.setattr("macob.report.video.make_env", lambda name, **kw: NoRenderEnv())
    line = report.render_tool_use(conditions, tmp_path / "tool_use.mp4")
    assert line == "Video not rendered: the reference environment cannot render."
    assert not (tmp_path / "tool_use.mp4").exists()


def test_the_report_renders_a_real_video(moved_trial, tmp_path):
    conditions, _, _ = moved_trial
    line = report.render_tool_use(conditions, tmp_path / "tool_use.mp4")
    assert line.startswith("[tool_use.mp4](tool_use.mp4): ")
    assert "re-executed without noise in the reference environment" in line
    assert (tmp_path / "tool_use.mp4").stat().st_size > 1000
