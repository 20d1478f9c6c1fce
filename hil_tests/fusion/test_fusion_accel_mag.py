"""Accelerometer/magnetometer attitude (eq. 14-16 as corrected in NOTES 8.1-8.3)."""

import math

import numpy as np
import pytest
from fusion_scenarios import readings, wrap_deg
from hypothesis import given, settings
from hypothesis import strategies as st

from fusion import (
    AccelMagEstimator,
    FusionConfigError,
    FusionStatus,
    accel_mag_euler,
    accel_mag_euler_array,
    accel_mag_quaternion,
    euler_deg_to_quaternion,
    quaternion_angle,
)


@settings(max_examples=200)
@given(st.floats(-85.0, 85.0), st.floats(-179.9, 179.9), st.floats(-179.9, 179.9),
       st.floats(-80.0, 80.0), st.floats(0.1, 1e4), st.floats(0.1, 1e4))
def test_recovers_the_attitude_from_ideal_readings_in_any_units(pitch, roll, yaw, inclination,
                                                                 gravity, field):
    q = euler_deg_to_quaternion(pitch, roll, yaw)
    accel, mag = readings(q, inclination, gravity, field)
    got = np.degrees(accel_mag_euler(*accel, *mag))
    assert got[0] == pytest.approx(pitch, abs=1e-9)
    assert wrap_deg(got[1] - roll) == pytest.approx(0.0, abs=1e-9)
    assert wrap_deg(got[2] - yaw) == pytest.approx(0.0, abs=1e-8)
    assert quaternion_angle(q, accel_mag_quaternion(accel, mag)) < 1e-9
    assert np.allclose(accel_mag_euler_array(accel, mag), np.radians(got), atol=1e-12)


def test_roll_sign_follows_eq14_not_the_printed_formula():
    # Right wing down 20 deg: specific force tilts towards -x. The printed theta = atan(a_x/a_z)
    # with the paper's a = -f gives -20 deg (NOTES 8.2); the corrected formula gives +20.
    accel, mag = readings(euler_deg_to_quaternion(0.0, 20.0, 0.0))
    assert accel[0] < 0.0
    a = -accel
    assert math.degrees(math.atan(a[0] / a[2])) == pytest.approx(-20.0)
    assert math.degrees(accel_mag_euler(*accel, *mag)[1]) == pytest.approx(20.0)


def test_yaw_is_zero_facing_north_and_plus_90_facing_west():
    # NOTES 8.3: the printed atan(m_y'/m_x') would give 90 deg facing north.
    for yaw in (0.0, 90.0, -90.0, 180.0):
        accel, mag = readings(euler_deg_to_quaternion(5.0, -3.0, yaw))
        got = math.degrees(accel_mag_euler(*accel, *mag)[2])
        assert wrap_deg(got - yaw) == pytest.approx(0.0, abs=1e-9)


def test_nose_up_reads_positive_pitch_from_the_accelerometer():
    accel, mag = readings(euler_deg_to_quaternion(15.0, 0.0, 0.0))
    assert accel[1] > 0.0
    assert math.degrees(accel_mag_euler(*accel, *mag)[0]) == pytest.approx(15.0)


def test_vertical_nose_has_a_defined_roll():
    pitch, roll, _ = accel_mag_euler(0.0, 9.8, 0.0, 0.1, 0.0, 0.3)
    assert (math.degrees(pitch), roll) == (90.0, 0.0)


def test_estimator_holds_the_heading_without_a_field_and_the_attitude_without_gravity():
    est = AccelMagEstimator()
    accel, mag = readings(euler_deg_to_quaternion(10.0, 20.0, 30.0))
    est.update((0.0, 0.0, 0.0), tuple(accel), tuple(mag))
    assert est.last_status == FusionStatus.OK
    assert np.allclose(est.euler_deg, (10.0, 20.0, 30.0))
    accel2, _ = readings(euler_deg_to_quaternion(-5.0, 8.0, 99.0))
    est.update((0.0, 0.0, 0.0), tuple(accel2), (0.0, 0.0, 0.0))
    assert est.last_status == FusionStatus.MAG_INVALID
    assert np.allclose(est.euler_deg, (-5.0, 8.0, 30.0))
    before = est.quaternion
    est.update((0.0, 0.0, 0.0), (math.nan, 0.0, 1.0), tuple(mag))
    assert est.last_status == FusionStatus.ACCEL_INVALID
    assert est.quaternion == before


def test_accel_mag_quaternion_rejects_a_zero_field():
    with pytest.raises(FusionConfigError, match=r"mag=\(0, 0, 0\) has zero length"):
        accel_mag_quaternion((0.0, 0.0, 1.0), (0, 0, 0))
