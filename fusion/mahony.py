"""Mahony's explicit complementary filter (Mahony, Hamel, Pflimlin 2008), MARG form.

Per sample, in our frames (body Right-Forward-Up, navigation ENU):
  v = C^T (0, 0, 1)                      predicted direction of the specific force
  h = C m, b = (0, sqrt(h_x^2 + h_y^2), h_z), w = C^T b   predicted field direction
  e = a x v + m x w                      (a, m normalised measurements)
  i <- i + ki e T (only if ki > 0),  w' = w_gyro + kp e + i
  q <- q + 1/2 q (x) w' T,  q <- q / |q|   (first order, as in Mahony's reference code)
A missing field drops its term; a missing accelerometer drops all correction.
"""

from __future__ import annotations

import math
from typing import Any

from fusion import validation
from fusion.filter_base import AttitudeFilter, Quaternion
from fusion.status import ACCEL_INVALID, GYRO_INVALID, MAG_INVALID


class Mahony(AttitudeFilter):
    """Complementary filter with proportional gain ``kp`` and integral gain ``ki`` (rad/s)."""

    def __init__(self, kp: float = 1.0, ki: float = 0.0, sample_period_s: float = 0.01, *,
                 ops: Any = None, initial_quaternion: Any = None) -> None:
        self.kp = validation.non_negative("kp", kp)
        self.ki = validation.non_negative("ki", ki)
        super().__init__(sample_period_s, ops=ops, initial_quaternion=initial_quaternion)
        k = self.ops.const
        t = self.sample_period_s
        self._k = (k(self.kp), k(self.ki * t), k(0.5 * t), k(2.0), k(1.0), k(0.0), k(math.inf))
        self._integrate = self.ki > 0.0
        self._inv_sqrt = self.ops.inv_sqrt
        self._sqrt = self.ops.sqrt
        self._isfinite = self.ops.isfinite

    def _reset_state(self) -> None:
        zero = self.ops.const(0.0)
        self._integral = (zero, zero, zero)

    @property
    def integral(self) -> tuple[Any, Any, Any]:
        """The integral term i (rad/s), an estimate of minus the gyro bias."""
        return self._integral

    def step(self, gx: Any, gy: Any, gz: Any, ax: Any, ay: Any, az: Any,
             mx: Any, my: Any, mz: Any) -> Quaternion:
        """Correction and first-order integration of one sample; returns q."""
        kp, ki_t, half_t, two, one, zero, inf = self._k
        inv_sqrt = self._inv_sqrt
        q0, q1, q2, q3 = self._q
        status = 0
        if not self._isfinite(gx + gy + gz):
            gx = gy = gz = zero
            status = GYRO_INVALID
        n2 = ax * ax + ay * ay + az * az
        if zero < n2 < inf:
            r = inv_sqrt(n2)
            ax *= r
            ay *= r
            az *= r
            q0q1 = q0 * q1
            q0q2 = q0 * q2
            q1q3 = q1 * q3
            q2q3 = q2 * q3
            q1q1 = q1 * q1
            q2q2 = q2 * q2
            t31 = two * (q1q3 - q0q2)
            t32 = two * (q2q3 + q0q1)
            t33 = one - two * (q1q1 + q2q2)
            ex = ay * t33 - az * t32  # a x v
            ey = az * t31 - ax * t33
            ez = ax * t32 - ay * t31
            n2 = mx * mx + my * my + mz * mz
            if zero < n2 < inf:
                r = inv_sqrt(n2)
                mx *= r
                my *= r
                mz *= r
                q0q3 = q0 * q3
                q1q2 = q1 * q2
                q3q3 = q3 * q3
                t21 = two * (q1q2 + q0q3)
                t22 = one - two * (q1q1 + q3q3)
                t23 = two * (q2q3 - q0q1)
                hx = (one - two * (q2q2 + q3q3)) * mx + two * (q1q2 - q0q3) * my \
                    + two * (q1q3 + q0q2) * mz
                hy = t21 * mx + t22 * my + t23 * mz
                bz = t31 * mx + t32 * my + t33 * mz
                by = self._sqrt(hx * hx + hy * hy)
                wx = by * t21 + bz * t31  # w = C^T (0, by, bz)
                wy = by * t22 + bz * t32
                wz = by * t23 + bz * t33
                ex += my * wz - mz * wy  # m x w
                ey += mz * wx - mx * wz
                ez += mx * wy - my * wx
            else:
                status |= MAG_INVALID
            if self._integrate:
                ix, iy, iz = self._integral
                ix += ki_t * ex
                iy += ki_t * ey
                iz += ki_t * ez
                self._integral = (ix, iy, iz)
                gx += ix
                gy += iy
                gz += iz
            gx += kp * ex
            gy += kp * ey
            gz += kp * ez
        else:
            status |= ACCEL_INVALID
            n2 = mx * mx + my * my + mz * mz
            if not zero < n2 < inf:
                status |= MAG_INVALID
        gx = half_t * gx
        gy = half_t * gy
        gz = half_t * gz
        p0 = q0 - (gx * q1 + gy * q2 + gz * q3)
        p1 = q1 + gx * q0 + gz * q2 - gy * q3
        p2 = q2 + gy * q0 - gz * q1 + gx * q3
        p3 = q3 + gz * q0 + gy * q1 - gx * q2
        n2 = p0 * p0 + p1 * p1 + p2 * p2 + p3 * p3
        if zero < n2 < inf:
            r = inv_sqrt(n2)
            q = (p0 * r, p1 * r, p2 * r, p3 * r)
        else:
            status |= GYRO_INVALID
            q = self._q
        self._q = q
        self._status = status
        return q
