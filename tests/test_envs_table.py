"""The 3-D arm on its table ("mujoco-3d", "mujoco-3d-contact"): its links and finger boxes collide
with the table top, so no command takes them through it; the speed limit near the table."""

import mujoco
import numpy as np
import pytest
from test_envs_contact import extreme_commands, readable_servo

from macob import make_env
from macob.envs import physics

# the most an arm point moves in one physics step at the speed limit (10 m/s x 2 ms), plus the
# contact's softness: how far below the table top the arm may dip for a physics step
DIP = 0.025


def clearances(env, motor: np.ndarray, monkeypatch) -> np.ndarray:
    """The arm's lowest point above the table top (m) after every physics step of `motor`'s
    movements, every model the movements run on (the speed-limited steps by `step_servo`)."""
    tables = {id(world.model): table for world, table in env.servo.tables.items()}
    real_step, out = mujoco.mj_step, []

    def recording_step(model, data, nstep=1):
        for _ in range(nstep):
            real_step(model, data)
            mujoco.mj_kinematics(model, data)
            out.append(tables[id(model)](data))

    readable_servo(monkeypatch)
    monkeypatch.setattr(physics.mujoco, "mj_step", recording_step)
    env.execute_many(motor)
    monkeypatch.undo()
    return np.array(out)


def test_the_table_top_is_the_arms_collision_plane():
    for name in ("mujoco-3d", "mujoco-3d-contact"):
        env = make_env(name, seed=0)
        for world, table in env.servo.tables.items():
            paired = {world.model.geom(g).name for g in world.model.pair_geom1}
            assert table.has_table and table.top == -0.02 and paired == {"table_top"}
            arm = {world.model.geom(g).name for g in world.model.pair_geom2}
            assert arm == {"link1", "link2", "link3", "finger_left", "finger_right"}
        assert env.model.geom("table").size[2] * 2 == 0.05  # (the table is 5 cm thick)
    flat = make_env("mujoco", seed=0)
    assert not any(table.has_table for table in flat.servo.tables.values())


def test_no_command_takes_the_arm_through_the_table(monkeypatch):
    """200 random and the 637 extreme commands in "mujoco-3d": at every physics step every link
    and finger box stays above the table top, but for a dip of at most DIP at an impact (before
    the table: down to 1.05 m below it); the sampled hand stays above it."""
    env = make_env("mujoco-3d", seed=0)
    motor = np.vstack([extreme_commands(15), np.random.default_rng(8).uniform(-1, 1, (200, 15))])
    low = clearances(env, motor, monkeypatch)
    assert low.min() >= -DIP, low.min()
    assert (low < -0.005).mean() < 0.05  # (an impact's dip is over within a few steps: 2.4 %)
    hand = env.execute_many(motor)[:, env.layout.slice("hand")][:, 6:9]  # (hand z, 3 samples)
    assert hand.min() >= -0.02


@pytest.mark.slow
@pytest.mark.parametrize("name", ["mujoco-3d", "mujoco-3d-contact"])
def test_no_command_takes_the_arm_through_the_table_2000(name, monkeypatch):
    """The same over 2,000 random and the 637 extreme commands, in both 3-D worlds."""
    env = make_env(name, seed=0)
    motor = np.vstack([extreme_commands(15), np.random.default_rng(9).uniform(-1, 1, (2000, 15))])
    low = clearances(env, motor, monkeypatch)
    assert low.min() >= -DIP, low.min()


def test_far_from_the_table_the_servo_steps_are_the_dmp_targets():
    """A command that keeps the arm high (small joint targets) runs no step under the speed
    limit: the hand ends every control step at the DMP target, as without a table."""
    env = make_env("mujoco-3d", seed=0)
    m = np.zeros(15)
    m[10:14] = [0.3, 0.05, -0.05, 0.05]  # (goals, units of pi: the arm stays up)
    traj = env.trajectory(m)
    targets = env.targets(m[None])[0]
    np.testing.assert_allclose(traj.joints, targets[:, :4], atol=1e-6)
    steps = env.arm_world.data.time / env.physics.timestep
    assert round(steps) == 50 * env.physics.substeps  # (no step ran under the limit)


def test_the_speed_limit_ramps_the_servo_targets():
    """`servo_steps`: the bound sum_i |dq_i| r_i / (speed_limit * h), at least `substeps`; a
    control step of n physics steps ramps the targets linearly and ends at the DMP target."""
    settings = physics.PhysicsSettings(speed_limit=10.0)
    radii = np.array([1.5, 1.0, 0.7])
    jumps = np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [np.pi, -np.pi, 0.0]])
    np.testing.assert_array_equal(
        physics.servo_steps(jumps, radii, settings), [5, 8, int(np.ceil(2.5 * np.pi / 0.02))]
    )
    with pytest.raises(ValueError, match="speed_limit"):
        physics.PhysicsSettings(speed_limit=0.0)


def test_a_free_arm_ends_each_ramp_at_its_target():
    """`step_servo` on the arm alone, in the air: the ramp's servo lag is fed forward, so the
    joints end the control step at the DMP target to 1e-8 rad (without it they lag by
    kv / kp * joint speed, 6e-4 rad here); a plan faster than the speed limit is held to it."""
    env = make_env("mujoco-3d", seed=0)
    world = env.arm_world
    goal = np.array([1.0, 0.3, -0.4, 0.2])
    world.rewind()
    for start, target in ((np.zeros(4), goal), (goal, goal / 2)):
        steps = int(physics.servo_steps(target - start, env.servo.radii, env.physics))
        physics.step_servo(
            world.model,
            world.data,
            world.servo,
            world.joint_qpos,
            (start, target, steps),
            env.servo.radii,
            physics.LEAD_STEPS * 0.02,
        )
        np.testing.assert_allclose(world.data.qpos[world.joint_qpos], target, atol=1e-8)
    world.rewind()
    physics.step_servo(
        world.model,
        world.data,
        world.servo,
        world.joint_qpos,
        (np.zeros(4), goal, 20),
        env.servo.radii,
        physics.LEAD_STEPS * 0.02,
    )
    moved = np.abs(world.data.qpos[world.joint_qpos]) @ env.servo.radii  # (the limit needs 84)
    assert moved <= 20 * physics.LEAD_STEPS * 0.02
