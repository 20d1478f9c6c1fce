"""Madgwick2011 against ahrs.filters.Madgwick and against the slip of the widely copied C code.

ahrs (an independent implementation of Madgwick's report) updates a quaternion that maps sensor
vectors into Madgwick's own earth frame, North-West-Up with x along the horizontal field; fed our
Right-Forward-Up body readings it must agree with ``quaternion_nwu``, and our body->ENU output
must be Rz(+90 deg) of it. ahrs returns its input unchanged when the gyro reading is exactly zero,
so the data here always carry gyro noise.
"""

import math

import numpy as np
import pytest
from ahrs.filters import Madgwick
from fusion_scenarios import attitude_error_deg, readings, trajectory
from hypothesis import given, settings
from hypothesis import strategies as st

from fusion import Madgwick2011, euler_deg_to_quaternion, quaternion_product, run_filter

Z90 = np.array([math.cos(math.pi / 4), 0.0, 0.0, math.sin(math.pi / 4)])


def madgwick_reference(q, gyro, accel, mag, beta, period, field_scale=1.0):
    """Madgwick's MARG update written from the report (test-only, plain numpy).

    ``field_scale`` multiplies the on-line reference (b_x, b_z): 1 is the report, 0.5 is the C
    code whose "2 b" variables hold b.
    """
    q0, q1, q2, q3 = q
    a = accel / np.linalg.norm(accel)
    m = mag / np.linalg.norm(mag)
    c = np.array([
        [1 - 2 * (q2 * q2 + q3 * q3), 2 * (q1 * q2 - q0 * q3), 2 * (q1 * q3 + q0 * q2)],
        [2 * (q1 * q2 + q0 * q3), 1 - 2 * (q1 * q1 + q3 * q3), 2 * (q2 * q3 - q0 * q1)],
        [2 * (q1 * q3 - q0 * q2), 2 * (q2 * q3 + q0 * q1), 1 - 2 * (q1 * q1 + q2 * q2)],
    ])
    h = c @ m
    bx, bz = field_scale * math.hypot(h[0], h[1]), field_scale * h[2]
    f = np.concatenate((c.T @ [0.0, 0.0, 1.0] - a, c.T @ [bx, 0.0, bz] - m))
    jac = np.array([
        [-2 * q2, 2 * q3, -2 * q0, 2 * q1],
        [2 * q1, 2 * q0, 2 * q3, 2 * q2],
        [0, -4 * q1, -4 * q2, 0],
        [-2 * bz * q2, 2 * bz * q3, -4 * bx * q2 - 2 * bz * q0, -4 * bx * q3 + 2 * bz * q1],
        [-2 * bx * q3 + 2 * bz * q1, 2 * bx * q2 + 2 * bz * q0, 2 * bx * q1 + 2 * bz * q3,
         -2 * bx * q0 + 2 * bz * q2],
        [2 * bx * q2, 2 * bx * q3 - 4 * bz * q1, 2 * bx * q0 - 4 * bz * q2, 2 * bx * q1],
    ])
    s = jac.T @ f
    w = np.concatenate(([0.0], gyro))
    q_dot = 0.5 * quaternion_product(q, w) - beta * s / np.linalg.norm(s)
    q = q + q_dot * period
    return q / np.linalg.norm(q)


def noisy_run(seed, n, period, inclination, noise=0.01):
    rng = np.random.default_rng(np.random.SeedSequence(seed))
    t = np.arange(n) * period
    q_true, rates = trajectory(t)
    accel, mag = readings(q_true, inclination)
    gyro = rates + rng.normal(0.0, noise, rates.shape)
    accel = accel + rng.normal(0.0, noise * 9.8, accel.shape)
    mag = mag + rng.normal(0.0, noise * 0.45, mag.shape)
    return q_true, gyro, accel, mag


def ours_nwu(filt, gyro, accel, mag):
    out = []
    for g, a, m in zip(gyro.tolist(), accel.tolist(), mag.tolist(), strict=True):
        filt.update(g, a, m)
        out.append(filt.quaternion_nwu)
    return np.array(out)


@settings(max_examples=10, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), beta=st.floats(0.01, 1.0),
       period=st.floats(0.005, 0.02), inclination=st.floats(-70.0, 70.0))
def test_matches_ahrs_madgwick_in_its_frame_and_ours(seed, beta, period, inclination):
    _, gyro, accel, mag = noisy_run(seed, 200, period, inclination)
    start_enu = euler_deg_to_quaternion(5.0, -10.0, 40.0)
    filt = Madgwick2011(beta=beta, sample_period_s=period, initial_quaternion=start_enu)
    start_nwu = np.array(filt.quaternion_nwu)
    ahrs = Madgwick(gain=beta, Dt=period)
    q = start_nwu
    expected = []
    for g, a, m in zip(gyro, accel, mag, strict=True):
        q = ahrs.updateMARG(q, gyr=g, acc=a, mag=m)
        expected.append(q)
    expected = np.array(expected)
    result = run_filter(Madgwick2011(beta=beta, sample_period_s=period,
                                     initial_quaternion=start_enu), gyro, accel, mag)
    assert attitude_error_deg(ours_nwu(filt, gyro, accel, mag), expected).max() < 0.01
    enu_from_ahrs = quaternion_product(Z90, expected)
    assert attitude_error_deg(result.quaternion, enu_from_ahrs).max() < 0.01


@pytest.mark.parametrize("slip", [False, True])
def test_the_c_code_slip_is_the_only_difference(slip):
    period, beta = 0.01, 0.2
    _, gyro, accel, mag = noisy_run(7, 300, period, 50.0)
    filt = Madgwick2011(beta=beta, sample_period_s=period, reference_code_mag_slip=slip)
    q = np.array(filt.quaternion_nwu)
    ours = ours_nwu(filt, gyro, accel, mag)
    ref = []
    for g, a, m in zip(gyro, accel, mag, strict=True):
        q = madgwick_reference(q, g, a, m, beta, period, field_scale=0.5 if slip else 1.0)
        ref.append(q)
    assert attitude_error_deg(ours, np.array(ref)).max() < 0.01


def test_the_slip_changes_the_estimate():
    period = 0.01
    q_true = euler_deg_to_quaternion(10.0, 20.0, -60.0)
    accel, mag = readings(q_true, 50.0)
    n = 3000
    runs = {}
    for slip in (False, True):
        filt = Madgwick2011(beta=0.2, sample_period_s=period, reference_code_mag_slip=slip)
        runs[slip] = run_filter(filt, np.full((n, 3), 1e-4), np.tile(accel, (n, 1)),
                                np.tile(mag, (n, 1))).quaternion
    assert attitude_error_deg(runs[False][-1], q_true) < 0.2
    assert attitude_error_deg(runs[True][-1], runs[False][-1]) > 0.01


def test_a_zero_gyro_reading_still_corrects():
    # ahrs returns early on an exactly zero gyro; the algorithm itself does not.
    q_true = euler_deg_to_quaternion(0.0, 30.0, 0.0)
    accel, mag = readings(q_true)
    filt = Madgwick2011(beta=0.5)
    filt.update((0.0, 0.0, 0.0), tuple(accel), tuple(mag))
    assert filt.quaternion != (1.0, 0.0, 0.0, 0.0)


def test_output_is_body_to_enu():
    q_true = euler_deg_to_quaternion(0.0, 0.0, 90.0)  # facing west
    accel, mag = readings(q_true)
    filt = Madgwick2011(beta=0.5)
    filt.align(accel, mag)
    assert attitude_error_deg(filt.quaternion, q_true) < 1e-9
    n = 500
    result = run_filter(filt, np.full((n, 3), 1e-6), np.tile(accel, (n, 1)), np.tile(mag, (n, 1)))
    assert result.euler_deg[-1][2] == pytest.approx(90.0, abs=0.5)
