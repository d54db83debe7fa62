"""The 3-D scene: it loads, its layout follows its XML, and the backends accept or refuse it."""

import xml.etree.ElementTree as ET

import numpy as np
import pytest

from macob import load_scene, make_env
from macob.layout import layout_of
from macob.scene import SceneError, model_path

NAMES = [
    "hand",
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
    "static1",
    "static2",
    "static3",
    "static4",
]


@pytest.fixture(scope="module")
def scene():
    return load_scene("tool_arm_3d")


@pytest.fixture(scope="module")
def xml():
    return ET.parse(model_path("tool_arm_3d")).getroot()


def vector(text):
    return np.array([float(v) for v in text.split()])


def test_arm_and_sticks(scene):
    assert scene.dim == 3 and scene.components == ("x", "y", "z")
    assert scene.camera == "perspective"
    arm = scene.arm
    assert arm.joints == ("yaw", "pitch1", "pitch2", "pitch3")
    assert arm.lengths == (0.5, 0.3, 0.2) and sum(arm.lengths) == 1.0
    assert arm.angle_shift == 0.5  # vertical at rest
    np.testing.assert_array_equal(arm.base, [0, 0, 0])
    np.testing.assert_array_equal(arm.axes, [[0, 0, 1], [0, -1, 0], [0, -1, 0], [0, -1, 0]])
    stick1, stick2 = scene.sticks
    assert (stick1.kind, stick2.kind) == ("magnetic", "hookloop")
    np.testing.assert_array_equal(stick1.handle, [-0.35, 0, 0])
    np.testing.assert_array_equal(stick2.handle, [0.35, 0, 0])
    assert stick1.angle == pytest.approx(2 / 3) and stick2.angle == pytest.approx(1 / 3)
    np.testing.assert_allclose(stick1.direction, [-0.5, np.sqrt(3) / 2, 0], atol=1e-15)
    np.testing.assert_allclose(stick1.end, [-0.6, np.sqrt(3) / 4, 0], atol=1e-15)
    np.testing.assert_allclose(stick2.end, [0.6, np.sqrt(3) / 4, 0], atol=1e-15)
    assert stick1.length == stick2.length == 0.5
    assert stick1.tolerance == stick2.tolerance == 0.25
    np.testing.assert_allclose(stick2.quat, [np.cos(np.pi / 6), 0, 0, np.sin(np.pi / 6)])


def test_items_match_the_xml(scene, xml):
    """Order, roles, kinds, positions and tolerances are those written in the model file."""
    texts = [t for t in xml.iter("text") if t.get("name").startswith("item_")]
    assert [t.get("name")[5:] for t in texts] == NAMES == list(scene.order)
    numerics = {n.get("name"): vector(n.get("data")) for n in xml.iter("numeric")}
    assert numerics["space_dim"][0] == 3
    bodies = {b.get("name"): b for b in xml.iter("body")}
    items = {i.name: i for i in scene.items}
    for text in texts[3:]:
        name, words = text.get("name")[5:], text.get("data").split()
        item = items[name]
        assert item.role == words[0] and item.kind == (words[1] if len(words) > 1 else None)
        np.testing.assert_array_equal(item.position, vector(bodies[name].get("pos")))
        assert item.position.shape == (3,) and item.position[2] == 0.0  # on the table
        if item.role == "object":
            assert item.tolerance == numerics[f"tolerance_{name}"][0]
    for stick in scene.sticks:
        np.testing.assert_array_equal(stick.handle, vector(bodies[stick.name].get("pos")))
    reachable = {o.name for o in scene.objects if o.tolerance > 0}
    assert reachable == {"magnetic1", "hookloop1"}
    for name in reachable:  # out of the hand's reach, within the held stick end's
        assert 1.0 < np.linalg.norm(items[name].position) < 1.5


def test_layout_dims_and_order(scene):
    layout = layout_of(scene)
    assert list(layout.names) == NAMES
    assert layout.dim == 12 + 9 * 14 == 138
    assert layout["hand"].components == ("x", "y", "z", "gripper")
    assert layout.slice("hand") == slice(0, 12)
    assert layout.slice("stick1") == slice(12, 21)
    assert layout.slice("magnetic1") == slice(30, 39)
    assert layout.slice("static4") == slice(129, 138)
    assert all(layout[n].dim == 9 for n in NAMES[1:])
    assert layout.final_position("magnetic1") == [32, 35, 38]  # x, y, z at the last sample
    low, high = layout.bounds("hookloop1")
    np.testing.assert_array_equal(high, np.full(9, 1.5))
    assert (low == -1.5).all()


def test_space_dim_is_read_from_the_model(tmp_path):
    assert load_scene().dim == 2 and load_scene().components == ("x", "y")  # default 2
    text = (
        model_path("tool_arm_3d")
        .read_text()
        .replace('<numeric name="space_dim" data="3"/>', '<numeric name="space_dim" data="4"/>')
    )
    path = tmp_path / "bad.xml"
    path.write_text(text)
    with pytest.raises(SceneError, match="space_dim must be 2 or 3, got 4"):
        load_scene(path)


def test_xml_edit_moves_an_object(tmp_path):
    text = (
        model_path("tool_arm_3d")
        .read_text()
        .replace(
            'name="hookloop1" childclass="hookloop" pos="1.1 0 0"',
            'name="hookloop1" childclass="hookloop" pos="1.15 0.1 0"',
        )
    )
    path = tmp_path / "edited.xml"
    path.write_text(text)
    env = make_env("mujoco", scene=load_scene(path))
    s = env.execute(np.zeros(15))
    expected = [1.15] * 3 + [0.1] * 3 + [0.0] * 3
    np.testing.assert_array_equal(s[env.layout.slice("hookloop1")], expected)


def test_backends_accept_or_refuse_the_dimension():
    with pytest.raises(
        ValueError, match="'reference' environment simulates 2-D scenes; tool_arm_3d.xml is 3-D"
    ):
        make_env("reference", scene="tool_arm_3d")
    with pytest.raises(
        ValueError, match="'mujoco-3d' environment simulates 3-D scenes; tool_arm_2d.xml is 2-D"
    ):
        make_env("mujoco-3d", scene="tool_arm_2d")
    assert make_env("mujoco", scene="tool_arm_3d").sensory_dim == 138
