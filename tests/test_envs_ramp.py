"""The compiled speed-limited control step (`macob.envs.ramp`) against `step_servo`, bit for bit:
on the models' states directly, and through whole movements of every speed-limited world."""

import mujoco
import numpy as np
import pytest
from test_envs_contact import GRASPS_3D, readable_servo

from macob import make_env
from macob.envs import physics, servo
from macob.envs.probe import tool_commands
from macob.envs.ramp import Ramp, near_verdict, ramp_steps

LIMITED = ("mujoco-3d", "mujoco-3d-contact", "mujoco-contact")


def state(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """The full physics state (qpos, qvel, act, warm start, ctrl, time...) as one array."""
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS | mujoco.mjtState.mjSTATE_CTRL
    out = np.empty(mujoco.mj_stateSize(model, spec))
    mujoco.mj_getState(model, data, out, spec)
    return np.concatenate([out, data.qacc_warmstart, data.qfrc_constraint])


@pytest.mark.parametrize("name", LIMITED)
def test_the_compiled_ramp_is_step_servo_bit_for_bit(name):
    """From 40 random arm states (the arm pressed into the table among them in 3-D, so the lead
    is clipped to `reach`), random plans and step ranges: both paths leave the same state."""
    env = make_env(name, seed=0)
    rng = np.random.default_rng(5)
    n = len(env.scene.arm.joints)
    clipped = 0
    for world in {id(w): w for w in (env.arm_world, env.world, *env.simulation.worlds)}.values():
        m = world.model
        for _ in range(40):
            datas = [mujoco.MjData(m), mujoco.MjData(m)]
            start = rng.uniform(-1.0, 1.0, n)
            target = start + rng.normal(0.0, 0.5, n)
            steps = int(rng.integers(5, 60))
            first = int(rng.integers(0, steps))
            last = int(rng.integers(first + 1, steps + 1))
            reach = physics.LEAD_STEPS * env.physics.speed_limit * env.physics.timestep
            reach *= float(rng.choice([1.0, 0.05]))  # (0.05: the lead clipped at most steps)
            for d in datas:
                d.qpos[world.joint_qpos] = start
                d.qvel[:] = 0.0
                mujoco.mj_forward(m, d)
            plan = (start, target, steps)
            args = (plan, env.servo.radii, reach, first, last)
            physics.step_servo(m, datas[0], world.servo, world.joint_qpos, *args)
            Ramp(m, datas[1], world.servo, world.joint_qpos).step(*args)
            np.testing.assert_array_equal(state(m, datas[0]), state(m, datas[1]))
            aims = physics.servo_aims(m, world.servo, plan, first, last)
            clipped += int(np.abs(aims[-1] - start) @ env.servo.radii > reach)
    assert clipped >= 10


@pytest.mark.parametrize("name", LIMITED)
@pytest.mark.parametrize("noise", [0.0, 0.1])
def test_movements_are_the_readable_paths_bit_for_bit(name, noise, monkeypatch):
    """Whole movements (random commands, and commands that grasp a stick) of each
    speed-limited world: the same sensory vectors, trajectories and random stream with the
    compiled ramp as with `step_servo`."""
    env = make_env(name, seed=0)
    if env.scene.dim == 2:
        random, grasps = tool_commands(30, 10, seed=3)
    else:
        random, grasps = np.random.default_rng(2).uniform(-1, 1, (30, env.motor_dim)), GRASPS_3D
    motor = np.vstack([random, grasps])
    outputs = []
    for readable in (False, True):
        if readable:
            readable_servo(monkeypatch)
        env = make_env(name, noise=noise, seed=4)
        sensory = env.execute_many(motor)
        trajectory = env.trajectory(grasps[0])
        outputs.append((sensory, trajectory.joints, trajectory.sensory, env.rng.random()))
    for compiled, readable in zip(*outputs, strict=True):
        np.testing.assert_array_equal(compiled, readable)


@pytest.mark.parametrize("name", ["mujoco-3d", "mujoco-3d-contact"])
def test_near_fast_is_near(name, monkeypatch):
    """`TableClearance.near_fast` answers as `near` on 300 random arm poses and jumps per
    model, at the servo's scale and slack and at a slack that puts the lowest point on its
    bound (undecided by the compiled sums: numpy's decide); all three verdicts occur."""
    env = make_env(name, seed=0)
    rng = np.random.default_rng(6)
    verdicts: list[int] = []

    def recorded(*args):
        verdicts.append(near_verdict(*args))
        return verdicts[-1]

    monkeypatch.setattr(physics, "near_verdict", recorded)
    for world, table in env.servo.tables.items():
        m, d = world.model, mujoco.MjData(world.model)
        for _ in range(300):
            d.qpos[world.joint_qpos] = rng.uniform(-np.pi, np.pi, len(world.joint_qpos))
            mujoco.mj_kinematics(m, d)
            jump = rng.normal(0.0, 0.3, len(world.joint_qpos))
            lowered = table.radii @ np.abs(jump)
            on_bound = float((table.heights(d) - 1.25 * lowered).min())
            for scale, slack in ((1.25, 0.005), (1.25, on_bound)):
                assert table.near_fast(d, jump, scale, slack) == table.near(d, jump, scale, slack)
    assert set(verdicts) == {-1, 0, 1}


def test_ramp_steps_is_servo_steps():
    """The compiled ramp length equals `servo_steps` on 20,000 random jumps and on jumps whose
    bound lands on an integer number of steps (undecided there: numpy decides)."""
    settings = physics.PhysicsSettings(speed_limit=10.0)
    rng = np.random.default_rng(7)
    radii = np.array([1.4, 1.1, 0.8, 0.35])
    jumps = rng.normal(0.0, 0.5, (20000, 4)) * rng.choice([1e-3, 1.0], (20000, 1))
    exact = np.zeros((200, 4))
    exact[:, 0] = np.arange(1, 201) * 10.0 * 0.002 / radii[0]  # (q = k to rounding)
    undecided = 0
    for jump in np.vstack([jumps, exact]):
        steps = ramp_steps(jump, radii, 10.0, 0.002, 5)
        undecided += steps < 0
        if steps >= 0:
            assert steps == int(physics.servo_steps(jump, radii, settings))
    assert undecided >= 150


@pytest.mark.parametrize("why", ["no library", "self-check fails"])
def test_without_the_compiled_ramp_a_world_runs_the_readable_servo(why, monkeypatch):
    """The compiled ramp reaches libmujoco through the bindings' struct addresses: where the
    library is not found or the self-check on the world's model disagrees, the world runs
    `step_servo`, with the same movements."""
    compiled = make_env("mujoco-3d", seed=1)
    random = np.random.default_rng(5).uniform(-1, 1, (10, compiled.motor_dim))
    motor = np.vstack([random, GRASPS_3D[:2]])
    expected = compiled.execute_many(motor)
    assert compiled.servo.ramps
    if why == "no library":
        monkeypatch.setattr(servo, "LOADED", False)
    else:
        monkeypatch.setattr(servo.Servo, "_compiled_ramp_agrees", lambda self, world: False)
    env = make_env("mujoco-3d", seed=1)
    np.testing.assert_array_equal(env.execute_many(motor), expected)
    assert env.servo.ramps == {} and env.servo.tables
