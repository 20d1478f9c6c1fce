"""Unusable samples give a defined result and a flag; API misuse raises FusionConfigError."""

import math

import numpy as np
import pytest
from fusion_scenarios import attitude_error_deg, readings
from hypothesis import given, settings
from hypothesis import strategies as st

from fusion import (
    AccelMagEstimator,
    Float32Ops,
    FusionConfigError,
    FusionStatus,
    GyroIntegrator,
    Madgwick2011,
    Mahony,
    PaperFilter,
    euler_deg_to_quaternion,
)

MARG_FILTERS = [PaperFilter, Madgwick2011, Mahony]
ALL_FILTERS = [*MARG_FILTERS, GyroIntegrator, AccelMagEstimator]
GOOD = ((0.1, -0.05, 0.2), (0.4, -0.3, 9.7), (0.05, 0.37, -0.25))
BAD_VECTORS = [(0.0, 0.0, 0.0), (math.nan, 0.0, 1.0), (0.0, math.inf, 1.0), (-math.inf, 0, 0),
               (1e200, 1e200, 0.0)]  # the last: finite, but its squared length overflows


def is_unit(q):
    return all(math.isfinite(c) for c in q) and abs(math.fsum(c * c for c in q) - 1.0) < 1e-12


@pytest.mark.parametrize("make", MARG_FILTERS)
@pytest.mark.parametrize("bad", BAD_VECTORS)
def test_unusable_accelerometer_skips_the_correction(make, bad):
    filt = make()
    filt.update(*GOOD)
    q = filt.update(GOOD[0], bad, GOOD[2])
    assert filt.last_status == FusionStatus.ACCEL_INVALID
    assert is_unit(q)


@pytest.mark.parametrize("make", MARG_FILTERS)
@pytest.mark.parametrize("bad", BAD_VECTORS)
def test_unusable_field_skips_the_heading_correction(make, bad):
    filt = make()
    filt.update(*GOOD)
    q = filt.update(GOOD[0], GOOD[1], bad)
    assert filt.last_status == FusionStatus.MAG_INVALID
    assert is_unit(q)


@pytest.mark.parametrize("make", [*MARG_FILTERS, GyroIntegrator])
@pytest.mark.parametrize("bad", [(math.nan, 0.0, 0.0), (0.0, -math.inf, 0.0),
                                 (math.inf, -math.inf, 0.0)])
def test_unusable_gyro_is_taken_as_zero_rate(make, bad):
    start = euler_deg_to_quaternion(10.0, 20.0, 30.0)
    filt = make(initial_quaternion=start)
    q = filt.update(bad, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))  # nothing usable at all
    assert FusionStatus.GYRO_INVALID in filt.last_status
    assert np.allclose(q, start, atol=1e-15)


@pytest.mark.parametrize("make", [*MARG_FILTERS, GyroIntegrator])
def test_an_overflowing_rate_holds_the_attitude_and_is_flagged(make):
    filt = make()
    before = filt.update(*GOOD)
    q = filt.update((1e300, -1e300, 1e300), GOOD[1], GOOD[2])
    assert filt.last_status == FusionStatus.GYRO_INVALID
    assert q == before


def test_first_update_without_accelerometer_is_the_gyro_integration():
    gyro = (0.3, -0.2, 0.1)
    paper = PaperFilter()
    paper.update(gyro, (0.0, 0.0, 0.0), GOOD[2])
    integrator = GyroIntegrator()
    integrator.update(gyro)
    assert paper.quaternion == integrator.quaternion


def test_without_a_field_the_heading_is_held_and_the_tilt_corrected():
    q_true = euler_deg_to_quaternion(15.0, -10.0, 80.0)
    accel, _ = readings(q_true)
    filt = PaperFilter(initial_quaternion=euler_deg_to_quaternion(0.0, 0.0, 20.0))
    for _ in range(500):
        filt.update((0.0, 0.0, 0.0), tuple(accel), (math.nan, 0.0, 0.0))
    pitch, roll, yaw = filt.euler_deg
    assert abs(pitch - 15.0) < 0.5 and abs(roll + 10.0) < 0.5
    assert abs(yaw - 20.0) < 5.0  # gravity alone does not see heading


finite_or_not = st.floats(allow_nan=True, allow_infinity=True, width=64)
vectors = st.tuples(finite_or_not, finite_or_not, finite_or_not)


def usable(v):
    try:
        n2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2]
    except OverflowError:
        return False
    return 0.0 < n2 < math.inf


@settings(max_examples=200, deadline=None)
@given(st.sampled_from(MARG_FILTERS), st.lists(st.tuples(vectors, vectors, vectors), min_size=1,
                                               max_size=6))
def test_any_input_gives_a_unit_quaternion_and_honest_flags(make, samples):
    filt = make()
    for gyro, accel, mag in samples:
        q = filt.update(gyro, accel, mag)
        assert is_unit(q)
        status = filt.last_status
        assert (FusionStatus.ACCEL_INVALID in status) == (not usable(accel))
        assert (FusionStatus.MAG_INVALID in status) == (not usable(mag))
        if not math.isfinite(gyro[0] + gyro[1] + gyro[2]):
            assert FusionStatus.GYRO_INVALID in status
        assert all(math.isfinite(a) for a in filt.euler_deg)


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # float32 overflow of the inputs
def test_float32_mode_handles_bad_input_too():
    filt = PaperFilter(ops=Float32Ops())
    for bad in BAD_VECTORS:
        q = filt.update(bad, bad, bad)
        assert all(np.isfinite(q))
        expected = FusionStatus.ACCEL_INVALID | FusionStatus.MAG_INVALID
        if bad != (0.0, 0.0, 0.0):  # a zero rate is a valid rate; 1e200 overflows float32
            expected |= FusionStatus.GYRO_INVALID
        assert filt.last_status == expected


@pytest.mark.parametrize("make", ALL_FILTERS)
@pytest.mark.parametrize("period", [-0.01, 0.0, math.nan, math.inf, "fast", True])
def test_sample_period_must_be_positive(make, period):
    with pytest.raises(FusionConfigError, match="sample_period_s="):
        make(sample_period_s=period)


@pytest.mark.parametrize("kwargs,match", [
    ({"beta": -0.1}, r"beta=-0\.1 is negative"),
    ({"beta": math.nan}, "beta=nan is not finite"),
    ({"inclination_deg": 91.0}, r"inclination_deg=91\.0 is outside \[-90\.0, 90\.0\]"),
    ({"initial_quaternion": (0, 0, 0, 0)}, "initial_quaternion=.* has zero norm"),
    ({"initial_quaternion": (1, 0, 0)}, "initial_quaternion=.* is not a quaternion"),
])
def test_paper_filter_configuration_errors(kwargs, match):
    with pytest.raises(FusionConfigError, match=match):
        PaperFilter(**kwargs)


def test_other_configuration_errors():
    with pytest.raises(FusionConfigError, match="beta=-1"):
        Madgwick2011(beta=-1)
    with pytest.raises(FusionConfigError, match="reference_code_mag_slip='yes'"):
        Madgwick2011(reference_code_mag_slip="yes")
    with pytest.raises(FusionConfigError, match=r"kp=-0\.5"):
        Mahony(kp=-0.5)
    with pytest.raises(FusionConfigError, match="ki=nan"):
        Mahony(ki=math.nan)
    with pytest.raises(FusionConfigError, match=r"gyro=\(1, 2\) is not a 3-vector"):
        PaperFilter().reset(gyro=(1, 2))


@pytest.mark.parametrize("make", [*MARG_FILTERS, AccelMagEstimator])
@pytest.mark.parametrize("args,match", [
    (((1.0, 2.0), GOOD[1], GOOD[2]), r"gyro=\(1\.0, 2\.0\) is not a 3-vector"),
    ((GOOD[0], None, GOOD[2]), "accel=None is not a 3-vector"),
    ((GOOD[0], GOOD[1], (1.0, 2.0, 3.0, 4.0)), "mag=.* is not a 3-vector"),
    ((GOOD[0], GOOD[1], "xyz"), "mag='xyz' holds 'x'"),
])
def test_update_shape_errors_name_the_argument(make, args, match):
    with pytest.raises(FusionConfigError, match=match):
        make().update(*args)


def test_reset_restores_the_initial_attitude_and_clears_flags():
    start = euler_deg_to_quaternion(5.0, 6.0, 7.0)
    filt = PaperFilter(initial_quaternion=start)
    filt.update((math.nan, 0, 0), (0, 0, 0), (0, 0, 0))
    filt.reset()
    assert filt.last_status == FusionStatus.OK
    assert attitude_error_deg(filt.quaternion, start) < 1e-12
