"""The MuJoCo backend on the 3-D scene: grasps, attachments, noise, determinism, explorers and
videos, against an independent kinematic statement of the paper's rules in 3-D."""

import imageio.v2 as imageio
import numpy as np
import pytest

from macob import ARCHITECTURES, explore, make_env
from macob.dmp import rollout_many
from macob.envs.probe import moved
from macob.evaluate.exploration import exploration_cells
from macob.exploration.architectures import Explorer
from macob.layout import layout_of

# found by random babbling (np.random.default_rng(1).uniform(-1, 1, (4000, 15)), rounded to 6
# decimals, commands 318 and 1630): each grasps one stick and catches its reachable object; the
# first slides the hand along the table to the handle, the second never touches the table
MAGNETIC = [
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
HOOKLOOP = [
    -0.958473,
    -0.805933,
    0.238934,
    0.940219,
    0.371996,
    0.946907,
    -0.910833,
    -0.176819,
    0.812735,
    0.524237,
    -0.614187,
    -0.65942,
    0.07806,
    -0.225364,
    -0.624514,
]
TOOLS = (
    "stick1",
    "stick2",
    "magnetic1",
    "magnetic2",
    "magnetic3",
    "hookloop1",
    "hookloop2",
    "hookloop3",
)
ANIMALS = ("cat", "dog")


@pytest.fixture(scope="module")
def env():
    return make_env("mujoco-3d", seed=0)


@pytest.fixture(scope="module")
def babbling(env):
    motor = np.random.default_rng(3).uniform(-1, 1, (3000, 15))
    return motor, make_env("mujoco-3d", seed=0).execute_many(motor)


def forward(joints):
    """Hand (T, 3) and last segment direction (T, 3) of joints (T, 4), units of pi: a yaw about z,
    then 3 pitches about -y (the model's documented convention), segments 0.5, 0.3, 0.2."""
    yaw = np.pi * joints[:, :1]
    pitch = np.pi * np.cumsum(joints[:, 1:], axis=1)
    direction = np.stack(
        [-np.sin(pitch) * np.cos(yaw), -np.sin(pitch) * np.sin(yaw), np.cos(pitch)], axis=-1
    )
    return (direction * np.array([0.5, 0.3, 0.2])[:, None]).sum(axis=1), direction[:, -1]


def clear_of_the_table(m, clearance: float = 0.1) -> bool:
    """Whether the kinematic arm of command m keeps its elbow, wrist, hand and finger tips at
    least `clearance` above the table top (z = -0.02) at every control step."""
    targets = np.clip(rollout_many(np.asarray(m)[None], "G"), -1, 1)[0, :, :4]
    yaw = np.pi * targets[:, :1]
    pitch = np.pi * np.cumsum(targets[:, 1:], axis=1)
    z = np.cumsum(np.array([0.5, 0.3, 0.26]) * np.cos(pitch), axis=1)
    return bool(z.min() >= -0.02 + 0.02 + clearance) and yaw.size > 0


def kinematic(scene, m):
    """The paper's rules in 3-D on the kinematic arm: {item: (50, 3)} of one command."""
    targets = np.clip(rollout_many(np.asarray(m)[None], "G"), -1, 1)[0]
    hand, direction = forward(targets[:, :4])
    state = np.where(targets[:, -1] >= 0, 1.0, -1.0)
    change = (np.r_[0.0, state[:-1]] - state) / 2
    tracks = {"hand": hand}
    for stick in scene.sticks:
        handle, end, held = stick.handle, stick.end, False
        track = np.empty((50, 3))
        for t in range(50):
            near = ((hand[t] - handle) ** 2).sum() < stick.tolerance**2
            if held and change[t] != 0:
                held = False
            elif held or (change[t] == 1 and near):
                held = True
                handle, end = hand[t], hand[t] + stick.length * direction[t]
            track[t] = end
        tracks[stick.name] = track
    for item in scene.objects:
        track = np.tile(item.position, (50, 1))
        if item.tolerance > 0:
            end = tracks[scene.stick_of_kind(item.kind).name]
            caught = ((end - item.position) ** 2).sum(axis=1) < item.tolerance**2
            if caught.any():
                track[np.argmax(caught) :] = end[np.argmax(caught) :]
        tracks[item.name] = track
    return tracks


def test_make_env_and_dimensions(env):
    assert env.name == "mujoco-3d" and env.scene.dim == 3
    assert env.motor_dim == 15 and env.sensory_dim == 12 + 9 * 14
    assert env.layout == layout_of(env.scene)
    config = env.config()
    assert config["env"] == "mujoco-3d" and config["scene"] == "tool_arm_3d"
    assert config["physics"]["servo_kp"] == [2.25e8] * 4
    same = make_env("mujoco", scene="tool_arm_3d", seed=0)
    motor = np.vstack([MAGNETIC, np.full(15, 0.3)])
    expected = make_env("mujoco-3d", seed=0).execute_many(motor)
    assert np.array_equal(same.execute_many(motor), expected)


def test_rest_pose(env):
    s = env.execute(np.zeros(15))
    hand = env.layout.slice("hand")
    np.testing.assert_allclose(s[hand], [0] * 3 + [0] * 3 + [1] * 3 + [1] * 3, atol=1e-12)
    for stick in env.scene.sticks:
        assert np.array_equal(s[env.layout.slice(stick.name)], np.repeat(stick.end, 3))
    for item in env.scene.items:
        if item.role != "animal":
            assert np.array_equal(s[env.layout.slice(item.name)], np.repeat(item.position, 3))


@pytest.mark.parametrize(
    "motor, stick, obj", [(MAGNETIC, "stick1", "magnetic1"), (HOOKLOOP, "stick2", "hookloop1")]
)
def test_scripted_command_grasps_the_stick_and_catches_its_object(env, motor, stick, obj):
    traj = env.trajectory(motor)
    hand = traj.positions["hand"]
    held = np.abs(traj.handles[stick] - hand).max(axis=1) < 1e-6
    assert held.sum() >= 3
    # the full 3-D grasp pose: handle at the hand, the stick along the last segment
    fk_hand, segment = forward(traj.joints)
    np.testing.assert_allclose(hand, fk_hand, atol=1e-9)
    along = (traj.positions[stick] - traj.handles[stick])[held] / 0.5
    np.testing.assert_allclose(along, segment[held], atol=1e-5)
    # the object is caught and follows the stick end to the end of the movement
    rest = env.scene.objects[[o.name for o in env.scene.objects].index(obj)].position
    caught = (traj.positions[obj] != rest).any(axis=1)
    assert caught[-1] and np.abs(traj.positions[obj][-1] - rest).max() > 0.1
    first = np.argmax(caught)
    np.testing.assert_allclose(
        traj.positions[obj][first:], traj.positions[stick][first:], atol=2e-4
    )  # (an arm pressed on the table strains the connect)
    # only this stick and this object moved, bit for bit
    s = env.execute(motor)
    assert list(moved(env, s[None])[0]) == [n in (stick, obj) for n in TOOLS]
    # where the arm never reaches the table, the kinematic statement of the rules agrees (the
    # speed-limited steps near it end at their targets to 1e-8 rad)
    expected = kinematic(env.scene, motor)
    agrees = all(np.abs(traj.positions[n] - expected[n]).max() < 1e-4 for n in ("hand", stick, obj))
    assert agrees == (stick == "stick2")  # (the magnetic command slides along the table)


def test_random_babbling_rates_and_agreement(env, babbling):
    """Sticks are grasped in ~2.4 % of random commands, reachable objects moved in ~0.5 % (the
    hand slides along the table to the handles: 1.3 % and 0.2 % when it passed through); every
    command that keeps the arm clear of the table agrees with the kinematic rules in its
    events, to 1e-4 in its values."""
    motor, s = babbling
    events = moved(env, s)
    rates = dict(zip(TOOLS, events.mean(axis=0), strict=True))
    assert 0.01 <= rates["stick1"] <= 0.04 and 0.01 <= rates["stick2"] <= 0.04, rates
    assert 0.003 <= rates["magnetic1"] + rates["hookloop1"] <= 0.02, rates
    assert not events[:, [3, 4, 6, 7]].any()  # tolerance 0: never moved
    statics = [n for n in env.layout.names if n.startswith("static")]
    assert not moved(env, s, statics).any()
    clear = np.flatnonzero([clear_of_the_table(m) for m in motor])
    assert len(clear) >= 50  # (most random commands bring the arm down to the table)
    steps = list(env.scene.sample_steps)
    for i in clear:
        expected = kinematic(env.scene, motor[i])
        for name in ("hand",) + TOOLS:
            block = s[i, env.layout.slice(name)][:9].reshape(3, 3)
            want = np.clip(expected[name][steps].T, -1.5, 1.5)
            rest = env.execute(np.zeros(15))[env.layout.slice(name)][:9].reshape(3, 3)
            if name != "hand":
                assert (block != rest).any() == (want != rest).any(), (i, name)
            np.testing.assert_allclose(block, want, atol=1e-4, err_msg=f"{i} {name}")


def test_fast_path_for_movements_without_grasp():
    env = make_env("mujoco-3d", seed=0)
    env.execute_many(np.random.default_rng(1).uniform(-1, 1, (40, 15)))
    assert env.fast_movements >= 35
    env.fast_movements = 0
    env.execute(np.array(MAGNETIC))
    assert env.fast_movements == 0


def test_stick_noise_turns_about_the_last_pitch_axis():
    clean = make_env("mujoco-3d", seed=0).trajectory(MAGNETIC)
    noisy = make_env("mujoco-3d", seed=0, noise=0.1).trajectory(MAGNETIC)
    held = np.abs(clean.handles["stick1"] - clean.positions["hand"]).max(axis=1) < 1e-6
    assert held.sum() >= 8
    np.testing.assert_allclose(
        noisy.handles["stick1"][held], noisy.positions["hand"][held], atol=1e-6
    )
    along = noisy.positions["stick1"] - noisy.handles["stick1"]
    np.testing.assert_allclose(np.linalg.norm(along, axis=1), 0.5, atol=1e-6)
    _, segment = forward(noisy.joints)
    yaw = np.pi * noisy.joints[:, 0]
    axis = np.stack([np.sin(yaw), -np.cos(yaw), np.zeros_like(yaw)], axis=1)  # pitch axis
    direction = along[held] / 0.5
    np.testing.assert_allclose((direction * axis[held]).sum(axis=1), 0, atol=1e-6)  # in plane
    sine = (np.cross(segment[held], direction) * axis[held]).sum(axis=1)
    deviation = np.arctan2(sine, (segment[held] * direction).sum(axis=1)) / np.pi
    assert 0.05 < deviation.std() < 0.2
    assert len(np.unique(deviation.round(9))) == held.sum()  # fresh at every held step


def test_animals_walk_on_the_table():
    env = make_env("mujoco-3d", seed=0)
    s = env.execute_many(np.zeros((300, 15)))
    cat = s[:, env.layout.slice("cat")].reshape(-1, 3, 3)
    np.testing.assert_allclose((cat[:, :2, 0] - [-0.25, 0.95]).std(axis=0), 0.04, rtol=0.15)
    assert (cat[:, 2] == 0.0).all()  # z stays on the table top


@pytest.mark.parametrize("arch", list(ARCHITECTURES))
def test_explore_every_architecture(arch, tmp_path):
    trial = explore(arch=arch, env="mujoco-3d", iterations=200, seed=0, out=tmp_path / arch)
    assert trial.motor.shape == (200, 15) and trial.sensory.shape == (200, 138)
    assert trial.config["env"]["env"] == "mujoco-3d"
    assert trial.layout == make_env("mujoco-3d").layout
    layout = trial.layout
    explorer = Explorer(arch, layout, 15, np.random.default_rng(0))
    if arch.startswith("M-"):
        assert trial.module_names == list(layout.names)
        assert [(m.name, m.high.size) for m in explorer.modules] == [("hand", 12)] + [
            (n, 9) for n in layout.names[1:]
        ]
    else:
        assert trial.module_names == ["flat"] and explorer.modules[0].high.size == 138
    for name in ("magnetic1", "hookloop1"):
        assert exploration_cells(layout.project(trial.sensory, name)) >= 1


def test_render_a_3d_movement(env, tmp_path):
    from macob.envs.render import RenderError

    size = (160, 120)
    try:
        frames = env.render_frames(HOOKLOOP, size=size)
    except RenderError as error:
        pytest.skip(f"no headless OpenGL here: {error}")
    assert frames.shape == (50, 120, 160, 3) and frames.dtype == np.uint8
    changed = [not np.array_equal(a, b) for a, b in zip(frames[:-1], frames[1:], strict=True)]
    assert sum(changed) >= 40
    start = frames[0].astype(int)

    def colour(position):
        """The pixel of a world point in the perspective camera."""
        camera = env.model.camera("perspective")
        rotation = env.data.cam_xmat[camera.id].reshape(3, 3)
        local = rotation.T @ (np.asarray(position) - env.data.cam_xpos[camera.id])
        focal = size[1] / 2 / np.tan(np.radians(env.model.cam_fovy[camera.id]) / 2)
        column = int(size[0] / 2 + focal * local[0] / -local[2])
        row = int(size[1] / 2 - focal * local[1] / -local[2])
        return start[row, column]

    env.world.reset()  # (camera poses are in data after kinematics)
    for name in ("magnetic2", "magnetic3"):
        r, g, b = colour(env.model.body(name).pos)
        assert b > r + 60 and b > g + 30, (name, r, g, b)
    for name in ("hookloop2", "hookloop3"):
        r, g, b = colour(env.model.body(name).pos)
        assert g > r + 50 and g > b + 50, (name, r, g, b)
    for name in ("static1", "static4"):
        assert colour(env.model.body(name).pos).max() < 80, name
    path = env.render_video(HOOKLOOP, tmp_path / "movie.mp4", size=(160, 120))
    with imageio.get_reader(path) as reader:
        assert reader.count_frames() == 50
    top = imageio.imread(env.render_png(HOOKLOOP, tmp_path / "top.png", size=size, camera="top"))
    assert top.shape == frames[-1].shape and not np.array_equal(top, frames[-1])
