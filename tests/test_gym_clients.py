"""Third-party RL clients on macob's interfaces, as an RL user runs them: shimmy and gymnasium's
dm_control compatibility env, Stable-Baselines3's `make_vec_env` and video recorders,
gymnasium's TimeLimit and spec, gymnasium-robotics' GoalEnv (issue 30, items 1-4)."""

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

import macob.gym  # noqa: E402  (registers the ids)
from macob import make_env  # noqa: E402
from macob.envs.control import load  # noqa: E402
from macob.envs.render import RenderError  # noqa: E402

# grasps stick 1 and catches magnetic1 with it (the same command as tests/test_gym.py's CATCH)
CATCH = [
    0.363538,
    -0.027745,
    -0.519518,
    -0.603115,
    -0.226084,
    -0.637467,
    0.872314,
    -0.9599,
    0.05893,
    0.849147,
    0.122423,
    -0.627551,
]


def rendering() -> bool:
    try:
        make_env("reference").render_frames(np.zeros(12), size=(16, 16))
        return True
    except RenderError:
        return False


needs_gl = pytest.mark.skipif(not rendering(), reason="no headless OpenGL here")


def catch_targets() -> np.ndarray:
    """(50, 4) float32: the control steps of the tool-use movement CATCH."""
    return make_env("mujoco").targets(np.array([CATCH]))[0].astype(np.float32)


# --- 1. the dm_control goal tasks have bounded specs before the first reset -------------------


@pytest.mark.parametrize("scene", ["tool_arm_2d", "tool_arm_3d"])
def test_goal_task_specs_exist_before_reset_and_bound_the_observations(scene):
    env = load(task="bring", scene=scene, seed=0)
    spec = env.observation_spec()  # before any reset: the goal is not drawn yet
    dim = 2 if scene == "tool_arm_2d" else 3
    assert spec["goal"].shape == (dim,) and spec["hand"].shape == (dim,)
    assert all(
        s.dtype == np.float64 and np.isfinite(s.minimum).all() and np.isfinite(s.maximum).all()
        for s in spec.values()
    )
    assert (spec["magnetic1"].minimum, spec["magnetic1"].maximum) == (-1.5, 1.5)
    assert env.action_spec().dtype == np.float32
    timestep = env.reset()
    for _ in range(5):
        for name, value in timestep.observation.items():
            spec[name].validate(value)
        timestep = env.step(np.full(env.action_spec().shape, 0.9, dtype=np.float32))


def test_shimmy_and_gymnasium_build_the_dm_control_goal_tasks():
    shimmy = pytest.importorskip("shimmy")
    for env in (
        shimmy.DmControlCompatibilityV0(load(task="bring_sparse", object="hookloop1")),
        gym.make("dm_control/compatibility-env-v0", env=load(task="bring")),
    ):
        space = env.observation_space
        assert set(space) >= {"goal", "hookloop1", "gripper", "joints"}
        assert all(
            np.isfinite(box.low).all() and np.isfinite(box.high).all() for box in space.values()
        )
        assert env.action_space.dtype == np.float32 and env.action_space.shape == (4,)
        obs, _ = env.reset(seed=0)
        assert obs in space
        obs, reward, terminated, truncated, _ = env.step(env.action_space.sample())
        assert obs in space and 0.0 <= reward <= 1.0 and not terminated
        env.close()


# --- 3. seeding through shimmy is reproducible with stick noise --------------------------------


def test_the_stick_noise_follows_the_task_random_state_set_by_convention():
    """dm_control's convention (what shimmy does): replace `task._random`, then reset."""
    targets = catch_targets()
    env = load(task="bring", noise=0.1, seed=99)

    def episode(seed):
        env.task._random = np.random.RandomState(seed)
        env.reset()
        for target in targets:
            timestep = env.step(target)
        return timestep.observation["stick1"]

    first = episode(3)
    episode(5)
    np.testing.assert_array_equal(episode(3), first)


def test_shimmy_seeding_reproduces_noisy_tool_use():
    """shimmy's reset(seed) replaces the task's RandomState; the stick noise must follow it."""
    shimmy = pytest.importorskip("shimmy")
    targets = catch_targets()

    def episode(seed, env=None):
        env = env or shimmy.DmControlCompatibilityV0(load(task="bring", noise=0.1, seed=99))
        obs, _ = env.reset(seed=seed)
        for target in targets:
            obs, *_ = env.step(target)
        return env, np.concatenate([obs["stick1"], obs["magnetic1"], obs["goal"]])

    env, first = episode(3)
    _, again = episode(3)
    np.testing.assert_array_equal(first, again)
    np.testing.assert_array_equal(episode(3, env)[1], first)  # the same env, seeded again
    _, other = episode(4)
    # the stick's end moved by the noise: a different seed, a different noisy grasp
    assert np.linalg.norm(other[:2] - first[:2]) > 1e-3
    noiseless = shimmy.DmControlCompatibilityV0(load(task="bring", seed=99))
    _, clean = episode(3, noiseless)
    assert np.linalg.norm(clean[:2] - first[:2]) > 1e-3


# --- 2. SB3's make_vec_env, rgb_array rendering, RecordVideo and VecVideoRecorder --------------


def test_sb3_make_vec_env_builds_every_id():
    env_util = pytest.importorskip("stable_baselines3.common.env_util")
    for env_id in macob.gym.IDS:
        if "3D" in env_id:
            continue  # the same classes; 3-D MuJoCo models cost seconds to compile
        vec = env_util.make_vec_env(env_id, n_envs=2, seed=0)
        obs = vec.reset()
        assert obs["desired_goal"].shape == (2, 2)
        assert not np.array_equal(obs["desired_goal"][0], obs["desired_goal"][1])
        obs, rewards, dones, infos = vec.step(np.zeros((2,) + vec.action_space.shape))
        assert rewards.shape == (2,) and set(infos[0]) >= {"is_success", "distance"}
        vec.close()


@needs_gl
@pytest.mark.parametrize("backend", ["reference", "mujoco"])
def test_movement_env_renders_the_last_movement(backend):
    plain = gym.make("macob/ToolArmMovement-v0", backend=backend, noise=0.1)
    env = gym.make(
        "macob/ToolArmMovement-v0",
        backend=backend,
        noise=0.1,
        render_mode="rgb_array",
        width=64,
        height=48,
    )
    expected, got = [plain.reset(seed=2)[0]], [env.reset(seed=2)[0]]
    rest = env.render()
    assert rest.shape == (48, 64, 3) and rest.dtype == np.uint8
    assert env.unwrapped.render_movement().shape == (1, 48, 64, 3)
    for action in (CATCH, np.full(12, 0.4)):
        expected.append(plain.step(np.float32(action))[0])
        got.append(env.step(np.float32(action))[0])
        frame = env.render()
        movement = env.unwrapped.render_movement()
        assert movement.shape == (50, 48, 64, 3)
        np.testing.assert_array_equal(frame, movement[-1])
        np.testing.assert_array_equal(env.render(), frame)  # a replay: the same every time
        assert (frame != rest).any()
    # rendering replays a copy of the movement's random state: the episode is untouched
    for e, g in zip(expected, got, strict=True):
        for key in e:
            np.testing.assert_array_equal(g[key], e[key])
    with pytest.raises(ValueError, match="render_movement.. needs render_mode='rgb_array'"):
        plain.unwrapped.render_movement()
    assert plain.render() is None


@needs_gl
def test_check_env_passes_the_render_check_of_the_movement_envs():
    import warnings

    from gymnasium.utils.env_checker import check_env

    for env_id in ("macob/ToolArmMovement-v0", "macob/ToolArmMovementDense-v0"):
        env = gym.make(env_id, render_mode="rgb_array", width=32, height=32)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            check_env(env.unwrapped)
        assert [str(w.message) for w in caught] == []


@needs_gl
def test_record_video_and_vec_video_recorder_write_videos(tmp_path):
    pytest.importorskip("moviepy")
    vec_env = pytest.importorskip("stable_baselines3.common.vec_env")
    env_util = pytest.importorskip("stable_baselines3.common.env_util")
    from gymnasium.wrappers import RecordVideo

    for env_id, steps in (("macob/ToolArmMovement-v0", 10), ("macob/ToolArm-v0", 50)):
        folder = tmp_path / env_id.split("/")[1]
        env = RecordVideo(
            gym.make(env_id, render_mode="rgb_array", width=64, height=64),
            str(folder),
            episode_trigger=lambda episode: True,
            disable_logger=True,
        )
        env.reset(seed=0)
        truncated = False
        while not truncated:
            *_, truncated, _ = env.step(env.action_space.sample())
        env.close()
        assert [p.name for p in folder.glob("*.mp4")] == ["rl-video-episode-0.mp4"]
        vec = env_util.make_vec_env(
            env_id, n_envs=1, seed=0, env_kwargs={"width": 64, "height": 64}
        )
        recorder = vec_env.VecVideoRecorder(
            vec,
            str(folder / "vec"),
            record_video_trigger=lambda step: step == 0,
            video_length=steps,
        )
        recorder.reset()
        for _ in range(steps + 1):
            recorder.step(np.zeros((1,) + vec.action_space.shape, dtype=np.float32))
        recorder.close()
        videos = list((folder / "vec").glob("*.mp4"))
        assert len(videos) == 1 and videos[0].stat().st_size > 1000


# --- 4. registration: TimeLimit, spec, Dense ids, GoalEnv --------------------------------------


@pytest.mark.parametrize("family, steps", [("ToolArmMovement", 10), ("ToolArm", 50)])
def test_ids_are_registered_as_gymnasium_robotics_registers(family, steps):
    from gymnasium.wrappers import TimeLimit

    sparse, dense = gym.spec(f"macob/{family}-v0"), gym.spec(f"macob/{family}Dense-v0")
    assert sparse.max_episode_steps == dense.max_episode_steps == steps
    assert sparse.reward_threshold == -(steps - steps // 5) and dense.reward_threshold is None
    assert (sparse.kwargs["reward_type"], dense.kwargs["reward_type"]) == ("sparse", "dense")
    env = gym.make(f"macob/{family}Dense-v0")
    assert isinstance(env, TimeLimit) or any(isinstance(w, TimeLimit) for w in _wrappers(env))
    assert env.unwrapped.reward_type == "dense"
    env.reset(seed=0)
    truncations = [env.step(env.action_space.sample())[3] for _ in range(steps)]
    assert truncations == [False] * (steps - 1) + [True]
    env.close()
    short = gym.make(f"macob/{family}-v0", max_episode_steps=3)
    short.reset(seed=0)
    assert [short.step(short.action_space.sample())[3] for _ in range(3)] == [False, False, True]


def _wrappers(env):
    while hasattr(env, "env"):
        env = env.env
        yield env


def test_goal_envs_are_gymnasium_robotics_goal_envs():
    core = pytest.importorskip("gymnasium_robotics.core")
    for env_id in ("macob/ToolArmMovement-v0", "macob/ToolArm-v0"):
        env = gym.make(env_id).unwrapped
        assert isinstance(env, core.GoalEnv)
        obs, info = env.reset(seed=0)
        obs, reward, terminated, truncated, info = env.step(env.action_space.sample())
        a, d = obs["achieved_goal"], obs["desired_goal"]
        assert reward == env.compute_reward(a, d, info)
        assert env.compute_terminated(a, d, info) == terminated
        assert env.compute_truncated(a, d, info) == truncated
        batch = np.zeros((7, 3, 2))
        assert env.compute_terminated(batch, batch[0], None).shape == (7, 3)
        assert env.compute_truncated(batch, batch, None).dtype == bool
