"""ENU / Right-Forward-Up to DroneCAN's NED / Forward-Right-Down (hil/can_conventions.py)."""

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from emulator.errors import ConfigError
from emulator.rotation import from_euler, to_matrix
from hil.can_conventions import quaternion_ned_frd, vector_frd

from .dronecan_check import aerospace_euler_deg, angle_difference_deg, column, enu_to_ned
from .dronecan_check import matrix_from_quaternion as ned_matrix

FORWARD, RIGHT, DOWN = 0, 1, 2  # FRD columns of C_frd^ned


def q_enu(pitch_deg=0.0, roll_deg=0.0, yaw_deg=0.0):
    return from_euler(math.radians(pitch_deg), math.radians(roll_deg), math.radians(yaw_deg))


def test_level_and_north_is_the_identity_in_both_conventions():
    assert quaternion_ned_frd(q_enu()) == pytest.approx((1.0, 0.0, 0.0, 0.0))


@pytest.mark.parametrize(("yaw_deg", "nose_ned"), [
    (0.0, (1.0, 0.0, 0.0)),        # north
    (90.0, (0.0, -1.0, 0.0)),      # positive yaw turns left: west
    (-90.0, (0.0, 1.0, 0.0)),      # east
    (180.0, (-1.0, 0.0, 0.0)),     # south
])
def test_nose_direction_after_yaw(yaw_deg, nose_ned):
    c = ned_matrix(quaternion_ned_frd(q_enu(yaw_deg=yaw_deg)))
    assert column(c, FORWARD) == pytest.approx(nose_ned, abs=1e-12)
    assert column(c, DOWN) == pytest.approx((0.0, 0.0, 1.0), abs=1e-12)


def test_nose_up_pitch_points_the_nose_against_down():
    c = ned_matrix(quaternion_ned_frd(q_enu(pitch_deg=30.0)))
    f = column(c, FORWARD)
    assert f[2] == pytest.approx(-math.sin(math.radians(30.0)))
    assert f[0] == pytest.approx(math.cos(math.radians(30.0)))


def test_right_wing_down_roll_points_the_right_axis_down():
    c = ned_matrix(quaternion_ned_frd(q_enu(roll_deg=25.0)))
    r = column(c, RIGHT)
    assert r[2] == pytest.approx(math.sin(math.radians(25.0)))
    assert r[1] == pytest.approx(math.cos(math.radians(25.0)))


@pytest.mark.parametrize(("pitch", "roll", "yaw"), [
    (0.0, 0.0, 179.9), (0.0, 0.0, -179.9), (0.0, 0.0, 180.0), (10.0, -5.0, 179.5),
    (35.0, 0.0, 0.0), (-35.0, 0.0, 0.0), (0.0, 40.0, 0.0), (0.0, -40.0, 0.0),
    (20.0, 30.0, -120.0), (-15.0, 60.0, 75.0),
])
def test_aerospace_angles_are_minus_yaw_pitch_roll(pitch, roll, yaw):
    r, p, h = aerospace_euler_deg(quaternion_ned_frd(q_enu(pitch, roll, yaw)))
    assert p == pytest.approx(pitch, abs=1e-9)
    assert r == pytest.approx(roll, abs=1e-9)
    assert angle_difference_deg(h, -yaw) == pytest.approx(0.0, abs=1e-9)


unit = st.tuples(*[st.floats(-1, 1)] * 4).filter(lambda q: sum(c * c for c in q) > 1e-3)


@given(unit)
def test_the_conversion_is_the_change_of_axes_on_both_sides(q):
    n = math.sqrt(sum(c * c for c in q))
    q = tuple(c / n for c in q)
    enu = to_matrix(q)
    ned = ned_matrix(quaternion_ned_frd(q))
    # Every body axis: the FRD axis's NED direction is the matching RFU axis's ENU direction,
    # with NED from ENU as (N, E, D) = (y, x, -z); FRD from RFU likewise.
    for frd_axis, rfu_axis, sign in ((FORWARD, 1, 1.0), (RIGHT, 0, 1.0), (DOWN, 2, -1.0)):
        expected = tuple(sign * v for v in enu_to_ned(column(enu, rfu_axis)))
        assert column(ned, frd_axis) == pytest.approx(expected, abs=1e-9)


@given(unit)
def test_output_is_unit_with_non_negative_w(q):
    out = quaternion_ned_frd(q)
    assert math.fsum(c * c for c in out) == pytest.approx(1.0)
    assert out[0] >= 0.0


def test_vectors_map_right_forward_up_to_forward_right_down():
    assert vector_frd((1.0, 2.0, 3.0)) == (2.0, 1.0, -3.0)
    # Flat and still, the accelerometer's specific force points up: +g on Up, -g on Down.
    assert vector_frd((0.0, 0.0, 9.80665))[2] == -9.80665


@pytest.mark.parametrize("bad", [(0, 0, 0, 0), (math.nan, 0, 0, 1), (math.inf, 0, 0, 0)])
def test_degenerate_quaternions_are_refused(bad):
    with pytest.raises(ConfigError, match="quaternion"):
        quaternion_ned_frd(bad)
