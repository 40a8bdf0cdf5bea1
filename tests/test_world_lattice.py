"""Bad poses: every field is checked for type and finiteness before any arithmetic, and the
error names the field and its value (a NaN used to give ``cannot convert float NaN
to integer``)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ultra_lite.world.lattice import LatticePose, PoseError, from_lattice, to_lattice


@pytest.mark.parametrize(
    "pose, message",
    [
        ((math.nan, 0.5, 0, 0), r"x=nan is not a finite number"),
        ((0.5, math.inf, 0, 0), r"y=inf is not a finite number"),
        ((0.5, 0.5, math.nan, 0), r"heading=nan is not a finite number"),
        ((0.5, 0.5, 0, -math.inf), r"horizon=-inf is not a finite number"),
        ((0.5, 0.5, 0, math.nan), r"horizon=nan is not a finite number"),
        (np.array([0.5, 0.5, 90.0, np.nan]), r"horizon=nan is not a finite number"),
        ((10**400, 0.5, 0, 0), r"x=1000.*0 is not a finite number"),  # float() overflows
        ((True, 0.5, 0, 0), r"x=True is not a number"),
        ((0.5, np.bool_(False), 0, 0), r"y=np\.False_ is not a number"),
        (("0.25", 0.5, 0, 0), r"x='0\.25' is not a number"),
        ((0.5, 0.5, None, 0), r"heading=None is not a number"),
        ((np.array(0.5), 0.5, 0, 0), r"x=array\(0\.5\) is not a number"),
        ((0.5, 0.5, 0), r"of four numbers, got 3"),
        ([0.5, 0.5, 0, 0, 0], r"of four numbers, got 5"),
        (np.zeros((2, 4)), r"of four numbers, got an array of shape \(2, 4\)"),
        (np.float64(0.5), r"of four numbers, got float64"),
        ("abcd", r"pose 'abcd': expected a tuple .* got str"),
        ({"x": 0.5, "y": 0.5, "heading": 0, "horizon": 0}, r"got dict"),
        (None, r"pose None: expected a tuple .* got NoneType"),
        ((0.3, 0.5, 0, 0), r"x=0\.3 is not a multiple of 0\.25"),
        (np.array([0.25, 0.5, 10.0, 0.0]), r"heading=10\.0 is not a multiple of 45"),
        ((0.25, 0.5, 0, 15), r"horizon=15\.0 is not one of \(-30, 0, 30\)"),
    ],
)
def test_bad_pose_names_field_and_value(pose, message):
    with pytest.raises(PoseError, match=message):
        to_lattice(pose)


def test_non_finite_is_reported_before_any_off_grid_field():
    # x is off the grid, but the NaN in horizon is reported (no arithmetic on a NaN first)
    with pytest.raises(PoseError, match="horizon=nan is not a finite number"):
        to_lattice((0.3, 0.5, 0, math.nan))


def test_error_of_a_huge_value_stays_short():
    with pytest.raises(PoseError) as e:
        to_lattice((10**5000, 0.5, 0, 0))  # past Python's digit limit for str(int)
    assert "x=<int too large to print> is not a finite number" in str(e.value)
    assert len(str(e.value)) < 200


@pytest.mark.parametrize(
    "pose",
    [
        (0.25, 0.5, 90, 30),
        [0.25, 0.5, 90.0, 30.0],
        np.array([0.25, 0.5, 90, 30]),
        np.array([0.25, 0.5, 90, 30], dtype=np.float32),
        (np.float64(0.25), np.int64(0) + 0.5, np.int32(90), np.int64(30)),
        (0.25, 0.5, 450, 30),  # headings wrap
    ],
)
def test_good_poses_in_any_numeric_form(pose):
    p = to_lattice(pose)
    assert p == LatticePose(1, 2, 2, 2)
    assert from_lattice(p) == (0.25, 0.5, 90, 30)
    assert to_lattice(p) is p
