import numpy as np
import pytest

from macob import make_env
from macob.envs.base import wrap
from macob.envs.probe import moved, tool_commands, tool_items

CONSTANT = ["cat", "dog", "magnetic2", "magnetic3", "hookloop2", "hookloop3"]
M = np.array([0.5, -0.3, 0.2, 0.1, -0.7, 0.9, 0.0, -0.2, 0.3, -0.4, 0.8, -0.1])
REST = {
    "hand": [0, 0, 0, 1, 1, 1, 1, 1, 1],
    "stick1": [-1.103553] * 3 + [0.603553] * 3,
    "stick2": [1.103553] * 3 + [0.603553] * 3,
    "magnetic1": [-0.3] * 3 + [1.1] * 3,
    "magnetic2": [-0.5] * 3 + [1.5] * 3,
    "magnetic3": [-0.3] * 3 + [1.5] * 3,
    "hookloop1": [0.3] * 3 + [1.1] * 3,
    "hookloop2": [0.3] * 3 + [1.5] * 3,
    "hookloop3": [0.5] * 3 + [1.5] * 3,
    "static1": [-0.7] * 3 + [1.1] * 3,
    "static2": [-0.5] * 3 + [1.1] * 3,
    "static3": [0.5] * 3 + [1.1] * 3,
    "static4": [0.7] * 3 + [1.1] * 3,
}


def mask(layout, names):
    keep = np.ones(layout.dim, dtype=bool)
    for name in names:
        keep[layout.slice(name)] = False
    return keep


@pytest.fixture
def env():
    return make_env("reference", seed=0)


def random_grasps(env, n=40000, seed=1):
    """Random commands that moved a stick, found by babbling through the env."""
    motor = np.random.default_rng(seed).uniform(-1, 1, (n, 12))
    s = env.execute_many(motor)
    rest = env.execute(np.zeros(12))
    moved = (s[:, 9:21] != rest[9:21]).any(axis=1)
    return motor[moved], s[moved]


def test_golden_cases(golden):
    motor, expected = golden
    env = make_env("reference", dmp="B")
    keep = mask(env.layout, CONSTANT)
    np.testing.assert_allclose(
        env.execute_many(motor)[:, keep], expected[:, keep], atol=1e-9, rtol=0
    )
    for m, s in zip(motor, expected, strict=True):
        np.testing.assert_allclose(env.execute(m)[keep], s[keep], atol=1e-9, rtol=0)


def test_rest_pose(env):
    s = env.execute(np.zeros(12))
    for name, values in REST.items():
        np.testing.assert_allclose(s[env.layout.slice(name)], values, atol=1e-6)
    np.testing.assert_allclose(s[:9], REST["hand"], atol=1e-15)


def test_spec_hand_vectors():
    for variant, hand in {
        "A": [-0.301370, -0.296163, -0.272911, -0.942447, 0.485931, 0.481900, -1, -1, -1],
        "G": [-0.224574, -0.096638, -0.186784, -0.812055, 0.557563, 0.519571, -1, -1, -1],
    }.items():
        s = make_env("reference", dmp=variant).execute(M)
        np.testing.assert_allclose(s[:9], hand, atol=1e-6)
        for name in REST:
            if name != "hand":
                np.testing.assert_allclose(s[make_env().layout.slice(name)], REST[name], atol=1e-6)


def test_spec_magnetic_move_variant_a():
    m = [
        0.523076,
        -0.761429,
        0.949626,
        -0.054701,
        0.158783,
        -0.828944,
        0.495456,
        -0.826074,
        0.766470,
        -0.694239,
        0.407006,
        0.346483,
    ]
    s = make_env("reference", dmp="A").execute(m)
    np.testing.assert_allclose(
        s[:9], [0.267459, -0.200243, -0.321725, -0.140663, 0.618402, 0.467025, 1, -1, 1], atol=2e-6
    )
    stick1 = [-1.103553, 0.158511, 0.001884, 0.603553, 0.966677, 0.948817]
    np.testing.assert_allclose(s[9:15], stick1, atol=2e-6)
    # The object stays at the dropped stick's end after the release (gripper open at sample 3).
    np.testing.assert_allclose(
        s[21:27], [-0.3, 0.158511, 0.001884, 1.1, 0.966677, 0.948817], atol=2e-6
    )
    np.testing.assert_allclose(s[15:21], REST["stick2"], atol=1e-6)
    np.testing.assert_allclose(s[39:45], REST["hookloop1"], atol=1e-6)


def test_spec_hookloop_move_variant_a():
    m = [
        -0.783467,
        -0.573403,
        -0.416224,
        0.911610,
        0.217044,
        -0.740103,
        0.938901,
        0.288798,
        0.177666,
        0.076655,
        -0.045351,
        -0.695373,
    ]
    s = make_env("reference", dmp="A").execute(m)
    np.testing.assert_allclose(
        s[15:21], [1.103553, 0.909967, -0.023849, 0.603553, 0.748349, 1.341624], atol=2e-6
    )
    np.testing.assert_allclose(s[39:45], [0.3, 0.3, -0.023849, 1.1, 1.1, 1.341624], atol=2e-6)


def test_spec_magnetic_move_variant_g(env):
    m = [
        0.524802,
        -0.275876,
        0.053444,
        -0.664534,
        -0.016778,
        -0.031980,
        0.483954,
        -0.362437,
        -0.318826,
        -0.422209,
        0.335514,
        -0.794189,
    ]
    s = env.execute(m)
    np.testing.assert_allclose(
        s[9:15], [-1.103553, -0.149761, 0.631047, 0.603553, -0.624349, -0.801472], atol=2e-6
    )
    np.testing.assert_array_equal(s[[22, 23, 25, 26]], s[[10, 11, 13, 14]])


def test_closed_gripper_from_step_one_never_grasps(env):
    """Grasping commands with their gripper DMP forced closed from step 1 never move a stick."""
    motor, _ = random_grasps(env)
    assert len(motor) > 50
    closed = motor.copy()
    closed[:, 6:8] = -1.0
    closed[:, 11] = -1.0
    assert (env.targets(closed)[..., 3] < 0).all()
    s = env.execute_many(closed)
    rest = env.execute(np.zeros(12))
    np.testing.assert_array_equal(s[:, 9:57], np.broadcast_to(rest[9:57], (len(s), 48)))


def test_kinds_and_unreachable_objects(env):
    """Magnetic objects follow only stick 1, hook-and-loop only stick 2; tolerance 0 never."""
    _, s = random_grasps(env, n=100000)
    rest = env.execute(np.zeros(12))
    lay = env.layout

    def moved(name):
        return (lay.project(s, name) != lay.project(rest, name)).any(axis=1)

    assert moved("magnetic1").any() and moved("hookloop1").any()
    assert not (moved("magnetic1") & ~moved("stick1")).any()
    assert not (moved("hookloop1") & ~moved("stick2")).any()
    for name in [
        "magnetic2",
        "magnetic3",
        "hookloop2",
        "hookloop3",
        "static1",
        "static2",
        "static3",
        "static4",
    ]:
        assert not moved(name).any(), name
    # An object reached by the magnetic stick alone never moves a hook-and-loop object.
    only_magnetic = moved("stick1") & ~moved("stick2")
    assert only_magnetic.any() and not moved("hookloop1")[only_magnetic].any()


def test_grasp_release_regrasp_rules(env):
    """Event by event: grasp on closing near the handle, follow, release keeps the pose, regrasp."""
    stick = env.scene.sticks[0]
    steps = 50
    hand = np.tile(stick.handle + [0.1, 0.0], (steps, 1))
    hand[5:12] += np.linspace(0, 0.3, 7)[:, None] * [0, 1]
    hand[12:] = hand[11] + [0.05, 0.0]
    angle = np.full(steps, 0.3)
    angle[11] = 0.4
    state = np.ones(steps)
    state[5:12] = -1  # closes at 5 (grasp), opens at 12 (release)
    state[20:] = -1  # closes at 20 near the new handle (regrasp)
    previous = np.r_[0.0, state[:-1]]
    change = (previous - state) / 2
    handle, stick_angle = env._stick_track(stick, hand, angle, change)
    np.testing.assert_array_equal(handle[:5], np.tile(stick.handle, (5, 1)))
    assert np.all(stick_angle[:5] == stick.angle)
    np.testing.assert_array_equal(handle[5:12], hand[5:12])
    np.testing.assert_allclose(stick_angle[5:12], wrap(angle[5:12]))
    # Released on opening at step 12: keeps the pose of step 11 until the regrasp at 20.
    np.testing.assert_array_equal(handle[12:20], np.tile(hand[11], (8, 1)))
    assert np.all(stick_angle[12:20] == wrap(0.4))
    np.testing.assert_array_equal(handle[20:], hand[20:])


def test_no_grasp_beyond_tolerance(env):
    stick = env.scene.sticks[0]
    hand = np.tile(stick.handle + [0.25, 0.0], (50, 1))
    state = np.r_[np.ones(5), -np.ones(45)]
    change = (np.r_[0.0, state[:-1]] - state) / 2
    handle, _ = env._stick_track(stick, hand, np.zeros(50), change)
    np.testing.assert_array_equal(handle, np.tile(stick.handle, (50, 1)))


def test_caught_object_stays_with_tip_after_release(env):
    motor, s = random_grasps(env, n=100000)
    lay = env.layout
    rest = env.execute(np.zeros(12))
    caught = (lay.project(s, "magnetic1") != lay.project(rest, "magnetic1")).any(axis=1)
    released = caught & (s[:, 8] == 1)  # gripper open at the last sample
    assert released.any()
    for m in motor[released][:5]:
        traj = env.trajectory(m)
        tip, obj = traj.positions["stick1"], traj.positions["magnetic1"]
        first = np.argmax((obj != env.scene.objects[0].position).any(axis=1))
        np.testing.assert_array_equal(obj[first:], tip[first:])
        assert traj.gripper[-1] == 1


def test_noise_changes_only_stick_and_object_dims():
    quiet = make_env("reference", seed=5)
    motor, _ = random_grasps(quiet)
    noisy = make_env("reference", noise=0.1, seed=5)
    a, b = quiet.execute_many(motor), noisy.execute_many(motor)
    lay = quiet.layout
    fixed = mask(
        lay,
        [
            "stick1",
            "stick2",
            "magnetic1",
            "magnetic2",
            "magnetic3",
            "hookloop1",
            "hookloop2",
            "hookloop3",
            "cat",
            "dog",
        ],
    )
    np.testing.assert_array_equal(a[:, fixed], b[:, fixed])
    assert (a[:, 9:21] != b[:, 9:21]).any(axis=1).mean() > 0.9


def test_animals_random_walk_statistics():
    env = make_env("reference", seed=0)
    s = env.execute_many(np.zeros((20000, 12)))
    cat = env.layout.project(s, "cat")
    # x at samples 15, 32, 49: std 0.01 * sqrt(16), sqrt(33), sqrt(50), around -0.1.
    np.testing.assert_allclose(cat[:, :3].mean(axis=0), -0.1, atol=2e-3)
    np.testing.assert_allclose(cat[:, :3].std(axis=0), 0.01 * np.sqrt([16, 33, 50]), rtol=0.03)


def test_batched_and_trajectory_agree(env):
    motor, _ = random_grasps(env)
    motor = np.vstack([motor[:20], np.random.default_rng(9).uniform(-1, 1, (20, 12))])
    keep = mask(env.layout, ["cat", "dog"])
    batch = env.execute_many(motor)
    for m, s in zip(motor, batch, strict=True):
        np.testing.assert_allclose(env.execute(m)[keep], s[keep], atol=1e-13, rtol=0)
        traj = env.trajectory(m)
        np.testing.assert_allclose(traj.sensory[keep], s[keep], atol=1e-13, rtol=0)
        assert traj.positions["hand"].shape == (50, 2)
        assert list(traj.positions) == list(env.layout.names)


def test_interface_dims(env):
    assert env.motor_dim == 12 and env.sensory_dim == 93
    assert env.layout.dim == 93


def test_probe_finds_tool_commands_and_what_they_moved():
    random, tool = tool_commands(n_random=5, n_tool=9, seed=3)
    assert random.shape == (5, 12) and tool.shape == (9, 12)
    env = make_env("reference", seed=0)
    assert tool_items(env) == (
        "stick1",
        "stick2",
        "magnetic1",
        "magnetic2",
        "magnetic3",
        "hookloop1",
        "hookloop2",
        "hookloop3",
    )
    events = moved(env, env.execute_many(tool))
    assert events.shape == (9, 8) and events.any(axis=1).all()  # every one moves something
    assert events[:, 2:].any(axis=1).sum() == 3  # a third catch an object (through a stick)
    assert not events[:, [3, 4, 6, 7]].any()  # the unreachable objects never move
    assert not moved(env, env.execute(np.zeros(12))).any()
    hand_moved = moved(env, env.execute_many(random), names=["hand"])
    assert hand_moved.shape == (5, 1) and hand_moved.all()
