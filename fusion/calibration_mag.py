"""Magnetometer calibration: the paper's min/max method and a least-squares ellipsoid fit.

Min/max (paper section 2.3, eq. 6 corrected, NOTES 8.6):
  (5) bias_i = (max_i + min_i) / 2
  (6) k_i = M_M / (max_i - min_i),  M_M = max over axes of (max_i - min_i)
  (7) m_true_i = (m_i - bias_i) k_i
Ellipsoid (too heavy for the paper's MCU, here for comparison): fit the quadric
  x^T A x + 2 b^T x = 1 by linear least squares; centre o = -A^-1 b; with
  M = A / (1 + o^T A o) the data satisfy (x - o)^T M (x - o) = 1, so W = r M^(1/2) (symmetric)
  maps them onto a sphere of radius r: m_true = W (m - o). r defaults to (det M)^(-1/6), the
  geometric mean of the semi-axes (the sphere of the ellipsoid's volume).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fusion import validation
from fusion.calibration_inertial import PerAxisCalibration, Vector3, _samples, _vector
from fusion.errors import FusionConfigError

Matrix3 = tuple[Vector3, Vector3, Vector3]


def fit_mag_min_max(samples: ArrayLike) -> PerAxisCalibration:
    """The paper's min/max ("ellipsoid to sphere") fit of samples (N, 3) over many attitudes."""
    data = _samples("samples", samples)
    high = data.max(axis=0)
    low = data.min(axis=0)
    span = high - low
    if not np.all(span > 0.0):
        raise FusionConfigError(
            f"samples span {span.tolist()} per axis; allowed: data that varies on every axis "
            "(rotate the sensor through many attitudes)"
        )
    bias = (high + low) / 2.0  # (5)
    scale = span.max() / span  # (6) as corrected
    return PerAxisCalibration(_vector(bias), _vector(scale))


@dataclass(frozen=True)
class EllipsoidCalibration:
    """m_true = W (m - offset): hard-iron offset and symmetric soft-iron matrix W."""

    offset: Vector3
    soft_iron: Matrix3
    _flat: tuple[float, ...] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(
            self, "_flat", tuple(float(v) for row in self.soft_iron for v in row) + self.offset
        )

    def apply(self, sample: Any) -> Vector3:
        """Correct one (x, y, z) sample with plain floats."""
        w11, w12, w13, w21, w22, w23, w31, w32, w33, ox, oy, oz = self._flat
        x, y, z = sample
        x -= ox
        y -= oy
        z -= oz
        return (w11 * x + w12 * y + w13 * z, w21 * x + w22 * y + w23 * z,
                w31 * x + w32 * y + w33 * z)

    def apply_array(self, samples: ArrayLike) -> NDArray[np.float64]:
        """Correct an array of samples (..., 3)."""
        centred = np.asarray(samples, dtype=np.float64) - self.offset
        return centred @ np.asarray(self.soft_iron).T


def fit_mag_ellipsoid(samples: ArrayLike, *, radius: float | None = None) -> EllipsoidCalibration:
    """Least-squares ellipsoid fit of samples (N >= 9, 3); ``radius`` of the corrected sphere."""
    data = _samples("samples", samples)
    if data.shape[0] < 9:
        raise FusionConfigError(
            f"samples has {data.shape[0]} rows; allowed: at least 9 (the quadric has 9 terms)"
        )
    scale = float(np.abs(data).max())  # condition the normal equations
    x, y, z = (data / scale).T
    design = np.column_stack((x * x, y * y, z * z, 2 * x * y, 2 * x * z, 2 * y * z, 2 * x, 2 * y,
                              2 * z))
    coeffs, _, rank, _ = np.linalg.lstsq(design, np.ones(len(x)), rcond=None)
    if rank < 9:
        raise FusionConfigError(
            "samples do not determine an ellipsoid (rank-deficient fit); allowed: data covering "
            "many attitudes"
        )
    a, b, c, d, e, f, g, h, i = coeffs
    quad = np.array([[a, d, e], [d, b, f], [e, f, c]])
    lin = np.array([g, h, i])
    centre = -np.linalg.solve(quad, lin)
    shape = quad / (1.0 + centre @ quad @ centre)
    eigval, eigvec = np.linalg.eigh(shape)
    if not np.all(eigval > 0.0):
        raise FusionConfigError(
            "samples fit a quadric that is not an ellipsoid; allowed: data from a rotated "
            "magnetometer (points on an ellipsoid)"
        )
    if radius is None:
        r = float(np.prod(eigval)) ** (-1.0 / 6.0) * scale
    else:
        r = validation.positive("radius", radius)
    sqrt_shape = (eigvec * np.sqrt(eigval)) @ eigvec.T  # M^(1/2), symmetric
    soft_iron = sqrt_shape * (r / scale)
    rows = tuple(_vector(row) for row in soft_iron)
    return EllipsoidCalibration(_vector(centre * scale), (rows[0], rows[1], rows[2]))


def field_norm_error(calibration: Any, samples: ArrayLike) -> float:
    """RMS relative deviation of the corrected field norm from its mean (0 = perfect sphere)."""
    norms = np.linalg.norm(calibration.apply_array(_samples("samples", samples)), axis=1)
    return float(np.sqrt(np.mean((norms / norms.mean() - 1.0) ** 2)))


@dataclass(frozen=True)
class MagFitReport:
    """Both magnetometer fits of one data set and their residual field-norm errors."""

    min_max: PerAxisCalibration
    ellipsoid: EllipsoidCalibration
    min_max_norm_error: float
    ellipsoid_norm_error: float


def compare_mag_fits(samples: ArrayLike, *, radius: float | None = None) -> MagFitReport:
    """Fit min/max and ellipsoid to the same samples and report each one's field-norm error."""
    min_max = fit_mag_min_max(samples)
    ellipsoid = fit_mag_ellipsoid(samples, radius=radius)
    return MagFitReport(
        min_max,
        ellipsoid,
        field_norm_error(min_max, samples),
        field_norm_error(ellipsoid, samples),
    )
