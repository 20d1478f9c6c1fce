"""Attitude from one accelerometer + magnetometer sample (paper section 3.3, corrected).

With the specific force f (flat and still: f = (0, 0, +g)) the paper's a^b of eq. 14 is -f, so
  (14) f = g (-sin(roll) cos(pitch), sin(pitch), cos(roll) cos(pitch))
  pitch = asin(f_y / |f|), computed as atan2(f_y, sqrt(f_x^2 + f_z^2)) (same angle, exact near
          +-90 deg); roll = atan2(-f_x, f_z) (the printed atan(a_x/a_z) has the wrong sign,
          NOTES 8.2).
  (15) levelled field m' = Rx(pitch) Ry(roll) m;
  (16) yaw = atan2(m'_x, m'_y) (the printed atan(m'_y/m'_x) is off by 90 deg and a sign,
       NOTES 8.3), yaw 0 when forward points to magnetic north, +90 deg facing west.
Declination is ignored, as in the paper.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fusion.errors import FusionConfigError
from fusion.scalar_euler import make_quaternion_from_euler
from fusion.scalar_ops import MATH_OPS


def accel_tilt(ax: Any, ay: Any, az: Any, ops: Any = MATH_OPS) -> tuple[Any, Any]:
    """(pitch, roll) in rad from the specific force alone (non-zero, finite)."""
    sqrt = ops.sqrt
    pitch = ops.atan2(ay, sqrt(ax * ax + az * az))
    roll = ops.atan2(-ax, az)
    return pitch, roll


def accel_mag_euler(ax: Any, ay: Any, az: Any, mx: Any, my: Any, mz: Any,
                    ops: Any = MATH_OPS) -> tuple[Any, Any, Any]:
    """(pitch, roll, yaw) in rad from specific force and field (both non-zero, finite)."""
    sqrt = ops.sqrt
    atan2 = ops.atan2
    zero = ops.const(0.0)
    one = ops.const(1.0)
    h2 = ax * ax + az * az
    h = sqrt(h2)
    pitch = atan2(ay, h)
    roll = atan2(-ax, az)
    inv_f = one / sqrt(h2 + ay * ay)
    sin_p, cos_p = ay * inv_f, h * inv_f
    if h2 > zero:
        inv_h = one / h
        sin_r, cos_r = -ax * inv_h, az * inv_h
    else:
        sin_r, cos_r = zero, one
    # eq. 15, first two rows
    lx = cos_r * mx + sin_r * mz
    ly = sin_r * sin_p * mx + cos_p * my - cos_r * sin_p * mz
    yaw = atan2(lx, ly)
    return pitch, roll, yaw


def _vector(name: str, value: Any) -> tuple[float, float, float]:
    try:
        x, y, z = (float(c) for c in value)
    except (TypeError, ValueError):
        raise FusionConfigError(
            f"{name}={value!r} is not a 3-vector; allowed: 3 finite numbers, not all zero"
        ) from None
    n2 = x * x + y * y + z * z
    if not (0.0 < n2 < math.inf):
        raise FusionConfigError(
            f"{name}={value!r} has zero length or is not finite; allowed: 3 finite numbers, "
            "not all zero"
        )
    return x, y, z


_QUATERNION_FROM_EULER = make_quaternion_from_euler(MATH_OPS)


def accel_mag_quaternion(accel: Any, mag: Any) -> tuple[float, float, float, float]:
    """Body->ENU quaternion of one sample (raises FusionConfigError for an unusable vector)."""
    pitch, roll, yaw = accel_mag_euler(*_vector("accel", accel), *_vector("mag", mag))
    return _QUATERNION_FROM_EULER(pitch, roll, yaw)


def accel_mag_euler_array(accel: ArrayLike, mag: ArrayLike) -> NDArray[np.float64]:
    """Vectorised accel_mag_euler: arrays (..., 3) in, (pitch, roll, yaw) rad (..., 3) out."""
    f = np.asarray(accel, dtype=np.float64)
    m = np.asarray(mag, dtype=np.float64)
    if f.shape[-1:] != (3,) or m.shape[-1:] != (3,):
        raise FusionConfigError(
            f"accel {f.shape} / mag {m.shape}: allowed: arrays with a last axis of length 3"
        )
    fx, fy, fz = np.moveaxis(f, -1, 0)
    mx, my, mz = np.moveaxis(m, -1, 0)
    h = np.hypot(fx, fz)
    pitch = np.arctan2(fy, h)
    roll = np.arctan2(-fx, fz)
    sp, cp, sr, cr = np.sin(pitch), np.cos(pitch), np.sin(roll), np.cos(roll)
    lx = cr * mx + sr * mz
    ly = sr * sp * mx + cp * my - cr * sp * mz
    return np.stack((pitch, roll, np.arctan2(lx, ly)), axis=-1)
