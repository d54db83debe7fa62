import numpy as np
import pytest

from macob.arrays import finite_array


def test_a_valid_array_is_returned_as_float64_without_a_copy():
    x = np.zeros((4, 3))
    assert finite_array(x, 3, "x") is x
    assert finite_array(x[0], 3, "x", (1,)).base is x
    converted = finite_array([[1, 2, 3]], 3, "x", (2,))
    assert converted.dtype == np.float64 and converted.tolist() == [[1.0, 2.0, 3.0]]


@pytest.mark.parametrize(
    "bad, ndim, message",
    [
        (np.zeros(2), (1, 2), r"^x must have shape \(3,\) or \(n, 3\), got \(2,\)$"),
        (np.zeros((2, 3)), (1,), r"^x must have shape \(3,\), got \(2, 3\)$"),
        (np.zeros(3), (2,), r"^x must have shape \(n, 3\), got \(3,\)$"),
        (np.float64(1.0), (1, 2), r"^x must have shape \(3,\) or \(n, 3\), got \(\)$"),
        (
            np.array([[0, 0, 0], [0, np.inf, 0]]),
            (2,),
            r"^x holds a non-finite value at index \[1, 1\]$",
        ),
        (np.array([0, 0, np.nan]), (1,), r"^x holds a non-finite value at index \[2\]$"),
    ],
)
def test_bad_arrays_are_named_in_one_line(bad, ndim, message):
    with pytest.raises(ValueError, match=message):
        finite_array(bad, 3, "x", ndim)
