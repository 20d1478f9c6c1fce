"""Accelerometer six-position and gyro static-bias calibration (paper section 2.1-2.2).

  (1) bias = (a_+1g + a_-1g) / 2        per axis, from the axis held up and held down
  (2) k = 2 one_g / (a_+1g - a_-1g)     one_g = 256 LSB/g (ADXL345 full resolution) gives the
                                         paper's 512 / (a_+1g - a_-1g)
  (3) a_true = (a - bias) k
  (4) w_true = w - w_bias,  w_bias = mean of a still recording
Inputs are numpy-compatible arrays of raw samples, (N, 3) or (3,) (already averaged).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fusion import validation
from fusion.errors import FusionConfigError

Vector3 = tuple[float, float, float]

# ADXL345 full-resolution sensitivity, 256 LSB/g (datasheet; the paper's eq. 2 uses 2 x 256).
ADXL345_FULL_RES_LSB_PER_G = 256.0


def _samples(name: str, value: ArrayLike) -> NDArray[np.float64]:
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim == 1:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != 3 or arr.shape[0] == 0:
        raise FusionConfigError(
            f"{name} has shape {np.shape(value)}; allowed: (N, 3) samples with N >= 1, or (3,)"
        )
    if not np.all(np.isfinite(arr)):
        raise FusionConfigError(f"{name} contains NaN or infinite values; allowed: finite samples")
    return arr


def _vector(values: Any) -> Vector3:
    x, y, z = (float(v) for v in values)
    return x, y, z


@dataclass(frozen=True)
class PerAxisCalibration:
    """x_true = (x - bias) * scale, axis by axis (eq. 3 and eq. 7)."""

    bias: Vector3
    scale: Vector3

    def apply(self, sample: Any) -> Vector3:
        """Correct one (x, y, z) sample; plain floats, cheap enough for every frame."""
        x, y, z = sample
        bx, by, bz = self.bias
        kx, ky, kz = self.scale
        return (x - bx) * kx, (y - by) * ky, (z - bz) * kz

    def apply_array(self, samples: ArrayLike) -> NDArray[np.float64]:
        """Correct an array of samples (..., 3)."""
        return (np.asarray(samples, dtype=np.float64) - self.bias) * np.asarray(self.scale)


@dataclass(frozen=True)
class GyroBiasCalibration:
    """w_true = w - bias (eq. 4)."""

    bias: Vector3

    def apply(self, sample: Any) -> Vector3:
        """Correct one (x, y, z) rate sample."""
        x, y, z = sample
        bx, by, bz = self.bias
        return x - bx, y - by, z - bz

    def apply_array(self, samples: ArrayLike) -> NDArray[np.float64]:
        """Correct an array of rate samples (..., 3)."""
        return np.asarray(samples, dtype=np.float64) - self.bias


def fit_accel_six_position(
    x_up: ArrayLike,
    x_down: ArrayLike,
    y_up: ArrayLike,
    y_down: ArrayLike,
    z_up: ArrayLike,
    z_down: ArrayLike,
    *,
    one_g: float = ADXL345_FULL_RES_LSB_PER_G,
) -> PerAxisCalibration:
    """Six-position fit (eq. 1-2): each argument holds the raw samples of one still position.

    ``x_up`` is the board held with its x axis pointing up (that axis reads +1 g of specific force),
    ``x_down`` with it pointing down, and so on. Only the axis under test is used from each
    position, as in the paper. The corrected output reads ``one_g`` per g.
    """
    one_g = validation.positive("one_g", one_g)
    bias, scale = [], []
    positions = (("x", x_up, x_down), ("y", y_up, y_down), ("z", z_up, z_down))
    for axis, (name, up, down) in enumerate(positions):
        a_plus = float(np.mean(_samples(f"{name}_up", up)[:, axis]))
        a_minus = float(np.mean(_samples(f"{name}_down", down)[:, axis]))
        if not a_plus > a_minus:
            raise FusionConfigError(
                f"{name}_up mean {a_plus!r} is not above {name}_down mean {a_minus!r}; allowed: "
                f"the {name}-up position reads more on {name} than the {name}-down position"
            )
        bias.append((a_plus + a_minus) / 2.0)  # (1)
        scale.append(2.0 * one_g / (a_plus - a_minus))  # (2)
    return PerAxisCalibration(_vector(bias), _vector(scale))


def fit_gyro_bias(still_samples: ArrayLike) -> GyroBiasCalibration:
    """Static bias (eq. 4): the mean rate of a recording taken at rest."""
    samples = _samples("still_samples", still_samples)
    return GyroBiasCalibration(_vector(samples.mean(axis=0)))
