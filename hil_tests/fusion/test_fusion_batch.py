"""Batch forms: run_filter over a recording and PaperFilterBank over many lanes.

run_filter and the bank's quaternions are compared bit for bit with scalar updates; the bank's
Euler angles within float rounding (numpy's arcsin/arctan2 may differ from math's in the last bit).
"""

import numpy as np
import pytest
from fusion_scenarios import readings, trajectory

from fusion import (
    AccelMagEstimator,
    Float32Ops,
    FusionConfigError,
    GyroIntegrator,
    Madgwick2011,
    Mahony,
    PaperFilter,
    PaperFilterBank,
    run_filter,
)

SEED = np.random.SeedSequence(1000)


def recordings(n, lanes, bad_samples=True):
    rng = np.random.default_rng(SEED)
    period = 0.01
    out = []
    for _ in range(lanes):
        q, rates = trajectory(np.arange(n) * period, phase=tuple(rng.uniform(0, 6, 3)))
        accel, mag = readings(q)
        out.append((rates + rng.normal(0, 0.01, rates.shape),
                    accel + rng.normal(0, 0.05, accel.shape),
                    mag + rng.normal(0, 0.003, mag.shape)))
    gyro, accel, mag = (np.stack([o[i] for o in out], axis=1) for i in range(3))
    if bad_samples:
        accel[5, 0] = 0.0
        mag[7, 1 % lanes] = np.nan
        gyro[9, 2 % lanes] = np.inf
        accel[0, 3 % lanes] = np.nan  # the very first sample of a lane
        mag[12, 0] = np.inf
    return gyro, accel, mag


@pytest.mark.parametrize("make", [PaperFilter, Madgwick2011, Mahony, GyroIntegrator,
                                  AccelMagEstimator])
def test_run_filter_is_bit_for_bit_the_scalar_loop(make):
    gyro, accel, mag = (a[:, 0] for a in recordings(120, 1))
    batch = run_filter(make(), gyro, accel, mag)
    filt = make()
    for k, (g, a, m) in enumerate(zip(gyro.tolist(), accel.tolist(), mag.tolist(), strict=True)):
        assert tuple(batch.quaternion[k]) == filt.update(g, a, m)
        assert tuple(batch.euler_deg[k]) == filt.euler_deg
        assert batch.status[k] == filt.last_status


@pytest.mark.parametrize("dtype,ops", [(np.float64, None), (np.float32, Float32Ops())])
def test_bank_lanes_are_bit_for_bit_scalar_filters(dtype, ops):
    lanes = 5
    gyro, accel, mag = (a.astype(dtype) for a in recordings(150, lanes))
    betas = np.linspace(0.2, 1.4, lanes)
    bank = PaperFilterBank(lanes, beta=betas, inclination_deg=34.17, dtype=dtype)
    result = bank.run(gyro, accel, mag)
    assert result.quaternion.dtype == dtype and result.quaternion.shape == (150, lanes, 4)
    for lane in range(lanes):
        single = run_filter(PaperFilter(beta=float(betas[lane]), ops=ops),
                            gyro[:, lane], accel[:, lane], mag[:, lane])
        assert np.array_equal(single.quaternion, result.quaternion[:, lane])
        assert np.array_equal(single.status, result.status[:, lane])
        assert np.allclose(single.euler_deg, result.euler_deg[:, lane], rtol=0,
                           atol=1e-12 if dtype == np.float64 else 1e-4)
    assert result.status[5, 0] and result.status[0, 3] and result.status[9, 2]


def test_bank_update_streams_the_same_as_run():
    gyro, accel, mag = recordings(40, 3)
    bank = PaperFilterBank(3)
    result = bank.run(gyro, accel, mag)
    stream = PaperFilterBank(3)
    for k in range(40):
        q = stream.update(gyro[k], accel[k], mag[k])
        assert np.array_equal(q, result.quaternion[k])
        assert np.array_equal(stream.last_status, result.status[k])
    assert np.array_equal(stream.euler_deg, result.euler_deg[-1])


def test_shared_recording_and_per_lane_inclination():
    gyro, accel, mag = (a[:, 0] for a in recordings(60, 1, bad_samples=False))
    inclinations = np.array([10.0, 34.17, 60.0])
    result = PaperFilterBank(3, inclination_deg=inclinations).run(gyro, accel, mag)
    for lane, inclination in enumerate(inclinations):
        single = run_filter(PaperFilter(inclination_deg=inclination), gyro, accel, mag)
        assert np.array_equal(single.quaternion, result.quaternion[:, lane])


def test_bank_reset_and_initial_attitude():
    gyro, accel, mag = recordings(30, 2, bad_samples=False)
    start = np.array([[0.9, 0.1, 0.0, 0.42], [1.0, 0.0, 0.0, 0.0]])
    bank = PaperFilterBank(2, initial_quaternion=start)
    first = bank.run(gyro, accel, mag)
    bank.reset()
    again = bank.run(gyro, accel, mag)
    assert np.array_equal(first.quaternion, again.quaternion)
    single = run_filter(PaperFilter(initial_quaternion=start[0]), gyro[:, 0], accel[:, 0],
                        mag[:, 0])
    assert np.array_equal(single.quaternion, first.quaternion[:, 0])


@pytest.mark.parametrize("kwargs,match", [
    ({"n_filters": 0}, "n_filters=0"),
    ({"n_filters": 2, "beta": [0.1, -0.2]}, "beta=-0.2"),
    ({"n_filters": 2, "beta": [0.1, 0.2, 0.3]}, r"beta has shape \(3,\)"),
    ({"n_filters": 2, "inclination_deg": 95.0}, "inclination_deg=95.0"),
    ({"n_filters": 2, "dtype": np.int32}, "dtype"),
    ({"n_filters": 2, "sample_period_s": -0.01}, "sample_period_s=-0.01"),
    ({"n_filters": 2, "initial_quaternion": np.zeros(4)}, "zero norm"),
])
def test_bank_configuration_errors(kwargs, match):
    with pytest.raises(FusionConfigError, match=match):
        PaperFilterBank(**kwargs)


def test_bank_and_run_filter_shape_errors():
    bank = PaperFilterBank(4)
    with pytest.raises(FusionConfigError, match=r"accel has shape \(5, 3, 3\)"):
        bank.run(np.zeros((5, 4, 3)), np.zeros((5, 3, 3)), np.zeros((5, 4, 3)))
    with pytest.raises(FusionConfigError, match=r"gyro has shape \(2, 3\)"):
        bank.update(np.zeros((2, 3)), np.zeros(3), np.zeros(3))
    with pytest.raises(FusionConfigError, match=r"mag has shape \(4, 3\); allowed: \(5, 3\)"):
        run_filter(PaperFilter(), np.zeros((5, 3)), np.zeros((5, 3)), np.zeros((4, 3)))
