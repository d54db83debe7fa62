"""The dm_control interface: one step per control step, the same rules as the MuJoCo env."""

import dm_env
import numpy as np
import pytest
from absl.testing import absltest
from dm_env import test_utils

from macob import make_env
from macob.envs.control import ToolUse, load

# grasps stick 1, releases it and grasps it again (variant G)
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


def test_specs_and_reset():
    env = load(seed=0)
    spec = env.action_spec()
    assert spec.shape == (4,) and spec.minimum.min() == -1 and spec.maximum.max() == 1
    first = env.reset()
    assert first.step_type == dm_env.StepType.FIRST
    names = make_env("mujoco").layout.names
    assert list(first.observation) == list(names) + ["gripper", "joints"]
    assert all(v.shape == (2,) for k, v in first.observation.items() if k in names)
    np.testing.assert_array_equal(first.observation["joints"], [0.0, 0.0, 0.0])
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
    np.testing.assert_allclose([o["joints"] for o in observations], expected.joints, atol=1e-9)
    assert env.step(targets[0]).step_type == dm_env.StepType.FIRST  # auto reset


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
    """The 3-D scene through dm_control: 5 actions, (3,) positions, the same simulated movement.
    This command keeps the arm away from the table: the dm_control episodes step the servo
    targets as given, without the 3-D worlds' speed limit near the table (macob.envs.physics),
    so a movement that reaches the table differs from "mujoco-3d"'s, and so does tool use."""
    motor = np.zeros(15)
    motor[10:14] = [0.3, 0.1, -0.05, 0.1]
    mj = make_env("mujoco-3d", seed=0)
    targets = mj.targets(np.array([motor]))[0]
    expected = mj.trajectory(motor)
    env = load(seed=0, scene="tool_arm_3d")
    assert env.action_spec().shape == (5,)
    timestep = env.reset()
    assert list(timestep.observation) == list(mj.layout.names) + ["gripper", "joints"]
    assert env.physics.space_dim() == 3 and env.physics.hand().shape == (3,)
    observations = []
    while not timestep.last():
        timestep = env.step(targets[len(observations)])
        observations.append(timestep.observation)
    for name in ("hand", "stick1", "magnetic1", "hookloop1", "static1"):
        track = np.array([o[name] for o in observations])
        assert track.shape == (50, 3)
        np.testing.assert_allclose(track, expected.positions[name], atol=1e-9)
    assert np.abs(expected.positions["hand"] - expected.positions["hand"][0]).max() > 0.05
    cats = np.array([o["cat"] for o in observations])
    assert len(np.unique(cats[:, 2])) == 50  # animals walk in 3-D


# --- goal tasks ------------------------------------------------------------------------------

# catches magnetic1 with stick 1 and leaves it at CAUGHT (variant G, the reference env's value)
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
CAUGHT = [-1.04109582, 0.53914184]


def run_movement(env, motor):
    """Drive one movement's DMP targets step by step: the list of (non-FIRST) timesteps."""
    targets = make_env("mujoco").targets(np.array([motor]))[0]
    return [env.step(target) for target in targets]


def test_bring_sparse_rewards_the_carried_object():
    env = load(task="bring_sparse", goal=CAUGHT, seed=0)
    first = env.reset()
    np.testing.assert_array_equal(first.observation["goal"], CAUGHT)
    steps = run_movement(env, CATCH)
    assert steps[-1].last() and steps[-1].discount == 1.0
    np.testing.assert_allclose(steps[-1].observation["magnetic1"], CAUGHT, atol=1e-6)
    rewards = [s.reward for s in steps]
    assert rewards[-1] == 1.0 and rewards[0] == 0.0 and set(rewards) == {0.0, 1.0}
    far = load(task="bring_sparse", goal=[1.0, -1.0], seed=0)
    far.reset()
    assert {s.reward for s in run_movement(far, CATCH)} == {0.0}


def test_bring_dense_reward_is_the_distance_mapped_to_0_1():
    env = load(task="bring", seed=3)
    first = env.reset()
    space = env.task.goal_space
    goal = first.observation["goal"]
    assert space.contains(goal) and env.task.goal is not goal
    for step in run_movement(env, CATCH)[::7]:
        d = np.linalg.norm(step.observation["magnetic1"] - goal)
        expected = min(1.0, max(0.0, 1.0 - (d - space.threshold) / (2 * space.radius)))
        assert step.reward == pytest.approx(expected, abs=1e-12)
        assert 0.0 <= step.reward <= 1.0


def test_goals_are_seeded_and_drawn_per_episode():
    goals = [load(task="bring", seed=7).reset().observation["goal"] for _ in range(2)]
    np.testing.assert_array_equal(goals[0], goals[1])
    env = load(task="bring", seed=7, object="hookloop1")
    episodes = [env.reset().observation["goal"] for _ in range(3)]
    assert len({tuple(g) for g in episodes}) == 3
    assert all(env.task.goal_space.contains(g) for g in episodes)
    spatial = load(task="bring_sparse", scene="tool_arm_3d", object="stick2", seed=0)
    goal = spatial.reset().observation["goal"]
    assert goal.shape == (3,) and goal[2] >= 0.0 and np.linalg.norm(goal) <= 1.5


def test_bad_task_arguments():
    with pytest.raises(ValueError, match="unknown task 'fetch'"):
        load(task="fetch")
    with pytest.raises(ValueError, match="unknown goal object 'static1'.*magnetic1, hookloop1"):
        load(task="bring", object="static1")
    with pytest.raises(ValueError, match="goal for magnetic1 must be 2 finite numbers"):
        load(task="bring", goal=[0.0, np.nan])
    with pytest.raises(ValueError, match="reward= is the play task's"):
        load(task="bring_sparse", reward=lambda physics: 1.0)
    with pytest.raises(ValueError, match="fixed goal needs a goal task"):
        load(goal=[0.0, 1.0])


class _Conformance(test_utils.EnvironmentTestMixin):
    """dm_env's conformance tests, over more than one episode (60 random actions)."""

    task = "play"

    def make_object_under_test(self):
        return load(task=self.task, seed=0)

    def make_action_sequence(self):
        rng = np.random.default_rng(0)
        for _ in range(60):
            yield rng.uniform(-1.0, 1.0, 4)


class TestBringConformance(_Conformance, absltest.TestCase):
    task = "bring"


class TestBringSparseConformance(_Conformance, absltest.TestCase):
    task = "bring_sparse"


class TestPlayConformance(_Conformance, absltest.TestCase):
    task = "play"


def test_physics_settings_of_an_episode():
    """The physics as keywords or as a PhysicsSettings, made in one place (`physics_settings`);
    the episodes have no speed limit, so one is refused."""
    from macob.envs.physics import PhysicsSettings

    env = load(seed=0, timestep=0.001, substeps=4)
    assert env.physics.model.opt.timestep == 0.001 and env.control_timestep() == 0.004
    same = load(seed=0, physics=PhysicsSettings(timestep=0.001, substeps=4))
    assert same.control_timestep() == env.control_timestep()
    with pytest.raises(ValueError, match="no speed_limit"):
        load(speed_limit=10.0)
    with pytest.raises(ValueError, match="unknown physics setting 'dt'"):
        load(dt=0.001)
