"""A movement whose MuJoCo simulation blows up is simulated again at a finer timestep
(`MujocoEnv.finer`, macob/envs/mujoco.py): the two commands below are ones the exploration of
`mujoco-3d-contact` reached (seed 0, M-NN-AMB and F-LWLR-RGB) that diverge at h = 2 ms."""

import numpy as np
import pytest
from interrupts import interrupt_at

from macob import make_env
from macob.envs import contact as contact_env
from macob.envs.physics import PhysicsSettings, SimulationError

DIVERGING = np.array(
    [
        [-0.3475900910207444, 0.8725523993901562, 0.3280445083417626, -0.2960551503331864,
         0.6417760662658993, 0.3592423480272701, 0.6156828048844019, 0.47053047375201984,
         0.191744541560227, 0.48943401933870984, -0.5969141996356011, 0.04513960444604657,
         -0.9970897693319466, -0.7756165642531817, -0.49770477661468016],
        [0.6246688600857513, 0.7621601063126516, 0.8749660457786806, -0.8867016750494906,
         -0.9145202600213563, -0.7211145192587897, -0.8615101805191888, -0.7010132888003522,
         0.8043158472711698, -0.9088186444874025, 0.7797728909368762, 0.8183962811577514,
         0.9338284254423646, 0.876633357633542, -0.8238937285135268],
    ]
)  # fmt: skip


def test_a_diverging_movement_is_the_finer_worlds_simulation_of_it():
    noise = 0.0
    env = make_env("mujoco-3d-contact", seed=0, noise=noise)
    for m in DIVERGING:  # at h = 2 ms, on its own, each blows up
        with pytest.raises(SimulationError):
            env.simulation.run(env.targets(m[None])[0], [True] * 50)
    env.reset_rng(7)
    finer = make_env(
        "mujoco-3d-contact",
        seed=7,
        noise=noise,
        physics=PhysicsSettings(timestep=0.001, substeps=10),
    )
    got, want = env.execute_many(DIVERGING), finer.execute_many(DIVERGING)
    assert np.isfinite(got).all() and (got == want).all()
    assert env.refined_movements == 2 and finer.refined_movements == 0
    assert env.rng.random() == finer.rng.random()  # the stream goes on as the finer world's
    again = make_env("mujoco-3d-contact", seed=7, noise=noise)
    trajectory = again.trajectory(DIVERGING[0])
    assert (trajectory.sensory == want[0]).all() and again.refined_movements == 1


def test_the_finer_world_halves_the_timestep_keeps_the_control_steps_and_refines_once_less():
    env = make_env("mujoco-3d-contact", seed=0)
    finer = env.finer()
    assert finer is env.finer() and finer.refinements == env.refinements - 1 == 1
    assert finer.physics.timestep == env.physics.timestep / 2 == finer.model.opt.timestep
    assert finer.physics.substeps * finer.physics.timestep == env.physics.substeps * 0.002
    assert finer.physics.speed_limit == env.physics.speed_limit
    kp = finer.model.actuator_gainprm[finer.world.servo, 0]
    assert np.allclose(kp, 4 * env.model.actuator_gainprm[env.world.servo, 0])
    assert finer.finer().finer().refinements == -1


def test_a_movement_still_diverging_at_the_finest_timestep_raises_naming_its_command(monkeypatch):
    def diverge(self, targets, keep):
        raise SimulationError("the MuJoCo simulation blew up during a movement")

    monkeypatch.setattr(contact_env.ContactSimulation, "run", diverge)
    env = make_env("mujoco-contact", seed=0)
    m = np.full(env.motor_dim, 0.25)
    with pytest.raises(SimulationError, match=r"Motor command: \[0\.25, 0\.25"):
        env.execute(m)
    assert env.finer().finer().refinements == 0 and env.refined_movements == 0


def test_the_draws_of_a_failed_attempt_are_made_again_by_the_finer_world(monkeypatch):
    """Under stick noise: an attempt that drew from env.rng, then blew up, leaves the stream
    where the movement found it; the results and the stream after are the finer world's."""
    run = contact_env.ContactSimulation.run

    def diverge_at_2ms(self, targets, keep):
        if self.env.physics.timestep == 0.002:
            self.env.rng.standard_normal(3)
            raise SimulationError("the MuJoCo simulation blew up during a movement")
        return run(self, targets, keep)

    monkeypatch.setattr(contact_env.ContactSimulation, "run", diverge_at_2ms)
    env = make_env("mujoco-contact", seed=3, noise=0.1)
    finer = make_env(
        "mujoco-contact", seed=3, noise=0.1, physics=PhysicsSettings(timestep=0.001, substeps=10)
    )
    motor = np.random.default_rng(0).uniform(-1, 1, (20, env.motor_dim))
    assert (env.execute_many(motor) == finer.execute_many(motor)).all()
    assert env.refined_movements == 20 and env.rng.random() == finer.rng.random()


def test_a_trial_with_refined_movements_resumes_bit_identically(tmp_path, monkeypatch):
    """A trial whose movements diverge now and then (here: every one whose targets sum to a
    multiple of 5 in the sixth decimal, at h = 2 ms) is the same whole, and interrupted and
    resumed in another environment object (whose finer world is built anew)."""
    from macob import explore, load_trial
    from macob.exploration.trial import TrialInterrupted

    run, finer_runs = contact_env.ContactSimulation.run, []

    def sometimes_diverge(self, targets, keep):
        if self.env.physics.timestep == 0.002 and int(np.abs(targets).sum() * 1e6) % 5 == 0:
            raise SimulationError("the MuJoCo simulation blew up during a movement")
        if self.env.physics.timestep == 0.001:
            finer_runs.append(1)
        return run(self, targets, keep)

    monkeypatch.setattr(contact_env.ContactSimulation, "run", sometimes_diverge)
    settings = dict(arch="M-NN-AMB", iterations=120, seed=1, checkpoint_every=50)
    whole = explore(env="mujoco-contact", noise=0.1, out=tmp_path / "whole", **settings)
    assert len(finer_runs) > 10
    env = make_env("mujoco-contact", noise=0.1)
    interrupt_at(env, 71, monkeypatch)
    with pytest.raises(TrialInterrupted):
        explore(env=env, out=tmp_path / "cut", **settings)
    assert load_trial(tmp_path / "cut").iterations == 70
    resumed = explore(env="mujoco-contact", noise=0.1, out=tmp_path / "cut", **settings)
    for name in ("motor", "sensory", "module_index", "goals", "interests"):
        np.testing.assert_array_equal(getattr(whole, name), getattr(resumed, name), err_msg=name)


def test_a_diverging_movement_renders_as_the_finer_world_simulates_it():
    from test_docs import rendering_available

    if not rendering_available():
        pytest.skip("no headless OpenGL here")
    env = make_env("mujoco-3d-contact", seed=0)
    finer = make_env(
        "mujoco-3d-contact", seed=0, physics=PhysicsSettings(timestep=0.001, substeps=10)
    )
    frames = env.render_frames(DIVERGING[1], size=(48, 48))
    assert (
        frames.shape == (50, 48, 48, 3)
        and (frames == finer.render_frames(DIVERGING[1], size=(48, 48))).all()
    )
    assert env.rng.random() == finer.rng.random()


def test_a_refined_movement_prints_nothing_and_leaves_no_mujoco_log(tmp_path, monkeypatch, capfd):
    import mujoco

    monkeypatch.chdir(tmp_path)
    env = make_env("mujoco-3d-contact", seed=0)
    mine = []

    def handler(message):
        mine.append(message)

    mujoco.set_mju_user_warning(handler)  # a user's handler, set back after each movement
    try:
        env.execute_many(DIVERGING)
        assert mujoco.get_mju_user_warning() is handler
    finally:
        mujoco.set_mju_user_warning(None)
    assert env.refined_movements == 2 and mine == []
    assert capfd.readouterr() == ("", "") and list(tmp_path.iterdir()) == []
    world = env.world  # outside a movement MuJoCo's default printer is back
    world.data.qvel[:] = 1e20
    mujoco.mj_step(world.model, world.data)
    assert "Nan, Inf or huge value in QVEL" in capfd.readouterr().err
    assert (tmp_path / "MUJOCO_LOG.TXT").exists()
