"""Accelerometer/magnetometer-only attitude per sample (eq. 14-16 corrected), for comparison.

The gyro is ignored. An unusable accelerometer keeps the previous attitude; an unusable field keeps
the previous yaw with pitch and roll from the accelerometer.
"""

from __future__ import annotations

import math
from typing import Any

from fusion.accel_mag import accel_mag_euler, accel_tilt
from fusion.filter_base import AttitudeFilter, Quaternion
from fusion.scalar_euler import make_quaternion_from_euler
from fusion.status import ACCEL_INVALID, MAG_INVALID


class AccelMagEstimator(AttitudeFilter):
    """Static attitude from gravity and the Earth's field, sample by sample."""

    def __init__(self, sample_period_s: float = 0.01, *, ops: Any = None,
                 initial_quaternion: Any = None) -> None:
        super().__init__(sample_period_s, ops=ops, initial_quaternion=initial_quaternion)
        k = self.ops.const
        self._k = (k(0.0), k(math.inf), k(math.pi / 180.0))
        self._quaternion_from_euler = make_quaternion_from_euler(self.ops)

    def step(self, gx: Any, gy: Any, gz: Any, ax: Any, ay: Any, az: Any,
             mx: Any, my: Any, mz: Any) -> Quaternion:
        """Attitude of this sample alone; returns q."""
        zero, inf, rad = self._k
        ops = self.ops
        status = 0
        n2a = ax * ax + ay * ay + az * az
        n2m = mx * mx + my * my + mz * mz
        mag_ok = zero < n2m < inf
        if not mag_ok:
            status |= MAG_INVALID
        if zero < n2a < inf:
            if mag_ok:
                pitch, roll, yaw = accel_mag_euler(ax, ay, az, mx, my, mz, ops)
            else:  # keep the previous heading; the field only enters the yaw
                pitch, roll = accel_tilt(ax, ay, az, ops)
                yaw = self.euler(self._q)[2] * rad
            self._q = self._quaternion_from_euler(pitch, roll, yaw)
        else:
            status |= ACCEL_INVALID
        self._status = status
        return self._q
