"""Calibration fits on synthetic data with known errors (seeded)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fusion import (
    EllipsoidCalibration,
    FusionConfigError,
    PerAxisCalibration,
    compare_mag_fits,
    field_norm_error,
    fit_accel_six_position,
    fit_gyro_bias,
    fit_mag_ellipsoid,
    fit_mag_min_max,
)

SEED = np.random.SeedSequence(541)


def six_positions(rng, bias, sensitivity, n=200, noise=1.0):
    """Raw LSB readings (N, 3) of a still accelerometer with each axis up, then down."""
    out = {}
    for axis, name in enumerate("xyz"):
        for sign, side in ((1.0, "up"), (-1.0, "down")):
            g = np.zeros(3)
            g[axis] = sign  # specific force in g along the axis held up
            out[f"{name}_{side}"] = bias + sensitivity * g + rng.normal(0, noise, (n, 3))
    return out


@settings(max_examples=30)
@given(st.tuples(*(st.floats(-40.0, 40.0),) * 3), st.tuples(*(st.floats(230.0, 282.0),) * 3))
def test_six_position_recovers_bias_and_scale(bias, sensitivity):
    bias, sensitivity = np.array(bias), np.array(sensitivity)
    rng = np.random.default_rng(SEED)
    cal = fit_accel_six_position(**six_positions(rng, bias, sensitivity))
    # eq. 1: bias to within the noise of a 200-sample mean; eq. 2: 256 LSB/g after correction
    assert np.allclose(cal.bias, bias, atol=0.3)
    assert np.allclose(cal.scale, 256.0 / sensitivity, rtol=2e-3)
    corrected = cal.apply_array(bias + sensitivity * np.array([0.0, 0.0, 1.0]))
    assert np.allclose(corrected, [0.0, 0.0, 256.0], atol=0.5)


def test_six_position_is_the_papers_formula():
    cal = fit_accel_six_position([270, 0, 0], [-250, 0, 0], [0, 258, 0], [0, -260, 0],
                                 [0, 0, 240], [0, 0, -280])
    assert cal.bias == (10.0, -1.0, -20.0)  # (a+ + a-) / 2
    assert cal.scale == (512 / 520, 512 / 518, 512 / 520)  # 512 / (a+ - a-)
    x, y, z = cal.apply((270.0, 258.0, 240.0))
    assert (x, y, z) == pytest.approx((256.0, 256.0, 256.0))


def test_six_position_rejects_swapped_positions():
    with pytest.raises(FusionConfigError, match="y_up mean"):
        fit_accel_six_position([270, 0, 0], [-250, 0, 0], [0, -260, 0], [0, 258, 0],
                               [0, 0, 240], [0, 0, -280])


def test_gyro_bias_is_the_still_mean():
    rng = np.random.default_rng(SEED)
    bias = np.array([0.02, -0.013, 0.004])
    still = bias + rng.normal(0, 0.003, (5000, 3))
    cal = fit_gyro_bias(still)
    assert np.allclose(cal.bias, bias, atol=1e-4)
    assert cal.apply((0.02, -0.013, 0.004)) == pytest.approx((0, 0, 0), abs=1e-4)
    assert np.allclose(cal.apply_array(still).mean(axis=0), 0.0, atol=1e-15)


def sphere_points(rng, n, radius):
    v = rng.normal(size=(n, 3))
    return radius * v / np.linalg.norm(v, axis=1, keepdims=True)


def test_min_max_recovers_hard_iron_and_axis_scales():
    rng = np.random.default_rng(SEED)
    offset = np.array([120.0, -80.0, 35.0])
    gains = np.array([1.0, 0.9, 1.15])
    raw = sphere_points(rng, 20000, 500.0) * gains + offset
    cal = fit_mag_min_max(raw)
    assert np.allclose(cal.bias, offset, atol=2.0)
    # eq. 6 as corrected: k_i = M_M / (max_i - min_i), M_M the largest span (here z)
    assert np.allclose(cal.scale, gains.max() / gains, rtol=5e-3)
    norms = np.linalg.norm(cal.apply_array(raw), axis=1)
    assert norms.std() / norms.mean() < 2e-3


def test_printed_eq6_would_not_make_a_sphere():
    # NOTES 8.6: M_M * M_m / (max - min) scales every axis by the extra factor M_m, so the
    # corrected spans are M_M * M_m instead of M_M; the evident formula gives spans of M_M.
    rng = np.random.default_rng(SEED)
    raw = sphere_points(rng, 5000, 300.0) * [1.0, 0.8, 1.2]
    cal = fit_mag_min_max(raw)
    spans = np.ptp(cal.apply_array(raw), axis=0)
    assert np.allclose(spans, np.ptp(raw, axis=0).max(), rtol=1e-12)


def soft_iron_data(rng, n=4000, radius=0.5, noise=0.002):
    a = rng.normal(size=(3, 3)) * 0.15
    soft = np.eye(3) + (a + a.T) / 2  # symmetric soft iron
    offset = rng.uniform(-0.2, 0.2, 3)
    raw = sphere_points(rng, n, radius) @ soft.T + offset + rng.normal(0, noise, (n, 3))
    return raw, soft, offset


def test_ellipsoid_fit_recovers_hard_and_soft_iron():
    rng = np.random.default_rng(SEED)
    raw, soft, offset = soft_iron_data(rng)
    cal = fit_mag_ellipsoid(raw, radius=0.5)
    assert np.allclose(cal.offset, offset, atol=5e-4)
    # W (S m + o - o) = m: W is the inverse of the symmetric soft-iron matrix
    assert np.allclose(np.array(cal.soft_iron) @ soft, np.eye(3), atol=3e-3)
    assert np.allclose(np.array(cal.soft_iron), np.array(cal.soft_iron).T, atol=1e-12)
    residual = np.linalg.norm(cal.apply_array(raw), axis=1) - 0.5
    assert np.sqrt(np.mean(residual**2)) < 0.005  # the corrected 0.002 noise, not a bias
    assert abs(residual.mean()) < 5e-4


def test_default_radius_keeps_the_ellipsoid_volume():
    rng = np.random.default_rng(SEED)
    raw, soft, _ = soft_iron_data(rng, noise=0.0)
    cal = fit_mag_ellipsoid(raw)
    radius = np.linalg.norm(cal.apply_array(raw), axis=1).mean()
    assert radius == pytest.approx(0.5 * abs(np.linalg.det(soft)) ** (1 / 3), rel=1e-9)


def test_report_compares_both_fits_on_soft_iron_data():
    rng = np.random.default_rng(SEED)
    raw, _, _ = soft_iron_data(rng)
    report = compare_mag_fits(raw)
    assert report.ellipsoid_norm_error < 0.01  # noise level: 0.002 / 0.5 per axis
    assert report.min_max_norm_error > 5 * report.ellipsoid_norm_error
    assert report.min_max_norm_error == field_norm_error(report.min_max, raw)
    uncorrected = PerAxisCalibration((0.0, 0.0, 0.0), (1.0, 1.0, 1.0))
    assert field_norm_error(uncorrected, raw) > report.min_max_norm_error


def test_scalar_apply_equals_array_apply():
    rng = np.random.default_rng(SEED)
    raw, _, _ = soft_iron_data(rng, n=50)
    for cal in (fit_mag_min_max(raw), fit_mag_ellipsoid(raw)):
        rows = [cal.apply(tuple(r)) for r in raw.tolist()]
        assert np.allclose(rows, cal.apply_array(raw), rtol=0, atol=1e-15)
        assert all(type(c) is float for c in rows[0])


def test_fits_are_frozen():
    cal = EllipsoidCalibration((0.0, 0.0, 0.0), ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)))
    with pytest.raises(AttributeError):
        cal.offset = (1.0, 0.0, 0.0)


@pytest.mark.parametrize("bad,match", [
    (np.zeros((5, 2)), r"samples has shape \(5, 2\)"),
    (np.full((20, 3), np.nan), "NaN or infinite"),
    (np.zeros((4, 3)), "at least 9"),
])
def test_ellipsoid_fit_rejects_bad_arrays(bad, match):
    with pytest.raises(FusionConfigError, match=match):
        fit_mag_ellipsoid(bad)


def test_ellipsoid_fit_rejects_planar_data():
    rng = np.random.default_rng(SEED)
    flat = sphere_points(rng, 100, 1.0)
    flat[:, 2] = 0.0
    with pytest.raises(FusionConfigError, match="ellipsoid"):
        fit_mag_ellipsoid(flat)


def test_min_max_rejects_data_without_rotation():
    with pytest.raises(FusionConfigError, match="varies on every axis"):
        fit_mag_min_max(np.tile([1.0, 2.0, 3.0], (10, 1)))
