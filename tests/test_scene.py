import numpy as np
import pytest

from macob.scene import SceneError, load_scene, model_path


def test_scene_matches_spec_table():
    scene = load_scene()
    assert scene.arm.lengths == (0.5, 0.3, 0.2)
    assert scene.arm.angle_shift == 0.5
    np.testing.assert_array_equal(scene.arm.base, [0, 0])
    stick1, stick2 = scene.sticks
    assert (stick1.name, stick1.kind, stick2.name, stick2.kind) == (
        "stick1",
        "magnetic",
        "stick2",
        "hookloop",
    )
    np.testing.assert_array_equal(stick1.handle, [-0.75, 0.25])
    np.testing.assert_array_equal(stick2.handle, [0.75, 0.25])
    assert stick1.angle == pytest.approx(0.75, abs=1e-15)
    assert stick2.angle == pytest.approx(0.25, abs=1e-15)
    assert stick1.length == 0.5 and stick1.tolerance == 0.25
    np.testing.assert_allclose(stick1.end, [-1.103553, 0.603553], atol=1e-6)
    positions = {i.name: tuple(i.position) for i in scene.items}
    assert positions["magnetic1"] == (-0.3, 1.1)
    assert positions["hookloop3"] == (0.5, 1.5)
    assert positions["static2"] == (-0.5, 1.1)
    tolerances = {o.name: o.tolerance for o in scene.objects}
    assert tolerances == {
        "magnetic1": 0.25,
        "magnetic2": 0.0,
        "magnetic3": 0.0,
        "hookloop1": 0.25,
        "hookloop2": 0.0,
        "hookloop3": 0.0,
    }
    assert [a.name for a in scene.animals] == ["cat", "dog"]
    assert scene.sample_steps == (15, 32, 49)


def test_xml_edit_changes_the_scene(tmp_path):
    """The reference env reads the layout from the MJCF: edit the file, the scene follows."""
    text = model_path("tool_arm_2d").read_text()
    text = text.replace(
        'name="magnetic1" childclass="magnetic" pos="-0.3 1.1 0"',
        'name="magnetic1" childclass="magnetic" pos="-0.2 1.0 0"',
    )
    text = text.replace(
        '<numeric name="tolerance_stick1" data="0.25"/>',
        '<numeric name="tolerance_stick1" data="0.1"/>',
    )
    path = tmp_path / "edited.xml"
    path.write_text(text)
    scene = load_scene(path)
    assert tuple(scene.objects[0].position) == (-0.2, 1.0)
    assert scene.sticks[0].tolerance == 0.1

    from macob.envs.reference import ReferenceEnv

    env = ReferenceEnv(scene=scene)
    np.testing.assert_array_equal(env.execute(np.zeros(12))[21:27], [-0.2] * 3 + [1.0] * 3)


def test_unknown_scene():
    with pytest.raises(SceneError, match="unknown scene 'nope'; shipped scenes: .*tool_arm_2d"):
        load_scene("nope")
