"""The MuJoCo environment against the kinematic reference: events, vectors, rules, errors."""

import mujoco
import numpy as np
import pytest

from macob import make_env
from macob.envs import mujoco as mujoco_env
from macob.envs.mujoco import MujocoEnv, PhysicsSettings, SimulationError
from macob.envs.probe import moved, tool_commands

ANIMALS = ("cat", "dog")
TOOLS = (
    "stick1",
    "stick2",
    "magnetic1",
    "magnetic2",
    "magnetic3",
    "hookloop1",
    "hookloop2",
    "hookloop3",
)  # the columns of `moved`
# grasps stick 1 at step 2, releases it at step 26 and grasps it again at step 29 (variant G)
REGRASP = [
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


def keep(layout, drop=ANIMALS):
    mask = np.ones(layout.dim, dtype=bool)
    for name in drop:
        mask[layout.slice(name)] = False
    return mask


def babble(n_random, n_grasps, seed, dmp="G"):
    """Random commands and tool-using ones (found by random babbling through the reference)."""
    return np.vstack(tool_commands(n_random, n_grasps, seed, dmp))


def compare(motor, dmp="G"):
    """Event agreement rate and the errors of the agreeing commands (animals excluded)."""
    ref = make_env("reference", dmp=dmp, seed=0)
    env = make_env("mujoco", dmp=dmp, seed=0)
    expected, s = ref.execute_many(motor), env.execute_many(motor)
    agree = (moved(ref, expected) == moved(env, s)).all(axis=1)
    mask = keep(env.layout)
    errors = np.abs(s - expected)[agree][:, mask].max(axis=1)
    return agree, errors, moved(ref, expected)


@pytest.fixture(scope="module")
def env():
    return make_env("mujoco", seed=0)


def test_make_env_and_record(env):
    assert isinstance(env, MujocoEnv) and env.simulation.tools_touch is False
    assert env.layout == make_env("reference").layout
    config = env.config()
    assert set(config["physics"]) == {
        "timestep",
        "substeps",
        "servo_kp",
        "servo_kv",
        "solref",
        "solimp",
    }
    assert config["physics"]["solref"] == [0.002 / 40, 1.0]


def test_physics_settings_validated():
    with pytest.raises(ValueError, match="timestep"):
        PhysicsSettings(timestep=0.0)
    with pytest.raises(ValueError, match="substeps"):
        PhysicsSettings(substeps=0)
    with pytest.raises(ValueError, match="solimp"):
        PhysicsSettings(solimp=(0.9, 0.95))
    env = make_env("mujoco", timestep=0.001, substeps=8, servo_kp=5e7, servo_kv=1.5e4)
    assert env.model.opt.timestep == 0.001
    assert env.config()["physics"]["servo_kp"] == [5e7] * 3
    assert env.steps_per_movement == 400
    same = make_env(
        "mujoco", physics=PhysicsSettings(timestep=0.001, substeps=8, servo_kp=5e7, servo_kv=1.5e4)
    )
    assert same.config() == env.config()
    with pytest.raises(ValueError, match="not both"):
        make_env("mujoco", physics=PhysicsSettings(), timestep=0.001)


def test_rest_pose_equals_reference(env):
    s = env.execute(np.zeros(12))
    expected = make_env("reference").execute(np.zeros(12))
    mask = keep(env.layout)
    np.testing.assert_allclose(s[mask], expected[mask], atol=1e-12, rtol=0)
    tools = keep(env.layout, drop=ANIMALS + ("hand",))
    assert np.array_equal(s[tools], expected[tools])  # the rest constants, bit for bit


def test_golden_cases(golden):
    motor, expected = golden
    env = make_env("mujoco", dmp="B", seed=0)
    s = env.execute_many(motor)
    assert (moved(env, s) == moved(env, expected, atol=1e-6)).all()  # 6 decimals
    errors = np.abs(s - expected)[:, keep(env.layout)].max(axis=1)
    # no worse than the backend's first figures (median 6.8e-8, max 2.1e-7); now ~1e-8, 5e-8
    assert np.median(errors) <= 6.8e-8 and errors.max() <= 2.1e-7, errors


def test_fidelity_thousand_commands():
    """1000 random and 1000 grasp-rich commands (a third of them catching an object)."""
    motor = babble(n_random=1000, n_grasps=1000, seed=7)
    agree, errors, events = compare(motor)
    assert events[1000:].any(axis=1).all() and events[1000:, 2:].any(axis=1).sum() >= 300
    assert agree.all()
    # no worse than the backend's first figures (median 5.2e-8, max 4.9e-7); now ~7e-9, 1e-7
    assert np.median(errors) <= 5.2e-8 and errors.max() <= 4.9e-7, errors


def test_grasp_release_regrasp_follows_reference():
    ref = make_env("reference", seed=0).trajectory(REGRASP)
    sim = make_env("mujoco", seed=0).trajectory(REGRASP)
    held = np.abs(ref.handles["stick1"] - ref.positions["hand"]).max(axis=1) < 1e-12
    assert "".join("H" if h else "." for h in held).strip(".").count("...") == 1  # regrasp
    for name in ("hand", "stick1", "stick2", "magnetic1", "hookloop1"):
        np.testing.assert_allclose(sim.positions[name], ref.positions[name], atol=1e-5)
    np.testing.assert_allclose(sim.handles["stick1"], ref.handles["stick1"], atol=1e-5)
    np.testing.assert_allclose(sim.joints, ref.joints, atol=1e-6)
    assert np.array_equal(sim.gripper, ref.gripper)


@pytest.mark.parametrize("noise", [0.0, 0.1])
def test_caught_object_follows_the_stick_end(noise):
    motor = babble(n_random=0, n_grasps=6, seed=5)
    env = make_env("mujoco", seed=0, noise=noise)
    for m in motor:
        traj = env.trajectory(m)
        for obj, stick in (("magnetic1", "stick1"), ("hookloop1", "stick2")):
            moved = (traj.positions[obj] != traj.positions[obj][0]).any(axis=1)
            if moved.any():
                first = np.argmax(moved)
                np.testing.assert_allclose(
                    traj.positions[obj][first:], traj.positions[stick][first:], atol=1e-6
                )


def test_unmoved_items_are_bit_identical():
    env = make_env("mujoco", seed=0)
    motor = np.random.default_rng(0).uniform(-1, 1, (40, 12))
    s = env.execute_many(motor)
    rest = env.execute(np.zeros(12))
    events = moved(env, s)
    for k, name in enumerate(TOOLS):
        block = env.layout.slice(name)
        assert (s[~events[:, k], block] == rest[block]).all()
    statics = ~keep(env.layout, drop=[n for n in env.layout.names if n.startswith("static")])
    assert (s[:, statics] == rest[statics]).all()


def test_animals_random_walk():
    env = make_env("mujoco", seed=0)
    s = env.execute_many(np.zeros((300, 12)))
    cat = s[:, env.layout.slice("cat")]
    first = cat[:, [0, 3]] - [-0.1, 1.1]  # x and y after 16 steps of std 0.01
    np.testing.assert_allclose(first.std(axis=0), 0.04, rtol=0.15)
    assert not np.array_equal(s[0], s[1])


def test_stick_noise():
    env = make_env("mujoco", seed=0, noise=0.1)
    clean = make_env("mujoco", seed=0).trajectory(REGRASP)
    noisy = env.trajectory(REGRASP)
    held = np.abs(clean.handles["stick1"] - clean.positions["hand"]).max(axis=1) < 1e-9
    np.testing.assert_allclose(
        noisy.handles["stick1"][held], noisy.positions["hand"][held], atol=1e-6
    )  # the handle still follows the hand...
    length = np.linalg.norm(noisy.positions["stick1"] - noisy.handles["stick1"], axis=1)
    np.testing.assert_allclose(length, 0.5, atol=1e-6)
    angle = np.arctan2(*(noisy.positions["stick1"] - noisy.handles["stick1"])[held].T[::-1])
    clean_angle = np.arctan2(*(clean.positions["stick1"] - clean.handles["stick1"])[held].T[::-1])
    deviation = np.angle(np.exp(1j * (angle - clean_angle))) / np.pi
    assert 0.05 < deviation.std() < 0.2  # ...at a fresh angle every held step
    assert len(np.unique(deviation.round(9))) == held.sum()


def test_fast_path_used_for_movements_without_grasp():
    env = make_env("mujoco", seed=0)
    motor = np.random.default_rng(1).uniform(-1, 1, (30, 12))
    env.execute_many(motor)
    assert env.fast_movements >= 25
    env.fast_movements = 0
    env.execute(np.array(REGRASP))
    assert env.fast_movements == 0


def test_blow_up_raises(monkeypatch):
    env = make_env("mujoco", seed=0)
    real_step = mujoco.mj_step

    def exploding_step(model, data, nstep=1):
        real_step(model, data, nstep)
        data.qvel[0] = np.inf

    monkeypatch.setattr(mujoco_env.mujoco, "mj_step", exploding_step)
    with pytest.raises(SimulationError, match="blew up"):
        env.execute(np.full(12, 0.2))
    with pytest.raises(SimulationError, match="blew up.*Motor command"):
        env.trajectory(np.array(REGRASP))
    monkeypatch.undo()
    assert np.isfinite(env.execute(np.full(12, 0.2))).all()  # the next movement is clean


def test_simulated_models():
    """Frozen massless fingers, unlimited arm joints; the arm-only and tool models hold what
    their movements need."""
    env = make_env("mujoco", seed=0)

    def bodies(model):
        return {model.body(b).name for b in range(model.nbody)}

    arm = {"world", "link1", "link2", "link3"}
    assert bodies(env.arm_model) == arm
    assert bodies(env.simulation.tool_model) == arm | {"stick1", "stick2", "magnetic1", "hookloop1"}
    assert env.simulation.tool_model.neq == 4 and env.simulation.tool_model.nmocap == 0
    assert {"finger_left", "cat", "static1", "magnetic2"} <= bodies(env.model)
    for model in (env.model, env.arm_model, env.simulation.tool_model):
        assert model.nu == 3 and not model.jnt_limited.any()
        assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_DISCRETE
    assert env.model.body("finger_left").mass[0] == 0.0
    assert env.model.nv == env.simulation.tool_model.nv + 8  # 4 unmovable objects x 2 slides


def test_arm_prefix_hands_over_to_the_tool_model(monkeypatch):
    """Starting on the arm-only model and switching at the grasp gives, to rounding, what the
    tool model gives on its own, with the random stream consumed the same way."""
    motor = np.vstack([babble(n_random=4, n_grasps=12, seed=3), [REGRASP]])
    env = make_env("mujoco", seed=1, noise=0.1)
    whole = make_env("mujoco", seed=1, noise=0.1)
    monkeypatch.setattr(whole.simulation, "arm_first", False)
    for m in motor:  # every step: a state handed over without its velocities is off by ~1e-14
        a, b = env.trajectory(m), whole.trajectory(m)
        np.testing.assert_allclose(a.joints, b.joints, atol=2e-15, rtol=0)
        for name in ("hand", "stick1", "stick2", "magnetic1", "hookloop1"):
            np.testing.assert_allclose(a.positions[name], b.positions[name], atol=2e-15, rtol=0)
    s, expected = env.execute_many(motor), whole.execute_many(motor)
    np.testing.assert_allclose(s, expected, atol=2e-15, rtol=0)
    assert (moved(env, s) == moved(whole, expected)).all()
    assert env.fast_movements >= 8 and whole.fast_movements == 0
    assert env.rng.bit_generator.state == whole.rng.bit_generator.state
