"""The dm_control interface: one step per control step, the same rules as the MuJoCo env."""

import dm_env
import numpy as np
import pytest

from macob import make_env
from macob.envs.control import ToolUse, load

# grasps stick 1, releases it and grasps it again (variant G)
MOTOR = [0.391272, 0.568385, 0.03312, -0.008692, -0.039015, 0.167355, 0.214293, 0.680982,
         -0.02723, -0.777544, -0.200845, -0.639103]


def test_specs_and_reset():
    env = load(seed=0)
    spec = env.action_spec()
    assert spec.shape == (4,) and spec.minimum.min() == -1 and spec.maximum.max() == 1
    first = env.reset()
    assert first.step_type == dm_env.StepType.FIRST
    names = make_env("mujoco").layout.names
    assert list(first.observation) == list(names) + ["gripper"]
    assert all(v.shape == (2,) for k, v in first.observation.items() if k != "gripper")
    np.testing.assert_allclose(first.observation["hand"], [0.0, 1.0], atol=1e-12)
    assert first.observation["gripper"][0] == 0.0
    assert isinstance(env.task, ToolUse)


def test_short_episode_matches_the_mujoco_env():
    """Driving the DMP targets step by step reproduces the movement's simulated trajectory."""
    mj = make_env("mujoco", seed=0)
    targets = mj.targets(np.array([MOTOR]))[0]
    expected = mj.trajectory(MOTOR)
    env = load(seed=0)
    timestep = env.reset()
    observations, rewards = [], []
    while not timestep.last():
        timestep = env.step(targets[len(observations)])
        observations.append(timestep.observation)
        rewards.append(timestep.reward)
    assert len(observations) == 50 and timestep.discount == 1.0
    assert rewards == [0.0] * 50
    for name in ("hand", "stick1", "stick2", "magnetic1", "hookloop1", "static1"):
        track = np.array([o[name] for o in observations])
        np.testing.assert_allclose(track, expected.positions[name], atol=1e-9)
    np.testing.assert_array_equal([o["gripper"][0] for o in observations], expected.gripper)
    assert env.step(targets[0]).step_type == dm_env.StepType.FIRST   # auto reset


def test_animals_walk_and_rewards():
    env = load(seed=1, reward=lambda physics: float(physics.hand()[1]), time_limit=0.05)
    env.reset()
    steps = [env.step([0.2, 0.0, 0.0, 1.0]) for _ in range(5)]
    assert steps[-1].last()
    cats = np.array([s.observation["cat"] for s in steps])
    assert len(np.unique(cats[:, 0])) == 5
    np.testing.assert_allclose(steps[-1].reward, steps[-1].observation["hand"][1])


def test_bad_action():
    env = load(seed=0)
    env.reset()
    with pytest.raises(ValueError, match="action"):
        env.step([0.0, 0.0, 0.0])


def test_spatial_scene_episode_matches_the_mujoco_3d_env():
    """The 3-D scene through dm_control: 5 actions, (3,) positions, the same simulated tool use
    (this command grasps the magnetic stick and catches magnetic1)."""
    motor = [-0.404319, -0.946266, -0.099238, -0.066694, 0.384953, -0.285443, 0.210401,
             0.593627, 0.363716, -0.092554, -0.562785, -0.752873, 0.744791, -0.865834,
             -0.359307]
    mj = make_env("mujoco-3d", seed=0)
    targets = mj.targets(np.array([motor]))[0]
    expected = mj.trajectory(motor)
    env = load(seed=0, scene="tool_arm_3d")
    assert env.action_spec().shape == (5,)
    timestep = env.reset()
    assert list(timestep.observation) == list(mj.layout.names) + ["gripper"]
    assert env.physics.space_dim() == 3 and env.physics.hand().shape == (3,)
    observations = []
    while not timestep.last():
        timestep = env.step(targets[len(observations)])
        observations.append(timestep.observation)
    for name in ("hand", "stick1", "magnetic1", "hookloop1", "static1"):
        track = np.array([o[name] for o in observations])
        assert track.shape == (50, 3)
        np.testing.assert_allclose(track, expected.positions[name], atol=1e-9)
    assert np.abs(observations[-1]["magnetic1"] - observations[0]["magnetic1"]).max() > 0.05
    cats = np.array([o["cat"] for o in observations])
    assert len(np.unique(cats[:, 2])) == 50  # animals walk in 3-D
