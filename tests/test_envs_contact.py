"""The contact-physics worlds ("mujoco-contact", "mujoco-3d-contact"): pushing, the magnet,
hook-and-loop sticking, energy, stability on extreme commands, determinism and shapes."""

import pickle
from pathlib import Path

import mujoco
import numpy as np
import pytest

from macob import make_env
from macob.conditions import load_study
from macob.dmp import N_STEPS
from macob.envs import contact as contact_env
from macob.envs import physics, ramp
from macob.envs.contact import CONTACT_3D, Contact3DEnv, ContactEnv
from macob.envs.mujoco import SimulationError
from macob.envs.physics import scene_numeric
from macob.envs.probe import moved, tool_commands

ITEMS = (
    "stick1",
    "stick2",
    "magnetic1",
    "magnetic2",
    "magnetic3",
    "hookloop1",
    "hookloop2",
    "hookloop3",
)  # the columns of `moved`
REST = np.r_[np.zeros(3), 1.0]  # arm at rest, gripper open


def readable_servo(monkeypatch) -> None:
    """Run the speed-limited control steps by `step_servo` (Python per physics step, so a
    patched `mujoco.mj_step` sees every step) instead of the compiled ramp; the two are
    bit-identical (tests/test_envs_ramp.py)."""

    def step(self, plan, radii, reach, first=0, last=None):
        physics.step_servo(
            self.model, self.data, self.servo, self.joint_qpos, plan, radii, reach, first, last
        )

    monkeypatch.setattr(ramp.Ramp, "step", step)


# 3-D commands that grasp a stick (found by random babbling through mujoco-3d-contact)
GRASPS_3D = np.array(
    [
        [
            0.018992,
            0.021778,
            0.506060,
            -0.704156,
            0.639253,
            0.366574,
            0.574194,
            -0.616767,
            0.604728,
            -0.617352,
            -0.836895,
            0.710454,
            0.722567,
            0.753074,
            -0.056181,
        ],
        [
            0.423289,
            0.744072,
            -0.456435,
            0.329937,
            0.852289,
            -0.910542,
            0.641649,
            -0.526154,
            0.602226,
            0.284839,
            0.603089,
            -0.198010,
            -0.099568,
            0.848595,
            -0.857533,
        ],
        [
            -0.736467,
            -0.256446,
            -0.137866,
            0.906000,
            0.368608,
            0.421918,
            0.999582,
            -0.546443,
            0.207053,
            -0.784677,
            -0.675007,
            0.392256,
            0.651967,
            0.271595,
            0.159566,
        ],
        [
            0.733239,
            -0.490814,
            -0.250490,
            -0.045303,
            -0.904564,
            -0.961539,
            0.138198,
            0.000474,
            0.258927,
            0.756831,
            -0.723339,
            0.791962,
            -0.580786,
            0.845358,
            -0.682798,
        ],
        [
            -0.637413,
            0.314856,
            -0.119871,
            -0.350990,
            -0.794358,
            0.975389,
            0.186774,
            -0.113406,
            0.173737,
            -0.093370,
            0.578536,
            0.732253,
            -0.395749,
            0.861257,
            -0.409536,
        ],
        [
            0.990000,
            0.336395,
            -0.324755,
            -0.742554,
            -0.367158,
            0.873765,
            0.135706,
            -0.350945,
            0.664218,
            -0.160698,
            0.393512,
            0.986399,
            0.330215,
            0.459290,
            -0.432589,
        ],
        [
            -0.576324,
            -0.738501,
            -0.447595,
            -0.358202,
            0.418465,
            0.822783,
            -0.507777,
            0.136192,
            0.452443,
            -0.494062,
            -0.023714,
            0.790639,
            0.493764,
            -0.243530,
            -0.102298,
        ],
        [
            -0.996169,
            0.902527,
            0.828197,
            0.275840,
            0.939555,
            -0.892720,
            -0.501531,
            -0.802019,
            0.468284,
            0.791890,
            0.912055,
            0.241331,
            -0.179371,
            -0.759867,
            -0.612975,
        ],
    ]
)


def extreme_commands(n_motor: int, seed: int = 0) -> np.ndarray:
    """637 commands (n_motor >= 12): all +1, all -1, the two alternating sign patterns, each
    axis at +1 and -1 alone, random corners of the cube (133 - 2 n_motor) and 500 uniform
    ones."""
    ones = np.ones(n_motor)
    alternating = np.where(np.arange(n_motor) % 2 == 0, 1.0, -1.0)
    rng = np.random.default_rng(seed)
    return np.vstack(
        [
            ones,
            -ones,
            alternating,
            -alternating,
            np.eye(n_motor),
            -np.eye(n_motor),
            rng.choice([-1.0, 1.0], (133 - 2 * n_motor, n_motor)),
            rng.uniform(-1, 1, (500, n_motor)),
        ]
    )


@pytest.fixture(scope="module")
def env():
    return make_env("mujoco-contact", seed=0)


@pytest.fixture(scope="module")
def tools():
    """Tool-using commands (found through the reference env) and their contact outcomes."""
    _, motor = tool_commands(0, 60, 0)
    env = make_env("mujoco-contact", seed=0)
    return motor, moved(env, env.execute_many(motor))


def slide_axes(env, name: str) -> np.ndarray:
    """(2, 2): world displacement -> the values of a body's x and y slides (its own frame)."""
    axes = np.array([env.data.joint(f"{name}_{c}").xaxis[:2] for c in "xy"]).T
    return np.linalg.inv(axes)


def place_stick(env, name: str, end, yaw: float = 0.0, velocity=(0.0, 0.0)):
    """Move a free stick (slides, yaw hinge) so that its end is at `end` (2,), turned by yaw
    from its rest angle, sliding at `velocity` (2,, m/s)."""
    d = env.data
    d.joint(f"{name}_yaw").qpos = yaw
    mujoco.mj_kinematics(env.model, d)
    shift = slide_axes(env, name) @ (np.asarray(end) - d.site(f"{name}_end").xpos[:2])
    speed = slide_axes(env, name) @ np.asarray(velocity)
    for k, c in enumerate("xy"):
        d.joint(f"{name}_{c}").qpos += shift[k]
        d.joint(f"{name}_{c}").qvel = speed[k]
    mujoco.mj_kinematics(env.model, d)


def position(env, body: str) -> np.ndarray:
    return env.data.body(body).xpos[:2].copy()


def test_layout_and_record(env):
    """The contact worlds keep the rule-based worlds' motor space and sensory layout; their
    record adds the magnet's settings; the world's old class name still builds it."""
    assert env.layout == make_env("mujoco").layout
    assert make_env("mujoco-3d-contact").layout == make_env("mujoco-3d").layout
    assert env.config()["magnet_range"] == 0.15 and env.config()["magnet_force"] == 0.5
    assert ContactEnv(seed=0).config() == env.config() and Contact3DEnv is CONTACT_3D
    with pytest.raises(ValueError, match="2-D"):
        ContactEnv(scene="tool_arm_3d")


@pytest.mark.parametrize("name", ["mujoco-contact", "mujoco-3d-contact"])
def test_extreme_commands_do_not_blow_up(name):
    env = make_env(name, seed=0)
    motor = extreme_commands(env.motor_dim)
    assert motor.shape == (637, env.motor_dim)
    s = env.execute_many(motor)
    assert np.isfinite(s).all() and (np.abs(s) <= env.layout.bound).all()


def test_tools_move_objects_through_physics(tools):
    motor, events = tools
    stick1, stick2 = events[:, 0], events[:, 1]
    magnetic, hookloop = events[:, 2:5].any(axis=1), events[:, 5:8].any(axis=1)
    assert (stick1 & magnetic).sum() >= 3 and (stick2 & hookloop).sum() >= 3
    # pushing: a magnetic object moved by the hook-and-loop stick alone (no magnet nearby, and
    # no constraint joins a magnetic object to anything)
    assert (stick2 & ~stick1 & magnetic).sum() >= 2


def test_no_attachment_can_hold_a_magnetic_object(env):
    m = env.model
    for name in ("magnetic1", "magnetic2", "magnetic3"):
        body = m.body(name).id
        assert not ((m.eq_obj1id == body) | (m.eq_obj2id == body)).any()


def test_stick_pushes_an_object(env):
    """The hook-and-loop stick, thrown at magnetic1, pushes it: it moves, nothing sticks."""
    env.simulation.reset_physics()
    # the end below magnetic1, the stick pointing up and moving up
    place_stick(env, "stick2", (-0.3, 1.02), yaw=np.pi / 4, velocity=(0.0, 3.0))
    start = position(env, "magnetic1")
    for _ in range(20):
        env.simulation.control_step(REST)
    assert position(env, "magnetic1")[1] > start[1] + 0.02
    assert not env.simulation.rules.stuck.any() and not env.data.eq_active.any()


def test_magnet_pulls_a_magnetic_object_to_the_stick_end(env):
    env.simulation.reset_physics()
    place_stick(env, "stick1", (-0.3, 1.0))  # 0.1 below magnetic1, within magnet_range
    for _ in range(30):
        env.simulation.control_step(REST)
    end = env.data.site("stick1_end").xpos[:2]
    gap = np.linalg.norm(position(env, "magnetic1") - end)
    assert 0.06 < gap < 0.067  # touching the tip: box half-size 0.04 + tip radius 0.025
    assert position(env, "magnetic1")[1] < 1.09  # (the stick moved too)
    assert env.simulation.rules.pulling


def test_hookloop_object_ignores_the_magnet(env):
    env.simulation.reset_physics()
    place_stick(env, "stick1", (0.3, 1.0))  # 0.1 below hookloop1
    for _ in range(30):
        env.simulation.control_step(REST)
    np.testing.assert_array_equal(position(env, "hookloop1"), [0.3, 1.1])
    assert not env.simulation.rules.pulling


def test_hookloop_object_sticks_on_contact(env):
    env.simulation.reset_physics()
    place_stick(env, "stick2", (0.3, 1.02), yaw=np.pi / 4, velocity=(0.0, 2.0))
    for _ in range(20):
        env.simulation.control_step(REST)
    assert env.simulation.rules.stuck.tolist() == [True, False, False]
    place_stick(
        env, "stick2", env.data.site("stick2_end").xpos[:2], yaw=np.pi / 4, velocity=(0.0, -5.0)
    )  # pull the stick back: the object follows
    gap = env.data.site("stick2_end").xpos[:2] - position(env, "hookloop1")
    for _ in range(20):
        env.simulation.control_step(REST)
    assert position(env, "hookloop1")[1] < 1.06
    np.testing.assert_allclose(
        env.data.site("stick2_end").xpos[:2] - position(env, "hookloop1"), gap, atol=2e-3
    )


def kinetic_energy(env) -> float:
    m, d = env.model, env.data
    mv = np.empty(m.nv)
    mujoco.mj_mulM(m, d, mv, d.qvel)
    return 0.5 * float(d.qvel @ mv)


def test_energy_does_not_grow_without_actuation(env):
    """Sticks and objects thrown at each other and at the statics: the kinetic energy never
    exceeds its start (no magnet in range, the arm held still)."""
    env.simulation.reset_physics()
    rng = np.random.default_rng(0)
    place_stick(env, "stick2", (0.0, 1.3), yaw=np.pi / 4)
    d = env.data
    items = [f"{n}_{c}" for n in ITEMS[1:] for c in "xy"]
    for joint in items:
        d.joint(joint).qvel = rng.uniform(-3, 3)
    mujoco.mj_forward(env.model, d)
    start = kinetic_energy(env)
    energies = []
    for _ in range(50):
        env.simulation.control_step(REST)
        energies.append(kinetic_energy(env))
    assert max(energies) <= start * (1 + 1e-9)
    assert energies[-1] < 0.05 * start
    assert env.data.ncon or env.simulation.rules.stuck.any() or max(energies) < start


def test_blow_up_raises(env, monkeypatch):
    real_step = mujoco.mj_step

    def exploding_step(model, data, nstep=1):
        real_step(model, data, nstep)
        data.qvel[-1] = np.nan

    _, motor = tool_commands(0, 3, 0)
    monkeypatch.setattr(contact_env.mujoco, "mj_step", exploding_step)
    with pytest.raises(SimulationError, match="blew up.*Motor command"):
        env.execute(motor[0])
    monkeypatch.undo()
    assert np.isfinite(env.execute(motor[0])).all()


def test_3d_magnet_pulls_an_object_along_the_table():
    env = make_env("mujoco-3d-contact", seed=0)
    env.simulation.reset_physics()
    d = env.data
    mujoco.mj_kinematics(env.model, d)
    axes = np.array([d.joint(f"stick1_{c}").xaxis for c in "xyz"]).T
    target = d.body("magnetic1").xpos + np.array([0.1, 0.0, 0.0])
    shift = np.linalg.solve(axes, target - d.site("stick1_end").xpos)
    for k, c in enumerate("xyz"):
        d.joint(f"stick1_{c}").qpos += shift[k]
    mujoco.mj_kinematics(env.model, d)
    for _ in range(30):
        env.simulation.control_step(np.r_[np.zeros(4), 1.0])
    gap = d.site("stick1_end").xpos - d.body("magnetic1").xpos
    assert np.linalg.norm(gap) < 0.06  # touching: box half-size 0.04 + tip radius 0.015
    assert d.body("magnetic1").xpos[0] > -1.14
    np.testing.assert_allclose(d.body("hookloop1").xpos, [1.15, 0.0, 0.0], atol=1e-5)


def test_pickled_rules_act_on_the_copy():
    """Worker processes get pickled envs: the copy's rules act on the copy's model and data
    (the same results: the contract test)."""
    copy = pickle.loads(pickle.dumps(make_env("mujoco-contact", seed=2)))
    assert copy.simulation.rules.data is copy.data and copy.world.data is copy.data
    assert copy.simulation.env is copy


def without_animals(layout, s: np.ndarray) -> np.ndarray:
    keep = np.ones(layout.dim, dtype=bool)
    for name in ("cat", "dog"):
        keep[layout.slice(name)] = False
    return s[:, keep]


@pytest.mark.parametrize("name", ["mujoco-contact", "mujoco-3d-contact"])
def test_a_movement_does_not_depend_on_the_ones_before(name, tools):
    """The same commands in reverse order give the same outcomes (the animals aside: they
    walk from the random stream): no warm start or sleep state leaks between movements."""
    env = make_env(name, seed=0)
    if env.motor_dim == 12:
        motor = np.vstack([tools[0][:20], np.random.default_rng(5).uniform(-1, 1, (10, 12))])
    else:
        motor = np.vstack([GRASPS_3D, np.random.default_rng(5).uniform(-1, 1, (10, 15))])
    forward = env.execute_many(motor)
    backward = make_env(name, seed=0).execute_many(motor[::-1])[::-1]
    assert moved(env, forward).any()
    np.testing.assert_array_equal(
        without_animals(env.layout, forward), without_animals(env.layout, backward)
    )


@pytest.mark.parametrize("name", ["mujoco-contact", "mujoco-3d-contact"])
def test_the_arm_only_prefix_is_the_contact_model(name):
    """Movements that grasp nothing end on the arm-only model; the whole contact model moves
    the arm the same, to rounding."""
    env = make_env(name, seed=0)
    assert env.model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_ISLAND == 0
    assert len(env.world.fingers) == len(env.arm_world.fingers) == 0  # (frozen fingers)
    keep = [True] * N_STEPS
    fast = 0
    for m in np.random.default_rng(2).uniform(-1, 1, (20, env.motor_dim)):
        targets = env.targets(m[None])[0]
        before = env.fast_movements
        hand, moved_items, _, joints = env._run(targets, record=True)
        if env.fast_movements == before:
            continue
        fast += 1
        full_hand, full_moved, _, full_joints = env.simulation.run_contact(targets, keep)
        assert moved_items == full_moved == {}
        np.testing.assert_allclose(hand, full_hand, rtol=0, atol=1e-12)
        np.testing.assert_allclose(joints, full_joints, rtol=0, atol=1e-12)
    assert fast >= 15


@pytest.mark.parametrize("name", ["mujoco-contact", "mujoco-3d-contact"])
def test_the_finger_boxes_stay_on_the_hand(name, tools):
    """The hand's colliding boxes keep their place on the last link through violent movements
    (simulated on slide joints, they were flung up to 1.9 m away, into objects)."""
    env = make_env(name, seed=0)
    m, d = env.model, env.data
    boxes = [g for g in range(m.ngeom) if m.geom_contype[g] == 4]
    assert [m.geom(g).name for g in boxes] == ["finger_left", "finger_right"]
    motor = tools[0][:10] if env.motor_dim == 12 else GRASPS_3D
    motor = np.vstack([motor, np.random.default_rng(7).uniform(-1, 1, (10, env.motor_dim))])
    gaps = []
    for command in motor:
        log: list = []
        env.simulation.run_contact(env.targets(command[None])[0], [True] * N_STEPS, env.walk(), log)
        for qpos, _ in log:
            d.qpos[:] = qpos
            mujoco.mj_kinematics(m, d)
            gaps.append(np.linalg.norm(d.geom_xpos[boxes] - d.site_xpos[env.world.hand], axis=1))
    gaps = np.array(gaps)
    np.testing.assert_allclose(gaps, np.broadcast_to(gaps[0], gaps.shape), rtol=0, atol=1e-9)


def flung(env, motor: np.ndarray) -> tuple[int, int]:
    """(commands that moved an object, those that left one at the sensory bound: flung out of
    the box), contact.md's measure (experiments/contact_moved.py)."""
    s = env.execute_many(motor)
    objects = np.concatenate(
        [np.arange(env.layout.dim)[env.layout.slice(o.name)] for o in env.scene.objects]
    )
    rest, values = env.execute(np.zeros(env.motor_dim))[objects], s[:, objects]
    changed = values != rest
    at_bound = (np.abs(values) >= env.layout.bound) & changed
    return int(changed.any(axis=1).sum()), int(at_bound.any(axis=1).sum())


def test_tools_do_not_fling_objects():
    """Objects move because a tool pushes, pulls or holds them: of the tool-using commands that
    move an object, fewer than 2 % leave one at the sensory bound. Without the speed limit (the
    stiff servo covering a DMP jump of up to pi in one 2 ms physics step) 7 of 44 did."""
    _, motor = tool_commands(0, 150, 0)
    env = make_env("mujoco-contact", seed=0)
    assert env.physics.speed_limit == 10.0
    moved_objects, thrown = flung(env, motor)
    assert moved_objects >= 30 and thrown / moved_objects < 0.02, (moved_objects, thrown)


@pytest.mark.parametrize("name", ["mujoco-contact", "mujoco-3d-contact"])
def test_nothing_held_outruns_the_speed_limit(name, tools, monkeypatch):
    """From the first grasp on, the hand and a held stick's end move at most the scene's
    speed_limit (10 m/s, plus the servo's 20 %) per physics step."""
    env = make_env(name, seed=0)
    m, d, world = env.model, env.data, env.world
    limit = scene_numeric(m, "speed_limit") * env.physics.timestep
    real_step, steps = mujoco.mj_step, []

    def recording_step(model, data, nstep=1):
        for _ in range(nstep):
            real_step(model, data)
            if model is m and world.grasped.any():
                mujoco.mj_kinematics(m, d)
                ends = [d.site_xpos[world.stick_ends[k]].copy() for k in np.flatnonzero(world.held)]
                steps.append(np.vstack([d.site_xpos[world.hand]] + ends)[:2].copy())
            else:
                steps.append(None)

    motor = tools[0][:20] if env.motor_dim == 12 else GRASPS_3D
    readable_servo(monkeypatch)
    monkeypatch.setattr(contact_env.mujoco, "mj_step", recording_step)
    fastest = []
    for command in motor:
        steps.clear()
        env.simulation.run_contact(env.targets(command[None])[0], [True] * N_STEPS)
        for a, b in zip(steps, steps[1:], strict=False):
            if a is not None and b is not None and len(a) == len(b):
                fastest.append(np.linalg.norm(b - a, axis=1).max())
    assert len(fastest) > 1000
    assert max(fastest) <= 1.2 * limit, max(fastest) / limit


def test_the_contact_study_file():
    study = load_study(Path(__file__).parents[1] / "experiments" / "contact.toml")
    assert len(study.conditions) == 7 and len(study.trials()) == 21
    assert {(c.env, c.iterations, c.trials, c.noise) for c in study.conditions} == {
        ("mujoco-contact", 20000, 3, 0.0)
    }


@pytest.mark.parametrize(
    "file, env, seed",
    [("tool3d-100k.toml", "mujoco-3d", 3), ("contact-100k.toml", "mujoco-contact", 4)],
)
def test_the_100k_study_files(file, env, seed):
    """Issue #27's long studies: 7 architectures x 10 trials x 100,000 iterations, no noise,
    evaluated like the MuJoCo tenth, with a study seed and trial seeds no other committed study
    uses."""
    experiments = Path(__file__).parents[1] / "experiments"
    study = load_study(experiments / file)
    assert study.seed == seed and len(study.conditions) == 7 and len(study.trials()) == 70
    assert {(c.env, c.iterations, c.trials, c.noise, c.dmp) for c in study.conditions} == {
        (env, 100000, 10, 0.0, "G")
    }
    tenth = load_study(experiments / "mujoco-tenth.toml")
    assert study.evaluation == tenth.evaluation and study.evaluation.goals == 1000
    twins = {"contact-100k.toml": "contact-100k-rules.toml"}  # the same seeds, by design
    others = [
        load_study(f) for f in experiments.glob("*.toml") if f.name not in (file, twins.get(file))
    ]
    assert seed not in {other.seed for other in others}
    taken = {t.seed for other in others for t in other.trials()}
    assert not taken & {t.seed for t in study.trials()}


def test_the_contact_studys_rule_based_twin_runs_its_trials_in_the_rules_world():
    """contact-100k-rules: contact-100k's conditions, trial seeds and evaluation in "mujoco", so
    that `macob compare --paired` tests the contact physics trial by trial."""
    experiments = Path(__file__).parents[1] / "experiments"
    contact = load_study(experiments / "contact-100k.toml")
    twin = load_study(experiments / "contact-100k-rules.toml")
    assert [(t.condition.name, t.index, t.seed) for t in twin.trials()] == [
        (t.condition.name, t.index, t.seed) for t in contact.trials()
    ]
    assert {c.env for c in twin.conditions} == {"mujoco"}
    assert twin.evaluation == contact.evaluation
    fields = ("arch", "noise", "iterations", "trials", "dmp", "interest_form", "sigma_ratio")
    for a, b in zip(twin.conditions, contact.conditions, strict=True):
        assert [getattr(a, f) for f in fields] == [getattr(b, f) for f in fields]


def test_a_pairs_trials_are_one_trial_until_its_first_grasp(tmp_path):
    """The same seed in "mujoco" and "mujoco-contact": every movement before the first that
    grasps a stick is the same, bit for bit (both run the arm-only model), then they part."""
    from macob import explore

    trials = [
        explore(arch="RmB", env=name, iterations=300, seed=11, out=tmp_path / name)
        for name in ("mujoco", "mujoco-contact")
    ]
    env = make_env("mujoco", seed=0)
    sticks = np.concatenate(
        [np.arange(env.layout.dim)[env.layout.slice(s)] for s in ("stick1", "stick2")]
    )
    rest = env.execute(np.zeros(env.motor_dim))[sticks]
    grasps = [np.flatnonzero((t.sensory[:, sticks] != rest).any(axis=1)) for t in trials]
    first = min(g[0] for g in grasps)
    assert 0 < first < 250
    np.testing.assert_array_equal(trials[0].motor[: first + 1], trials[1].motor[: first + 1])
    np.testing.assert_array_equal(trials[0].sensory[:first], trials[1].sensory[:first])
    assert (trials[0].sensory[first] != trials[1].sensory[first]).any()
