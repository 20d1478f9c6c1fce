"""Gyro kinematics: eq. 11 (third row corrected) and RK2 integration (eq. 12, corrected K's)."""

import numpy as np
import pytest
from fusion_scenarios import attitude_error_deg, trajectory
from hypothesis import given, settings
from hypothesis import strategies as st

from fusion import (
    GyroIntegrator,
    quaternion_angle,
    quaternion_from_axis_angle,
    quaternion_normalise,
    quaternion_product,
    quaternion_rate,
)

T = 0.01

unit_axes = st.tuples(*(st.floats(-1.0, 1.0),) * 3).filter(
    lambda v: sum(c * c for c in v) > 0.05
).map(lambda v: np.asarray(v) / np.linalg.norm(v))


def integrate(rates, period=T, q0=None, w0=None):
    f = GyroIntegrator(sample_period_s=period)
    f.reset(q0, gyro=w0)
    out = []
    for w in np.asarray(rates).tolist():
        out.append(f.update(w))
    return np.array(out)


def first_order(q0, rates, period):
    """Forward Euler from t_k to t_k+1 with w(t_k), normalised (the first-order baseline)."""
    q = np.asarray(q0, dtype=np.float64)
    out = []
    for w in np.asarray(rates)[:-1]:
        q = quaternion_normalise(q + period * quaternion_rate(q, w))
        out.append(q)
    return np.array(out)


def rk2_constant_rate_error_rad(rate, duration, period):
    """Angle error of normalised RK2 at a constant rate: theta^3/24 per step (theta = w T)."""
    return duration * rate**3 * period**2 / 24.0


@settings(max_examples=60, deadline=None)
@given(unit_axes, st.floats(0.05, 5.0), st.floats(0.2, 3.0))
def test_constant_rate_rotates_by_rate_times_time_about_that_axis(axis, rate, duration):
    n = round(duration / T)
    q = integrate(np.tile(rate * axis, (n, 1)))[-1]
    expected = quaternion_from_axis_angle(axis, rate * n * T)
    bound = rk2_constant_rate_error_rad(rate, n * T, T) * 1.05 + 1e-13 * n
    assert quaternion_angle(q, expected) <= bound
    # the vector part stays on the axis: no rotation about any other axis
    assert np.linalg.norm(np.cross(q[1:], axis)) <= bound


def test_constant_rate_error_is_the_second_order_rk2_error():
    # With K = Omega q (no 1/2, NOTES 8.5) the angle would double; with first-order integration
    # the per-step error would be theta^2/2 away from unit length. RK2 leaves theta^3/24.
    rate, n = 3.0, 400
    q = integrate(np.tile([rate, 0.0, 0.0], (n, 1)))[-1]
    err = quaternion_angle(q, quaternion_from_axis_angle([1.0, 0.0, 0.0], rate * n * T))
    assert err == pytest.approx(rk2_constant_rate_error_rad(rate, n * T, T), rel=0.02)


def test_quaternion_rate_matches_the_derivative_of_a_body_rate_rotation():
    # q(t) = q0 (x) exp(w t / 2) for a constant body rate w: q_dot(0) = 1/2 q0 (x) (0, w).
    q0 = quaternion_normalise([0.8, -0.3, 0.4, 0.35])
    w = np.array([0.7, -0.2, 0.5])
    h = 1e-6
    rate = np.linalg.norm(w)

    def q_at(t):
        return quaternion_product(q0, quaternion_from_axis_angle(w, rate * t))

    numeric = (q_at(h) - q_at(-h)) / (2 * h)
    assert np.allclose(quaternion_rate(q0, w), numeric, atol=1e-9)


def test_printed_third_row_of_eq11_would_not_match():
    # NOTES 8.4: the printed row gives q2_dot = 1/2 (w_y q0 - w_z q1 - w_x q3).
    q0, q1, q2, q3 = quaternion_normalise([0.8, -0.3, 0.4, 0.35])
    wx, wy, wz = 0.7, -0.2, 0.5
    printed = 0.5 * (wy * q0 - wz * q1 - wx * q3)
    corrected = quaternion_rate([q0, q1, q2, q3], [wx, wy, wz])[2]
    assert corrected == pytest.approx(0.5 * (wy * q0 - wz * q1 + wx * q3), abs=1e-16)
    assert abs(printed - corrected) > 0.1


def test_rk2_beats_first_order_on_the_turntable_trajectory():
    errors = {}
    for period in (0.02, 0.01):
        t = np.arange(0.0, 4.0 + period / 2, period)
        q_true, rates = trajectory(t)
        # update k advances from t_k-1 to t_k with w(t_k-1) (previous sample) and w(t_k); the
        # start is the attitude and rate one period before the first sample fed.
        rk2 = integrate(rates[1:], period, q0=q_true[0], w0=rates[0])
        euler1 = first_order(q_true[0], rates, period)
        # worst error over the run (the end point of a periodic motion can hide errors)
        errors[period] = (attitude_error_deg(rk2, q_true[1:]).max(),
                          attitude_error_deg(euler1, q_true[1:]).max())
    rk2_fine, first_fine = errors[0.01]
    rk2_coarse, first_coarse = errors[0.02]
    assert rk2_fine < first_fine / 20.0
    # observed order: halving T divides the RK2 error by ~4 and the first-order error by ~2
    assert 3.0 < rk2_coarse / rk2_fine < 5.0
    assert 1.5 < first_coarse / first_fine < 2.5


@settings(max_examples=50, deadline=None)
@given(st.lists(st.tuples(*(st.floats(-20.0, 20.0),) * 3), min_size=1, max_size=200))
def test_norm_is_preserved(rates):
    q = integrate(rates)
    assert np.allclose(np.linalg.norm(q, axis=1), 1.0, atol=4e-16)


def test_zero_rate_holds_the_attitude_exactly():
    q0 = tuple(quaternion_normalise([0.5, 0.1, -0.7, 0.2]))
    q = integrate(np.zeros((100, 3)), q0=q0)
    assert np.all(q == np.array(q0))


def test_first_update_uses_the_new_sample_for_both_rk2_stages():
    f = GyroIntegrator()
    f.update((1.0, 0.0, 0.0))
    g = GyroIntegrator()
    g.update((1.0, 0.0, 0.0))
    g.reset()
    g.update((1.0, 0.0, 0.0))
    assert f.quaternion == g.quaternion
    expected = quaternion_from_axis_angle([1, 0, 0], T)
    assert quaternion_angle(f.quaternion, expected) <= rk2_constant_rate_error_rad(1.0, T, T) * 1.1
