"""The contract every registered backend keeps (`macob.envs.BACKENDS`), one test over all of
them: shapes, determinism, `execute_many` = a loop of `execute`, `reset_rng`, bad input as one
line, frames, the config record's round trip, pickling. What is particular to a backend (golden
values, physics) is in its own test_envs_<backend>.py."""

import json
import pickle

import imageio.v2 as imageio
import numpy as np
import pytest
from test_envs_contact import GRASPS_3D
from test_envs_mujoco_3d import HOOKLOOP, MAGNETIC

from macob import make_env
from macob.envs import BACKENDS, upgrade_config
from macob.envs.mujoco import MujocoEnv
from macob.envs.probe import moved, tool_commands
from macob.envs.render import RenderError, gl_backend
from macob.exploration.trial import config_conflicts

NAMES = list(BACKENDS)


def commands(env) -> np.ndarray:
    """Six random commands and some that grasp a stick in this backend's scene."""
    random = np.random.default_rng(5).uniform(-1, 1, (6, env.motor_dim))
    if env.scene.dim == 2:
        return np.vstack([random, tool_commands(0, 6, seed=3)[1]])
    return np.vstack([random, MAGNETIC, HOOKLOOP, GRASPS_3D[:2]])


@pytest.fixture(scope="module", params=NAMES)
def name(request):
    return request.param


@pytest.fixture(scope="module")
def motor(name):
    return commands(make_env(name))


def test_registry_entry_builds_its_world(name):
    backend = BACKENDS[name]
    env = make_env(name, seed=0)
    assert env.backend == backend and env.name == name
    assert isinstance(env, backend.environment)
    assert env.scene.path.stem == backend.scene and env.scene.dim in backend.space_dims
    assert env.semantics == backend.semantics[env.scene.dim] >= 1
    assert backend(seed=0).config() == env.config()


def test_shapes_and_bounds(name, motor):
    env = make_env(name, seed=0)
    joints = len(env.scene.arm.joints)
    assert env.motor_dim == 3 * (joints + 1) and env.sensory_dim == env.layout.dim
    s = env.execute_many(motor)
    assert s.shape == (len(motor), env.sensory_dim) and s.dtype == np.float64
    assert np.isfinite(s).all() and (np.abs(s) <= env.layout.bound).all()
    assert env.execute(motor[0]).shape == (env.sensory_dim,)
    assert moved(env, s).any()  # (the batch uses a tool: the tool path is covered)
    t = env.trajectory(motor[-1])
    dim = env.scene.dim
    assert t.joints.shape == (50, joints) and t.gripper.shape == (50,)
    assert list(t.positions) == list(env.layout.names)
    assert all(p.shape == (50, dim) for p in t.positions.values())
    assert set(t.handles) == {s.name for s in env.scene.sticks}
    assert all(h.shape == (50, dim) for h in t.handles.values())
    assert t.sensory.shape == (env.sensory_dim,)
    assert set(np.unique(t.gripper)) <= {-1.0, 1.0}


def test_same_seed_same_results(name, motor):
    a = make_env(name, seed=4, noise=0.1).execute_many(motor)
    np.testing.assert_array_equal(a, make_env(name, seed=4, noise=0.1).execute_many(motor))
    b = make_env(name, seed=5, noise=0.1).execute_many(motor)
    env = make_env(name)
    animals = np.concatenate(
        [np.arange(env.sensory_dim)[env.layout.slice(animal.name)] for animal in env.scene.animals]
    )
    assert not np.array_equal(a[:, animals], b[:, animals])  # (the animals walk apart)


def test_execute_many_is_a_loop_of_execute(name, motor):
    """Without noise every backend's batch is its loop of single movements (the reference's
    vectorised maths to rounding); the MuJoCo environment runs one command at a time, so its
    batch is the loop bit for bit, stick noise and trajectories included."""
    batch = make_env(name, seed=2).execute_many(motor)
    single = make_env(name, seed=2)
    loop = np.array([single.execute(m) for m in motor])
    np.testing.assert_allclose(batch, loop, rtol=0, atol=1e-12)
    if BACKENDS[name].environment is MujocoEnv:
        batch = make_env(name, seed=2, noise=0.1).execute_many(motor)
        single, traj = make_env(name, seed=2, noise=0.1), make_env(name, seed=2, noise=0.1)
        np.testing.assert_array_equal(batch, np.array([single.execute(m) for m in motor]))
        np.testing.assert_array_equal(batch, np.array([traj.trajectory(m).sensory for m in motor]))


def test_reset_rng_restarts_the_stream(name, motor):
    env = make_env(name, seed=1, noise=0.1)
    env.execute_many(motor[:2])
    env.reset_rng(7)
    expected = make_env(name, seed=7, noise=0.1).execute_many(motor)
    np.testing.assert_array_equal(env.execute_many(motor), expected)
    generator = np.random.default_rng(7)
    env.reset_rng(generator)  # a Generator is used as is
    assert env.rng is generator
    np.testing.assert_array_equal(env.execute_many(motor), expected)
    with pytest.raises(AttributeError):
        env.rng = np.random.default_rng(7)  # read-only: reseed with reset_rng


def one_line_value_error(call, match: str) -> None:
    with pytest.raises(ValueError, match=match) as error:
        call()
    assert "\n" not in str(error.value), str(error.value)


def test_bad_input_is_one_line(name):
    env = make_env(name, seed=0)
    n = env.motor_dim
    state = env.rng.bit_generator.state
    one_line_value_error(lambda: env.execute(np.zeros(n - 1)), rf"shape \({n},\)")
    one_line_value_error(lambda: env.execute(np.r_[np.zeros(n - 1), np.nan]), "non-finite")
    one_line_value_error(lambda: env.execute_many(np.zeros(n)), "shape")
    one_line_value_error(lambda: env.execute_many(np.full((2, n), np.inf)), "non-finite")
    one_line_value_error(lambda: env.trajectory(np.zeros((2, n))), "shape")
    assert env.rng.bit_generator.state == state  # (refused before anything ran)
    one_line_value_error(lambda: make_env(name, noise=-0.1), "noise")
    one_line_value_error(lambda: make_env(name, dmp="Z"), "Z")
    for dim, scene in ((2, "tool_arm_2d"), (3, "tool_arm_3d")):
        if dim not in BACKENDS[name].space_dims:
            one_line_value_error(
                lambda scene=scene: make_env(name, scene=scene), f"simulates .* is {dim}-D"
            )
    if BACKENDS[name].environment is MujocoEnv:
        one_line_value_error(lambda: make_env(name, timestep=0.0), "timestep")
        one_line_value_error(lambda: make_env(name, timestep_ms=2), "unknown physics setting")


def test_unknown_backend_and_clipped_commands(name, motor):
    with pytest.raises(ValueError, match="valid environments: reference, mujoco, mujoco-3d"):
        make_env("gazebo")
    env = make_env(name, seed=0)
    m = np.random.default_rng(1).uniform(-3, 3, env.motor_dim)
    np.testing.assert_array_equal(
        make_env(name, seed=0).execute(m), make_env(name, seed=0).execute(np.clip(m, -1, 1))
    )


def can_render() -> bool:
    try:
        gl_backend()
    except RenderError:
        return False
    return True


@pytest.mark.skipif(not can_render(), reason="no headless OpenGL")
def test_frames_of_a_movement(name, motor, tmp_path):
    size = (32, 24)
    m = motor[-1]
    frames = make_env(name, seed=3).render_frames(m, size=size)
    assert frames.shape == (50, 24, 32, 3) and frames.dtype == np.uint8
    assert not np.array_equal(frames[0], frames[-1])
    np.testing.assert_array_equal(frames, make_env(name, seed=3).render_frames(m, size=size))
    png = make_env(name, seed=3).render_png(m, tmp_path / "last.png", size=size)
    np.testing.assert_array_equal(imageio.imread(png), frames[-1])
    env = make_env(name, seed=3)
    state = env.rng.bit_generator.state
    one_line_value_error(lambda: env.render_video(m, tmp_path / "movie.avi"), "must end")
    one_line_value_error(lambda: env.render_video(m, tmp_path / "odd.mp4", size=(33, 24)), "even")
    one_line_value_error(lambda: env.render_png(m, tmp_path / "x.jpg"), ".png")
    one_line_value_error(lambda: env.render_png(m, tmp_path / "x.png", step=50), "step")
    assert env.rng.bit_generator.state == state and not list(tmp_path.glob("*.avi"))
    gif = env.render_video(m, tmp_path / "movie.gif", size=(64, 48))
    assert len(imageio.mimread(gif)) == 50


def test_config_record_round_trip(name):
    """config.json's record: JSON as is, read back unchanged, the same world when rebuilt from
    it; the record of a trial written before the semantics version reads as the same."""
    env = make_env(name, seed=0, noise=0.1, dmp="B")
    config = env.config()
    assert json.loads(json.dumps(config)) == config
    assert upgrade_config(config) == config
    rebuilt = make_env(
        config["env"], noise=config["noise"], dmp=config["dmp"], scene=config["scene"]
    )
    assert rebuilt.config() == config
    assert config_conflicts({"env": config}, {"env": rebuilt.config()}) == []
    old = {k: v for k, v in config.items() if k != "semantics"}
    if config["semantics"] > 1:
        old["physics_version"] = config["semantics"]  # (how main's code recorded it)
    assert upgrade_config(old) == config
    assert config_conflicts({"env": old}, {"env": config}) == []


def test_pickled_world_gives_the_same_results(name, motor):
    """Worker processes get pickled environments."""
    env = make_env(name, seed=6, noise=0.1)
    if can_render():
        env.render_frames(motor[0], size=(16, 16))  # (its GL context is not part of it)
    copy = pickle.loads(pickle.dumps(env))
    assert copy.backend == env.backend
    np.testing.assert_array_equal(copy.execute_many(motor), env.execute_many(motor))
