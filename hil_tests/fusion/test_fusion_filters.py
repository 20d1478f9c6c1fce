"""Filters on noise-free data: static attitudes, convergence from a wrong start, tracking."""

import math

import numpy as np
import pytest
from fusion_scenarios import attitude_error_deg, readings, trajectory, wrap_deg

from fusion import (
    GyroIntegrator,
    Madgwick2011,
    Mahony,
    PaperFilter,
    euler_deg_to_quaternion,
    quaternion_from_axis_angle,
    quaternion_product,
    run_filter,
)

T = 0.01
SEED = 20150401


def static_run(filt, q_true, seconds):
    n = round(seconds / T)
    accel, mag = readings(q_true)
    return run_filter(filt, np.zeros((n, 3)), np.tile(accel, (n, 1)), np.tile(mag, (n, 1)))


def attitudes(count):
    rng = np.random.default_rng(np.random.SeedSequence(SEED))
    return [tuple(v) for v in np.column_stack((rng.uniform(-60, 60, count),
                                               rng.uniform(-180, 180, count),
                                               rng.uniform(-180, 180, count)))]


def wrong_start(q_true, degrees, axis=(1.0, 2.0, -1.0)):
    return quaternion_product(q_true, quaternion_from_axis_angle(axis, math.radians(degrees)))


def settled(result, q_true, window=500):
    quats = result.quaternion[-window:]
    err = attitude_error_deg(quats, q_true)
    mean_q = quats.mean(axis=0)
    mean_q /= np.linalg.norm(mean_q)
    return err.max(), float(attitude_error_deg(mean_q, q_true))


# The normalised gradient step moves the estimate by beta*T (quaternion units; 2 beta T of
# rotation) every sample, even at the minimum: with beta 0.8 at 100 Hz that is 0.46 deg, so a
# noise-free static estimate chatters instead of settling. We judge its mean and its swing.
@pytest.mark.parametrize("euler", attitudes(4))
def test_paper_filter_recovers_static_attitudes_within_its_step(euler):
    q_true = euler_deg_to_quaternion(*euler)
    filt = PaperFilter(beta=0.8, sample_period_s=T, initial_quaternion=wrong_start(q_true, 60))
    step_deg = math.degrees(0.8 * T)
    result = static_run(filt, q_true, 10.0)
    worst, mean = settled(result, q_true)
    # RK2 evaluates the gradient on both sides of the minimum, which damps the chatter: the
    # swing stays within one step and the mean within a quarter step.
    assert worst <= step_deg
    assert mean <= step_deg / 4
    mean_euler = result.euler_deg[-500:].mean(axis=0)
    if abs(euler[0]) < 45.0:  # Euler means are only meaningful away from gimbal lock
        assert np.all(np.abs(wrap_deg(mean_euler - np.array(euler))) <= step_deg / 4)


@pytest.mark.parametrize("euler", attitudes(4))
def test_madgwick2011_recovers_static_attitudes_within_its_step(euler):
    beta = 0.1
    q_true = euler_deg_to_quaternion(*euler)
    filt = Madgwick2011(beta=beta, sample_period_s=T, initial_quaternion=wrong_start(q_true, 60))
    worst, mean = settled(static_run(filt, q_true, 15.0), q_true)
    step_deg = math.degrees(beta * T)  # first-order: a full 2 beta T swing, mean within a step
    assert worst <= 2 * step_deg
    assert mean <= step_deg


@pytest.mark.parametrize("euler", attitudes(4))
def test_mahony_settles_on_static_attitudes(euler):
    q_true = euler_deg_to_quaternion(*euler)
    filt = Mahony(kp=1.0, sample_period_s=T, initial_quaternion=wrong_start(q_true, 60))
    err = attitude_error_deg(static_run(filt, q_true, 20.0).quaternion[-500:], q_true)
    # no normalised step: the error keeps decaying geometrically instead of chattering
    assert err.max() < 0.1
    assert np.all(np.diff(err) <= 1e-12)
    assert err[-1] < 0.5 * err[0]


def convergence_time(filt, q_true, seconds, threshold_deg=1.0):
    err = attitude_error_deg(static_run(filt, q_true, seconds).quaternion, q_true)
    below = np.nonzero(err < threshold_deg)[0]
    assert below.size and np.all(err[below[0]:] < threshold_deg), "did not converge and stay"
    return (below[0] + 1) * T


@pytest.mark.parametrize("make,beta", [(PaperFilter, 0.8), (Madgwick2011, 0.1),
                                       (Madgwick2011, 0.5)])
def test_gradient_filters_converge_at_their_rate_limit(make, beta):
    # The correction turns the estimate by at most 2 beta rad/s, so 60 deg cannot take less
    # than (60 - 1) deg / (2 beta); a sound gradient keeps it within a few times that.
    q_true = euler_deg_to_quaternion(20.0, -30.0, 100.0)
    filt = make(beta=beta, sample_period_s=T, initial_quaternion=wrong_start(q_true, 60))
    fastest = math.radians(59.0) / (2 * beta)
    t = convergence_time(filt, q_true, 4 * fastest + 1.0)
    assert fastest <= t <= 3 * fastest


def test_mahony_converges_with_its_time_constant():
    kp = 1.0
    q_true = euler_deg_to_quaternion(20.0, -30.0, 100.0)
    filt = Mahony(kp=kp, sample_period_s=T, initial_quaternion=wrong_start(q_true, 60))
    e_folds = math.log(60.0 / 1.0)
    t = convergence_time(filt, q_true, 20.0)
    assert 0.5 * e_folds / kp <= t <= 2 * e_folds / kp


def test_align_starts_at_the_accel_mag_attitude():
    q_true = euler_deg_to_quaternion(12.0, -25.0, 140.0)
    accel, mag = readings(q_true)
    filt = PaperFilter()
    filt.align(accel, mag)
    assert attitude_error_deg(filt.quaternion, q_true) < 1e-9


def turntable(seconds):
    t = np.arange(-T, seconds, T)
    q, rates = trajectory(t)
    accel, mag = readings(q)
    return q, rates, accel, mag


def test_paper_filter_tracks_the_turntable_motion():
    # Each gradient is taken at a quaternion and a sample of the same instant, so with exact
    # readings the estimate stays within one normalised step of the truth while the table moves
    # at up to ~3 rad/s (a one-sample timing slip would cost w T ~ 2 deg).
    q, rates, accel, mag = turntable(10.0)
    filt = PaperFilter(beta=0.8, sample_period_s=T)
    filt.reset(q[0], gyro=rates[0])
    err = attitude_error_deg(run_filter(filt, rates[1:], accel[1:], mag[1:]).quaternion, q[1:])
    assert err.max() <= math.degrees(0.8 * T)


def test_gyro_integrator_follows_the_turntable_without_correction():
    q, rates, accel, mag = turntable(10.0)
    filt = GyroIntegrator(sample_period_s=T)
    filt.reset(q[0], gyro=rates[0])
    err = attitude_error_deg(run_filter(filt, rates[1:], accel[1:], mag[1:]).quaternion, q[1:])
    assert err.max() < 0.1  # RK2 truncation only (second order in T), no sensor used


def test_paper_filter_with_a_wrong_inclination_settles_off_the_truth():
    # The paper's fixed magnetic reference: a field at another inclination biases the tilt.
    q_true = euler_deg_to_quaternion(0.0, 0.0, 30.0)
    accel, mag = readings(q_true, inclination_deg=55.0)
    n = 1000
    filt = PaperFilter(inclination_deg=34.17, initial_quaternion=q_true)
    result = run_filter(filt, np.zeros((n, 3)), np.tile(accel, (n, 1)), np.tile(mag, (n, 1)))
    assert attitude_error_deg(result.quaternion[-1], q_true) > 5.0
    matched = PaperFilter(inclination_deg=55.0, initial_quaternion=q_true)
    result = run_filter(matched, np.zeros((n, 3)), np.tile(accel, (n, 1)), np.tile(mag, (n, 1)))
    assert attitude_error_deg(result.quaternion[-1], q_true) < math.degrees(0.8 * T)


def test_mahony_integral_term_learns_a_gyro_bias():
    q_true = euler_deg_to_quaternion(10.0, -20.0, 45.0)
    accel, mag = readings(q_true)
    bias = np.array([0.02, -0.01, 0.015])
    n = 6000
    errors = {}
    for ki in (0.0, 0.2):
        filt = Mahony(kp=1.0, ki=ki, sample_period_s=T, initial_quaternion=q_true)
        result = run_filter(filt, np.tile(bias, (n, 1)), np.tile(accel, (n, 1)),
                            np.tile(mag, (n, 1)))
        errors[ki] = attitude_error_deg(result.quaternion[-1], q_true)
        if ki:
            assert np.allclose(filt.integral, -bias, atol=1e-6)
    # proportional only: the bias is balanced by a standing error of about |bias| / kp rad
    assert errors[0.0] > 0.5 * math.degrees(np.linalg.norm(bias))
    assert errors[0.2] < 1e-3
