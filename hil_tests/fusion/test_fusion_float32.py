"""Single-precision mode: the same filter code on numpy.float32 values (Float32Ops)."""

import math
import struct

import numpy as np
import pytest
from fusion_scenarios import attitude_error_deg, readings, trajectory
from hypothesis import given
from hypothesis import strategies as st

from fusion import (
    Float32Ops,
    FusionConfigError,
    GyroIntegrator,
    Madgwick2011,
    Mahony,
    PaperFilter,
    fast_inv_sqrt_f32,
    run_filter,
)

FILTERS = [PaperFilter, Madgwick2011, Mahony, GyroIntegrator]


def noisy_turntable(seconds=10.0, period=0.01, seed=32):
    rng = np.random.default_rng(np.random.SeedSequence(seed))
    q, rates = trajectory(np.arange(0.0, seconds, period))
    accel, mag = readings(q)
    return (rates + rng.normal(0, 0.004, rates.shape), accel + rng.normal(0, 0.04, accel.shape),
            mag + rng.normal(0, 0.002, mag.shape))


@pytest.mark.parametrize("make", FILTERS)
def test_float32_state_and_outputs_are_single_precision(make):
    filt = make(ops=Float32Ops())
    q = filt.update((0.1, -0.2, 0.3), (0.5, 0.2, 9.7), (0.1, 0.35, -0.25))
    assert all(type(c) is np.float32 for c in q)
    assert all(type(c) is np.float32 for c in filt.euler_deg)


@pytest.mark.parametrize("make", FILTERS)
def test_float32_tracks_float64_closely_but_not_bit_for_bit(make):
    gyro, accel, mag = noisy_turntable()
    double = run_filter(make(), gyro, accel, mag).quaternion
    single = run_filter(make(ops=Float32Ops()), gyro, accel, mag).quaternion
    diff = attitude_error_deg(double, single)
    assert diff.max() < 0.01  # single rounding (6e-8) accumulated over 1000 steps
    assert diff.max() > 0.0


def test_fast_inverse_square_root_shifts_the_paper_filter():
    # 0.18 % normalisation errors distort the non-homogeneous predictions (17), (19): the
    # firmware's choice of inverse square root is visible in the attitude.
    gyro, accel, mag = noisy_turntable()
    exact = run_filter(PaperFilter(ops=Float32Ops("exact")), gyro, accel, mag).quaternion
    fast = run_filter(PaperFilter(ops=Float32Ops("fast")), gyro, accel, mag).quaternion
    double = run_filter(PaperFilter(), gyro, accel, mag).quaternion
    assert attitude_error_deg(fast, double).max() > 10 * attitude_error_deg(exact, double).max()
    assert np.allclose(np.linalg.norm(fast.astype(np.float64), axis=1), 1.0, atol=4e-3)


def quake_inv_sqrt(x):
    """The bit trick written with struct, every float operation rounded to single precision."""
    f32 = np.float32
    bits = struct.unpack("<I", struct.pack("<f", x))[0]
    y = f32(struct.unpack("<f", struct.pack("<I", (0x5F3759DF - (bits >> 1)) & 0xFFFFFFFF))[0])
    half_x = f32(0.5) * f32(x)
    return y * (f32(1.5) - half_x * y * y)


@given(st.floats(1e-30, 1e30))
def test_fast_inv_sqrt_is_the_bit_trick_with_one_newton_step(x):
    x = float(np.float32(x))
    got = fast_inv_sqrt_f32(x)
    assert type(got) is np.float32
    assert got == quake_inv_sqrt(x)
    assert abs(float(got) * math.sqrt(x) - 1.0) < 0.00176


def test_unknown_inverse_square_root_is_rejected():
    with pytest.raises(FusionConfigError, match="inv_sqrt='newton'"):
        Float32Ops("newton")
