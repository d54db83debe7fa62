"""The Gymnasium environments (macob.gym): API conformance, rewards, seeding, bad input."""

import re
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

from gymnasium.error import ResetNeeded  # noqa: E402
from gymnasium.utils.env_checker import check_env  # noqa: E402

import macob.gym  # noqa: E402  (after the skip: registers the ids)
from macob import make_env  # noqa: E402
from macob.envs.goals import goal_space  # noqa: E402
from macob.envs.render import RenderError  # noqa: E402
from macob.scene import load_scene  # noqa: E402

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
DOCS = Path(__file__).resolve().parent.parent / "docs" / "rl.md"
SHAPES = {  # id: action, observation, goal dims
    "macob/ToolArmMovement-v0": (12, 93, 2),
    "macob/ToolArmMovement3D-v0": (15, 138, 3),
    "macob/ToolArm-v0": (4, 34, 2),
    "macob/ToolArm3D-v0": (5, 50, 3),
}


def rendering() -> bool:
    env = gym.make("macob/ToolArm-v0", render_mode="rgb_array", width=16, height=16)
    try:
        env.reset(seed=0)
        env.render()
        return True
    except RenderError:
        return False
    finally:
        env.close()


@pytest.mark.parametrize("env_id", list(SHAPES))
def test_check_env_passes_without_warnings(env_id):
    env = gym.make(env_id)
    assert env_id in macob.gym.IDS and env.spec.id == env_id
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(
            env.unwrapped,
            skip_render_check=not (env_id.startswith("macob/ToolArm-") and rendering()),
        )
    assert [str(w.message) for w in caught] == []
    action, observation, goal = SHAPES[env_id]
    assert env.action_space.shape == (action,) and env.action_space.dtype == np.float32
    assert (env.action_space.low == -1).all() and (env.action_space.high == 1).all()
    obs, info = env.reset(seed=1)
    assert [obs[k].shape for k in ("observation", "achieved_goal", "desired_goal")] == [
        (observation,),
        (goal,),
        (goal,),
    ]
    assert set(info) >= {"is_success", "distance"}
    env.close()


def test_compute_reward_is_vectorised():
    env = gym.make("macob/ToolArmMovement-v0").unwrapped
    dense = gym.make("macob/ToolArmMovement-v0", reward_type="dense").unwrapped
    rng = np.random.default_rng(0)
    achieved = rng.uniform(-1.5, 1.5, (5, 3, 2))
    desired = achieved + rng.choice([0.05, 0.5], (5, 3, 1)) * [0.6, 0.8]  # distance 0.05 or 0.5
    sparse = env.compute_reward(achieved, desired, {})
    assert sparse.shape == (5, 3) and sparse.dtype == np.float64
    distance = np.linalg.norm(achieved - desired, axis=-1)
    np.testing.assert_array_equal(sparse, np.where(distance < 0.1, 0.0, -1.0))
    assert set(np.unique(sparse)) == {0.0, -1.0}
    np.testing.assert_allclose(dense.compute_reward(achieved, desired, None), -distance, rtol=1e-15)
    assert env.compute_reward(achieved[0, 0], desired[0, 0], {}).shape == ()
    # HER relabels with a batch of infos: the rewards of stored transitions are recomputed
    obs, _ = env.reset(seed=0)
    obs, reward, *_ = env.step(np.zeros(12))
    assert reward == env.compute_reward(obs["achieved_goal"], obs["desired_goal"], {})


def test_movement_step_is_execute_with_the_episode_generator():
    env = gym.make("macob/ToolArmMovement-v0", backend="mujoco", noise=0.1).unwrapped
    obs, _ = env.reset(seed=5)
    rng = np.random.default_rng(5)  # reset(seed=5)'s np_random: the goal, then the env's rng
    space = goal_space(load_scene("tool_arm_2d"), "magnetic1")
    np.testing.assert_array_equal(obs["desired_goal"], space.sample(rng))
    mj = make_env("mujoco", noise=0.1)
    mj.reset_rng(rng)
    for m in (CATCH, np.full(12, 0.3)):
        obs, reward, terminated, truncated, info = env.step(np.asarray(m, dtype=np.float32))
        s = mj.execute(np.asarray(m, dtype=np.float32))
        np.testing.assert_array_equal(obs["observation"], s)
        np.testing.assert_array_equal(obs["achieved_goal"], s[[23, 26]])
        assert terminated is False and truncated is False


def test_reset_observation_is_the_scene_at_rest():
    env = gym.make("macob/ToolArmMovement-v0").unwrapped
    obs, info = env.reset(seed=0)
    ref = make_env("reference")
    s = obs["observation"]
    np.testing.assert_allclose(s[ref.layout.final_position("hand")], [0.0, 1.0], atol=1e-12)
    np.testing.assert_array_equal(s[ref.layout.slice("hand")][6:], 0.0)  # gripper state 0
    np.testing.assert_array_equal(obs["achieved_goal"], [-0.3, 1.1])
    np.testing.assert_array_equal(s[ref.layout.slice("static4")], [0.7] * 3 + [1.1] * 3)
    assert info["movements"] == 0
    assert np.linalg.norm(obs["desired_goal"] - [-0.3, 1.1]) >= 0.1  # never met at rest


def test_seeding_makes_episodes_reproducible():
    def episode(seed, env_id="macob/ToolArmMovement-v0", **kwargs):
        env = gym.make(env_id, **kwargs)
        env.action_space.seed(0)
        obs, _ = env.reset(seed=seed)
        out = [obs]
        for _ in range(3):
            out.append(env.step(env.action_space.sample())[0])
        return np.concatenate([np.concatenate(list(o.values())) for o in out])

    np.testing.assert_array_equal(episode(1), episode(1))
    assert not np.array_equal(episode(1), episode(2))
    control = {"env_id": "macob/ToolArm-v0", "noise": 0.1}
    np.testing.assert_array_equal(episode(4, **control), episode(4, **control))
    assert not np.array_equal(episode(4, **control), episode(3, **control))


def test_a_tool_use_movement_earns_the_reward():
    for backend in ("reference", "mujoco"):
        env = gym.make("macob/ToolArmMovement-v0", backend=backend, max_movements=2)
        obs, _ = env.reset(seed=0, options={"goal": CAUGHT})
        np.testing.assert_array_equal(obs["desired_goal"], CAUGHT)
        obs, reward, terminated, truncated, info = env.step(np.zeros(12))
        assert (reward, info["is_success"], truncated) == (-1.0, 0.0, False)
        obs, reward, terminated, truncated, info = env.step(CATCH)
        np.testing.assert_allclose(obs["achieved_goal"], CAUGHT, atol=1e-6)
        assert (reward, info["is_success"], terminated, truncated) == (0.0, 1.0, False, True)
        assert info["movements"] == 2 and info["distance"] < 1e-6
        with pytest.raises(ResetNeeded, match="call reset"):
            env.step(CATCH)


def test_a_spatial_tool_use_movement_earns_the_reward():
    """The 3-D scene: this command grasps the magnetic stick and catches magnetic1 (the hand
    sliding along the table to the handle: tests/test_envs_mujoco_3d.py's MAGNETIC)."""
    motor = [
        -0.982547,
        -0.260821,
        -0.667383,
        0.00531,
        0.884796,
        -0.044833,
        -0.193006,
        0.817424,
        0.128505,
        0.111478,
        -0.480593,
        0.73248,
        0.991989,
        -0.843392,
        -0.324503,
    ]
    mj = make_env("mujoco-3d")
    caught = mj.execute(motor)[mj.layout.final_position("magnetic1")]
    assert np.linalg.norm(caught - [-1.1, 0.0, 0.0]) > 0.05
    env = gym.make("macob/ToolArmMovement3D-v0", reward_type="dense")
    env.reset(seed=0, options={"goal": caught + [0.0, 0.0, 0.05]})
    obs, reward, terminated, truncated, info = env.step(motor)
    np.testing.assert_array_equal(obs["achieved_goal"], caught)
    assert reward == pytest.approx(-0.05, abs=1e-12) and info["is_success"] == 1.0


def test_control_steps_earn_the_reward_at_the_carried_position():
    env = gym.make("macob/ToolArm-v0", max_steps=50)
    obs, _ = env.reset(seed=0, options={"goal": CAUGHT})
    targets = make_env("mujoco").targets(np.array([CATCH]))[0]
    rewards = []
    for t, target in enumerate(targets):
        obs, reward, terminated, truncated, info = env.step(target.astype(np.float32))
        rewards.append(reward)
        assert truncated is (t == 49) and terminated is False and info["steps"] == t + 1
    np.testing.assert_allclose(obs["achieved_goal"], CAUGHT, atol=1e-6)
    assert rewards[0] == -1.0 and rewards[-1] == 0.0
    np.testing.assert_array_equal(obs["observation"][6:8], obs["achieved_goal"])  # magnetic1
    with pytest.raises(ResetNeeded):
        env.step(targets[0])


@pytest.mark.parametrize("env_id", ["macob/ToolArmMovement-v0", "macob/ToolArm-v0"])
def test_rejected_actions_leave_the_episode_unchanged(env_id):
    n = SHAPES[env_id][0]
    good = np.full(n, 0.2, dtype=np.float32)
    clean = gym.make(env_id, noise=0.1).unwrapped
    clean.reset(seed=3)
    expected = clean.step(good)
    env = gym.make(env_id, noise=0.1).unwrapped
    with pytest.raises(ResetNeeded):
        env.step(good)
    env.reset(seed=3)
    bad = good.copy()
    bad[1] = np.nan
    for action, match in (
        (np.zeros(n - 1), rf"\({n},\)|{n} finite"),
        (bad, "non-finite|finite numbers"),
        ("left", "could not convert"),
    ):
        with pytest.raises(ValueError, match=match):
            env.step(action)
    got = env.step(good)
    for key in expected[0]:
        np.testing.assert_array_equal(got[0][key], expected[0][key])
    assert got[1:4] == expected[1:4] and got[4] == expected[4]


def test_bad_arguments_are_named():
    with pytest.raises(
        ValueError, match="unknown goal object 'cat'.*hand, stick1, stick2, magnetic1, hookloop1"
    ):
        gym.make("macob/ToolArmMovement-v0", object="cat")
    with pytest.raises(ValueError, match="reward_type must be one of sparse, dense"):
        gym.make("macob/ToolArm-v0", reward_type="shaped")
    with pytest.raises(ValueError, match="unknown backend 'bullet'"):
        gym.make("macob/ToolArmMovement-v0", backend="bullet")
    with pytest.raises(ValueError, match="2-D scenes"):
        gym.make("macob/ToolArmMovement3D-v0", backend="reference")
    with pytest.raises(ValueError, match="max_movements"):
        gym.make("macob/ToolArmMovement-v0", max_movements=0)
    with pytest.raises(ValueError, match="render_mode must be None or 'rgb_array', got 'human'"):
        macob.gym.ToolArmMovementEnv(render_mode="human")
    with pytest.raises(ValueError, match="max_steps must be None or an integer >= 1, got 2.5"):
        gym.make("macob/ToolArm-v0", max_steps=2.5)
    env = gym.make("macob/ToolArmMovement-v0")
    with pytest.raises(ValueError, match="goal for magnetic1 must be 2 finite numbers"):
        env.reset(options={"goal": [0.0, 0.0, 0.0]})
    with pytest.raises(ValueError, match="unknown reset option"):
        env.reset(options={"target": [0.0, 0.0]})


def test_goals_cover_the_reachable_region():
    """Uniform in the disc the held stick's end reaches (1.5 around the base), never at rest."""
    env = gym.make("macob/ToolArmMovement-v0").unwrapped
    goals = np.array([env.reset(seed=s)[0]["desired_goal"] for s in range(400)])
    radius = np.linalg.norm(goals, axis=1)
    assert radius.max() <= 1.5 and radius.max() > 1.4 and (goals[:, 1] < 0).mean() > 0.4
    assert np.linalg.norm(goals - [-0.3, 1.1], axis=1).min() >= 0.1
    hand = gym.make("macob/ToolArmMovement-v0", object="hand").unwrapped
    assert hand.goals.radius == pytest.approx(1.0)
    spatial = gym.make("macob/ToolArmMovement3D-v0", object="hookloop1").unwrapped
    goals = spatial.goals.sample(np.random.default_rng(0), 300)
    assert goals.shape == (300, 3) and (goals[:, 2] >= 0).all()
    assert np.linalg.norm(goals, axis=1).max() <= 1.5


def test_render_rgb_array():
    if not rendering():
        pytest.skip("no headless OpenGL here")
    env = gym.make("macob/ToolArm-v0", render_mode="rgb_array", width=96, height=64)
    env.reset(seed=0)
    first = env.render()
    assert first.shape == (64, 96, 3) and first.dtype == np.uint8
    for _ in range(10):
        env.step(np.array([0.4, 0.2, 0.0, 1.0], dtype=np.float32))
    assert (env.render() != first).any()
    env.close()
    env.close()


def test_nothing_else_in_macob_imports_gymnasium():
    code = (
        "import sys, macob, macob.cli, macob.envs.control, macob.envs.goals, macob.sweep; "
        "macob.make_env('mujoco'); "
        "assert 'gymnasium' not in sys.modules, sorted(m for m in sys.modules if 'gym' in m)"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_make_imports_the_module_from_the_id():
    code = (
        "import gymnasium; env = gymnasium.make('macob.gym:macob/ToolArm-v0'); "
        "assert env.action_space.shape == (4,)"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_docs_examples_run_and_print_what_the_docs_say(capsys):
    text = DOCS.read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    assert len(blocks) == 3
    outputs = []
    for block in blocks:
        exec(compile(block, str(DOCS), "exec"), {"__name__": "docs_rl"})
        outputs.append(capsys.readouterr().out)
    assert re.fullmatch(
        r"random policy: goal reached in \d+% of 100 episodes of 10 movements\n", outputs[0]
    )
    assert outputs[1] == re.search(r"It prints.*?```text\n(.*?)```", text, re.S).group(1)
    assert re.fullmatch(r"goal \[.*\], return of a random episode: 0\.0\n", outputs[2])
