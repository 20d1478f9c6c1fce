"""PaperFilter against a plain transcription of the paper's equations (as corrected).

The reference below is written from the equations, not from fusion's code: the DCM of eq. 13,
the predictions a~ = C^T (0, 0, -1) (eq. 17) and m~ = C^T (0, cos d, -sin d) (eq. 19), the error
vector (eq. 18, 20), the Jacobian of that error taken by central differences (exact for a
quadratic, so no hand-derived gradient is shared), the normalised step (eq. 21-23), the corrected
Omega of eq. 11 and Heun's RK2 of eq. 12 applied to q_dot_est with the samples at both ends.
"""

import math

import numpy as np
from fusion_scenarios import attitude_error_deg, readings, trajectory
from hypothesis import given, settings
from hypothesis import strategies as st

from fusion import PaperFilter, quaternion_from_axis_angle, quaternion_product, run_filter


def dcm_eq13(q):
    q0, q1, q2, q3 = q
    return np.array([
        [1 - 2 * q2**2 - 2 * q3**2, 2 * (q1 * q2 - q0 * q3), 2 * (q1 * q3 + q0 * q2)],
        [2 * (q1 * q2 + q0 * q3), 1 - 2 * q1**2 - 2 * q3**2, 2 * (q2 * q3 - q0 * q1)],
        [2 * (q1 * q3 - q0 * q2), 2 * (q2 * q3 + q0 * q1), 1 - 2 * q1**2 - 2 * q2**2],
    ])


def omega_eq11(w):
    wx, wy, wz = w
    return np.array([[0, -wx, -wy, -wz],
                     [wx, 0, wz, -wy],
                     [wy, -wz, 0, wx],  # third row ends in +w_x (NOTES 8.4)
                     [wz, wy, -wx, 0]])


def paper_reference(gyro, accel, mag, beta, inclination_deg, period, q_start):
    d = math.radians(inclination_deg)
    gravity_n = np.array([0.0, 0.0, -1.0])
    field_n = np.array([0.0, math.cos(d), -math.sin(d)])

    def error(q, a, m):  # eq. 18 and 20
        c_nb = dcm_eq13(q).T
        return np.concatenate((a - c_nb @ gravity_n, m - c_nb @ field_n))

    def q_dot_est(w, q, a, m):  # eq. 11 (with 1/2, NOTES 8.5) and eq. 23
        h = 1e-3
        jac = np.column_stack([(error(q + h * e, a, m) - error(q - h * e, a, m)) / (2 * h)
                               for e in np.eye(4)])
        grad = jac.T @ error(q, a, m)
        return 0.5 * omega_eq11(w) @ q - beta * grad / np.linalg.norm(grad)

    samples = []
    for w, f, m in zip(gyro, accel, mag, strict=True):
        samples.append((np.asarray(w), -np.asarray(f) / np.linalg.norm(f),  # a^b = -f
                        np.asarray(m) / np.linalg.norm(m)))
    q = np.asarray(q_start, dtype=np.float64)
    previous = samples[0]
    out = []
    for current in samples:
        k1 = q_dot_est(*previous[:1], q, *previous[1:])
        k2 = q_dot_est(current[0], q + k1 * period, *current[1:])
        q = q + (k1 + k2) * period / 2  # eq. 12
        q = q / np.linalg.norm(q)
        out.append(q)
        previous = current
    return np.array(out)


def noisy_turntable(seed, period, n, inclination, noise, **motion):
    rng = np.random.default_rng(np.random.SeedSequence(seed))
    t = np.arange(n) * period
    q_true, rates = trajectory(t, **motion)
    accel, mag = readings(q_true, inclination)
    gyro = rates + rng.normal(0.0, noise, rates.shape)
    accel = accel + rng.normal(0.0, noise * 9.8, accel.shape)
    mag = mag + rng.normal(0.0, noise * 0.45, mag.shape)
    return q_true, gyro, accel, mag, rng


def compare(beta, inclination, period, start, gyro, accel, mag):
    filt = PaperFilter(beta=beta, inclination_deg=inclination, sample_period_s=period,
                       initial_quaternion=start)
    ours = run_filter(filt, gyro, accel, mag).quaternion
    reference = paper_reference(gyro, accel, mag, beta, inclination, period, start)
    return attitude_error_deg(ours, reference).max()


# Any motion, start, inclination, gain and rate agree within 0.05 deg, for measurement noise of at
# least half the normalised step beta*T. Where the step is several times the noise (from ~3x on
# static data) the estimate hops around an almost noise-free minimum on which grad/|grad| turns
# with every rounding: any two implementations then part ways at the last bit and the chatter
# amplifies it (each still stays within its step of the truth, see test_fusion_filters.py).
@settings(max_examples=25, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    beta=st.floats(0.05, 2.0),
    inclination=st.floats(-70.0, 70.0),
    period=st.floats(0.002, 0.04),
    amplitude=st.tuples(*(st.floats(0.0, 40.0),) * 3),
    frequency=st.tuples(*(st.floats(0.05, 2.0),) * 3),
    offset=st.tuples(st.floats(-50.0, 50.0), st.floats(-180.0, 180.0), st.floats(-180.0, 180.0)),
    noise_per_step=st.floats(0.5, 5.0),
    start_error_deg=st.floats(0.0, 90.0),
)
def test_paper_filter_follows_the_papers_equations(seed, beta, inclination, period, amplitude,
                                                   frequency, offset, noise_per_step,
                                                   start_error_deg):
    noise = min(0.05, noise_per_step * beta * period)
    q_true, gyro, accel, mag, rng = noisy_turntable(
        seed, period, 150, inclination, noise, amplitude_deg=amplitude, frequency_hz=frequency,
        offset_deg=offset)
    start = quaternion_product(q_true[0], quaternion_from_axis_angle(
        rng.normal(size=3), math.radians(start_error_deg)))
    assert compare(beta, inclination, period, start, gyro, accel, mag) < 0.05


def test_paper_filter_follows_the_papers_equations_over_a_long_paper_run():
    # 100 Hz, beta 0.8 (step 0.008), noise 0.4 % of the field: about one ADXL345 LSB in 256
    period, noise = 0.01, 0.004
    q_true, gyro, accel, mag, _ = noisy_turntable(2015, period, 2000, 34.17, noise)
    assert compare(0.8, 34.17, period, q_true[0], gyro, accel, mag) < 0.05


def test_the_reference_itself_tracks_the_truth():
    # Guards the reference against sharing a mistake with the filter: it must estimate the truth.
    period = 0.01
    t = np.arange(-period, 3.0, period)
    q_true, rates = trajectory(t)
    accel, mag = readings(q_true)
    est = paper_reference(rates[1:], accel[1:], mag[1:], 0.8, 34.17, period, q_true[0])
    assert attitude_error_deg(est, q_true[1:]).max() < math.degrees(0.8 * period)


@settings(max_examples=50, deadline=None)
@given(q=st.tuples(*(st.floats(-1.0, 1.0),) * 4).filter(lambda v: sum(c * c for c in v) > 0.1),
       a=st.tuples(*(st.floats(-1.0, 1.0),) * 3).filter(lambda v: sum(c * c for c in v) > 0.1),
       m=st.tuples(*(st.floats(-1.0, 1.0),) * 3).filter(lambda v: sum(c * c for c in v) > 0.1),
       inclination=st.floats(-80.0, 80.0), beta=st.floats(0.01, 3.0))
def test_one_correction_is_beta_times_the_unit_gradient(q, a, m, inclination, beta):
    q = np.asarray(q) / np.linalg.norm(q)
    a = np.asarray(a) / np.linalg.norm(a)
    m = np.asarray(m) / np.linalg.norm(m)
    d = math.radians(inclination)

    def objective(qq):  # f(q) = 1/2 |(e_a, e_m)|^2 with eq. 17-20
        c_nb = dcm_eq13(qq).T
        field = [0.0, math.cos(d), -math.sin(d)]
        e = np.concatenate((a - c_nb @ [0.0, 0.0, -1.0], m - c_nb @ field))
        return 0.5 * e @ e

    h = 1e-6
    grad = np.array([(objective(q + h * e) - objective(q - h * e)) / (2 * h) for e in np.eye(4)])
    if np.linalg.norm(grad) < 1e-4:
        return  # direction undefined at a minimum
    filt = PaperFilter(beta=beta, inclination_deg=inclination)
    got = np.array(filt.correction(*q, *a, *m))
    assert np.allclose(got, beta * grad / np.linalg.norm(grad), atol=1e-6 * beta)
