import numpy as np
import pytest

from macob import load_scene
from macob.layout import layout_of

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
def layout():
    return layout_of(load_scene())


def test_names_and_slices(layout):
    assert list(layout.names) == NAMES
    assert layout.dim == 93
    assert layout.slice("hand") == slice(0, 9)
    assert layout.slice("stick1") == slice(9, 15)
    assert layout.slice("magnetic1") == slice(21, 27)
    assert layout.slice("hookloop1") == slice(39, 45)
    assert layout.slice("cat") == slice(57, 63)
    assert layout.slice("static4") == slice(87, 93)


def test_final_position_dims(layout):
    assert layout.final_position("magnetic1") == [23, 26]
    assert layout.final_position("hookloop1") == [41, 44]
    assert layout.final_position("hand") == [2, 5]


def test_projection_and_bounds(layout):
    s = np.arange(93.0)
    np.testing.assert_array_equal(layout.project(s, "stick2"), np.arange(15.0, 21.0))
    batch = np.tile(s, (4, 1))
    assert layout.project(batch, "hand").shape == (4, 9)
    low, high = layout.bounds("hand")
    np.testing.assert_array_equal(low, -1.5 * np.ones(9))
    np.testing.assert_array_equal(high, 1.5 * np.ones(9))
    assert layout.bounds()[0].shape == (93,)


def test_unknown_name(layout):
    with pytest.raises(KeyError, match="valid names: hand, stick1"):
        layout.slice("stick3")
