"""Quaternion algebra, the DCM (eq. 13) against matrix (8), Euler round trips and sign pins."""

import math

import numpy as np
import pytest
from fusion_scenarios import wrap_deg
from hypothesis import given, settings
from hypothesis import strategies as st

from fusion import (
    FusionConfigError,
    accel_mag_euler,
    dcm_to_euler,
    euler_deg_to_quaternion,
    euler_to_dcm,
    euler_to_quaternion,
    quaternion_angle,
    quaternion_conjugate,
    quaternion_from_axis_angle,
    quaternion_normalise,
    quaternion_product,
    quaternion_to_dcm,
    quaternion_to_euler,
    quaternion_to_euler_deg,
    rotate_body_to_nav,
    rotate_nav_to_body,
)

components = st.floats(-1.0, 1.0, allow_nan=False)
quaternions = st.tuples(components, components, components, components).filter(
    lambda q: sum(c * c for c in q) > 1e-3
).map(lambda q: quaternion_normalise(q))
# Pitch away from the +-90 deg gimbal lock, where roll and yaw are not separately defined.
pitch_deg = st.floats(-85.0, 85.0)
angle_deg = st.floats(-179.9, 179.9)


@given(quaternions, quaternions, quaternions)
def test_product_is_associative_and_preserves_norm(p, q, r):
    left = quaternion_product(quaternion_product(p, q), r)
    right = quaternion_product(p, quaternion_product(q, r))
    assert np.allclose(left, right, atol=1e-14)
    assert np.linalg.norm(quaternion_product(p, q)) == pytest.approx(1.0, abs=1e-14)


@given(quaternions)
def test_conjugate_is_the_inverse_of_a_unit_quaternion(q):
    assert np.allclose(quaternion_product(q, quaternion_conjugate(q)), [1, 0, 0, 0], atol=1e-15)


@given(quaternions, quaternions)
def test_product_composes_rotations(p, q):
    v = np.array([0.3, -1.2, 0.7])
    composed = rotate_body_to_nav(quaternion_product(p, q), v)
    assert np.allclose(composed, rotate_body_to_nav(p, rotate_body_to_nav(q, v)), atol=1e-14)


@given(quaternions)
def test_dcm_is_a_rotation_and_rotations_invert(q):
    c = quaternion_to_dcm(q)
    assert np.allclose(c @ c.T, np.eye(3), atol=1e-14)
    assert np.linalg.det(c) == pytest.approx(1.0, abs=1e-14)
    v = np.array([1.0, 2.0, -0.5])
    assert np.allclose(rotate_nav_to_body(q, rotate_body_to_nav(q, v)), v, atol=1e-14)


@given(pitch_deg, angle_deg, angle_deg)
def test_quaternion_dcm_eq13_equals_the_printed_matrix_eq8(pitch, roll, yaw):
    rho, theta, psi = np.radians([pitch, roll, yaw])
    q = euler_to_quaternion(rho, theta, psi)
    assert np.allclose(quaternion_to_dcm(q), euler_to_dcm(rho, theta, psi), atol=1e-15)
    # eq. 8 is Rz(psi) Rx(rho) Ry(theta)
    rz = np.array([[math.cos(psi), -math.sin(psi), 0], [math.sin(psi), math.cos(psi), 0],
                   [0, 0, 1]])
    rx = np.array([[1, 0, 0], [0, math.cos(rho), -math.sin(rho)],
                   [0, math.sin(rho), math.cos(rho)]])
    ry = np.array([[math.cos(theta), 0, math.sin(theta)], [0, 1, 0],
                   [-math.sin(theta), 0, math.cos(theta)]])
    assert np.allclose(euler_to_dcm(rho, theta, psi), rz @ rx @ ry, atol=1e-15)


@settings(max_examples=300)
@given(pitch_deg, angle_deg, angle_deg)
def test_euler_round_trip_through_the_quaternion(pitch, roll, yaw):
    back = quaternion_to_euler_deg(euler_deg_to_quaternion(pitch, roll, yaw))
    assert back[0] == pytest.approx(pitch, abs=1e-9)
    assert wrap_deg(back[1] - roll) == pytest.approx(0.0, abs=1e-9)
    assert wrap_deg(back[2] - yaw) == pytest.approx(0.0, abs=1e-9)


@settings(max_examples=300)
@given(quaternions)
def test_quaternion_round_trip_through_euler_outside_gimbal_lock(q):
    pitch, roll, yaw = quaternion_to_euler(q)
    if abs(math.degrees(pitch)) > 85.0:
        return  # inside the gimbal-lock band roll and yaw trade off; judged by the angle test
    assert quaternion_angle(q, euler_to_quaternion(pitch, roll, yaw)) < 1e-12


def test_angles_are_in_the_documented_ranges():
    rng = np.random.default_rng(np.random.SeedSequence(2015))
    q = quaternion_normalise(rng.normal(size=(5000, 4)))
    e = np.degrees(quaternion_to_euler(q))
    assert np.all(np.abs(e[:, 0]) <= 90.0)
    assert np.all((e[:, 1:] > -180.0) & (e[:, 1:] <= 180.0))


def test_nose_up_is_positive_pitch():
    # Rotating about the body right axis lifts the forward axis (NOTES section 8: nose up > 0).
    q = quaternion_from_axis_angle([1.0, 0.0, 0.0], math.radians(10.0))
    forward_nav = rotate_body_to_nav(q, [0.0, 1.0, 0.0])
    assert forward_nav[2] > 0.0
    assert math.degrees(quaternion_to_euler(q)[0]) == pytest.approx(10.0, abs=1e-12)


def test_a_90_degree_left_turn_is_plus_90_degrees_of_yaw():
    q = quaternion_from_axis_angle([0.0, 0.0, 1.0], math.radians(90.0))
    assert np.allclose(rotate_body_to_nav(q, [0.0, 1.0, 0.0]), [-1.0, 0.0, 0.0], atol=1e-15)
    assert math.degrees(quaternion_to_euler(q)[2]) == pytest.approx(90.0, abs=1e-12)


def test_positive_roll_puts_the_right_wing_down():
    q = euler_deg_to_quaternion(0.0, 30.0, 0.0)
    assert rotate_body_to_nav(q, [1.0, 0.0, 0.0])[2] == pytest.approx(-0.5, abs=1e-15)


def test_flat_and_still_specific_force_gives_zero_pitch_and_roll():
    pitch, roll, yaw = accel_mag_euler(0.0, 0.0, 256.0, 0.0, 0.3, -0.2)
    assert (pitch, roll, yaw) == (0.0, 0.0, 0.0)


def test_dcm_to_euler_rejects_a_bad_shape():
    with pytest.raises(FusionConfigError, match=r"dcm has shape \(3, 2\)"):
        dcm_to_euler(np.zeros((3, 2)))


def test_normalise_rejects_a_zero_quaternion():
    with pytest.raises(FusionConfigError, match="zero-length"):
        quaternion_normalise([0.0, 0.0, 0.0, 0.0])


def test_product_rejects_a_3_vector():
    with pytest.raises(FusionConfigError, match="last axis of length 4"):
        quaternion_product([1.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0])
