import numpy as np
import pytest

from semgrasp.core.errors import DataError
from semgrasp.datasets.coordinates import check_grasps, check_points, json_numbers


@pytest.mark.parametrize(
    ("value", "reason"),
    [
        ([1, "2"], "a string"),
        ([1, True], "bool"),
        ([1, None], "NoneType"),
        ([1, float("nan")], "non-finite"),
        ([1, float("inf")], "non-finite"),
        ([1, 10**400], "too large"),
        ([1, 2**60], "too large"),
    ],
)
def test_json_numbers_refuse_what_is_not_a_coordinate(value, reason):
    with pytest.raises(DataError, match=reason) as info:
        json_numbers(value, file="a.json", field="points")
    assert (info.value.file, info.value.field) == ("a.json", "points")


def test_json_numbers_shapes():
    assert json_numbers([[1, 2], [3.5, -4]], file=None, field="p", shape=(-1, 2)).shape == (2, 2)
    assert json_numbers([1, 2], file=None, field="c", integer=True).dtype == np.int64
    with pytest.raises(DataError, match="rows of 2 numbers, got 3"):
        json_numbers([1, 2, 3], file=None, field="p", shape=(-1, 2))
    with pytest.raises(DataError, match="whole numbers"):
        json_numbers([1, 2.5], file=None, field="c", integer=True)


def test_points_a_little_outside_pass_and_absurd_ones_fail():
    size = (20, 30)  # height, width: 16 sides = 480 px of margin
    check_points(np.array([[-400.0, 5], [510, 499]]), size=size, file=None, field="p")
    with pytest.raises(DataError, match="absurdly far"):
        check_points(np.array([[0.0, 0], [511, 5]]), size=size, file=None, field="p")
    with pytest.raises(DataError, match="NaN or infinite"):
        check_points(np.array([[0.0, np.nan]]), size=size, file=None, field="p")


def test_grasps_with_absurd_openings_fail():
    size = (20, 30)
    check_grasps(np.array([[10.0, 10, 0.3, 40, 10]]), size=size, file=None, field="g")
    with pytest.raises(DataError, match=r"g\[1\]") as info:
        check_grasps(
            np.array([[10.0, 10, 0, 4, 2], [10, 10, 0, 1e6, 2]]), size=size, file=None, field="g"
        )
    assert "absurd" in info.value.reason
