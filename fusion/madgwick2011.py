"""Madgwick's MARG filter (Madgwick, Harrison, Vaidyanathan 2011), with its on-line field reference.

Madgwick's earth frame has z up and x along the horizontal component of the measured field, so it
is North-West-Up (magnetic north). Its quaternion maps sensor vectors into that frame with the
same Hamilton product and matrix (13) as ours, and it expects the accelerometer to read the
specific force (+z flat and still), so our Right-Forward-Up body readings go in unchanged. Only the
earth frame differs: v_ENU = Rz(+90 deg) v_NWU, hence

  q_body->ENU = q_z90 (x) q_body->NWU,   q_z90 = (cos 45 deg, 0, 0, sin 45 deg).

The filter keeps q_body->NWU as its state (``step`` returns it); ``update``, ``quaternion`` and
``euler_deg`` give body->ENU. Per sample:
  h = q (x) m (x) q*, b = (sqrt(h_x^2 + h_y^2), 0, h_z)          field reference from the estimate
  f_g = C^T (0, 0, 1) - a,  f_b = C^T b - m,  s = J^T (f_g, f_b)   (b held constant in J)
  q_dot = 1/2 q (x) w - beta s / |s|,  q <- q + q_dot T,  q <- q / |q|   (first order)
Without a usable field it runs Madgwick's IMU form (gravity only); without a usable accelerometer
it integrates the gyro alone.

``reference_code_mag_slip=True`` reproduces the widely copied C code, whose variables meant to hold
2 b_x and 2 b_z hold b_x and b_z: the predicted field is then half the normalised field.
"""

from __future__ import annotations

import math
from typing import Any

from fusion import validation
from fusion.filter_base import AttitudeFilter, Quaternion
from fusion.scalar_ops import MATH_OPS
from fusion.status import ACCEL_INVALID, GYRO_INVALID, MAG_INVALID

_C45 = math.sqrt(0.5)


class Madgwick2011(AttitudeFilter):
    """Madgwick's gradient-descent MARG filter; body->ENU in and out, NWU inside."""

    def __init__(
        self,
        beta: float = 0.1,
        sample_period_s: float = 0.01,
        *,
        reference_code_mag_slip: bool = False,
        ops: Any = None,
        initial_quaternion: Any = None,
    ) -> None:
        self.beta = validation.non_negative("beta", beta)
        if not isinstance(reference_code_mag_slip, bool):
            raise validation.FusionConfigError(
                f"reference_code_mag_slip={reference_code_mag_slip!r} is not a bool; "
                "allowed: True or False"
            )
        self.reference_code_mag_slip = reference_code_mag_slip
        self._c45 = (MATH_OPS if ops is None else ops).const(_C45)  # needed by reset()
        super().__init__(sample_period_s, ops=ops, initial_quaternion=initial_quaternion)
        k = self.ops.const
        self._k = (k(self.beta), k(0.5), k(self.sample_period_s), k(2.0), k(1.0), k(0.0),
                   k(math.inf))
        self._to_nav = self.to_enu
        self._inv_sqrt = self.ops.inv_sqrt
        self._sqrt = self.ops.sqrt
        self._isfinite = self.ops.isfinite

    def _store_quaternion(self, q_nav: Quaternion) -> None:
        # q_NWU = q_z90* (x) q_ENU
        c = self._c45
        q0, q1, q2, q3 = q_nav
        self._q = (c * (q0 + q3), c * (q1 + q2), c * (q2 - q1), c * (q3 - q0))

    def to_enu(self, q: Quaternion) -> Quaternion:
        """q_body->ENU = q_z90 (x) q_body->NWU."""
        c = self._c45
        q0, q1, q2, q3 = q
        return c * (q0 - q3), c * (q1 - q2), c * (q1 + q2), c * (q0 + q3)

    @property
    def quaternion(self) -> Quaternion:
        return self.to_enu(self._q)

    @property
    def quaternion_nwu(self) -> Quaternion:
        """The internal state: body -> Madgwick's North-West-Up frame."""
        return self._q

    def step(self, gx: Any, gy: Any, gz: Any, ax: Any, ay: Any, az: Any,
             mx: Any, my: Any, mz: Any) -> Quaternion:
        """One Madgwick update of the NWU state; returns q_body->NWU."""
        beta, half, t, two, one, zero, inf = self._k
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
            t31 = two * (q1q3 - q0q2)  # C^T (0, 0, 1): the predicted gravity direction
            t32 = two * (q2q3 + q0q1)
            t33 = one - two * (q1q1 + q2q2)
            fa1 = t31 - ax
            fa2 = t32 - ay
            fa3 = t33 - az
            n2 = mx * mx + my * my + mz * mz
            if zero < n2 < inf:
                r = inv_sqrt(n2)
                mx *= r
                my *= r
                mz *= r
                q0q3 = q0 * q3
                q1q2 = q1 * q2
                q3q3 = q3 * q3
                t11 = one - two * (q2q2 + q3q3)
                t12 = two * (q1q2 - q0q3)
                t13 = two * (q1q3 + q0q2)
                t21 = two * (q1q2 + q0q3)
                t22 = one - two * (q1q1 + q3q3)
                t23 = two * (q2q3 - q0q1)
                hx = t11 * mx + t12 * my + t13 * mz  # h = C m, the field in the earth frame
                hy = t21 * mx + t22 * my + t23 * mz
                bz = t31 * mx + t32 * my + t33 * mz
                bx = self._sqrt(hx * hx + hy * hy)
                if self.reference_code_mag_slip:
                    bx = half * bx
                    bz = half * bz
                fm1 = bx * t11 + bz * t31 - mx  # C^T b - m
                fm2 = bx * t12 + bz * t32 - my
                fm3 = bx * t13 + bz * t33 - mz
                u1 = fa1 + bz * fm1  # s = sum u_k dT3k/dq + sum v_k dT1k/dq
                u2 = fa2 + bz * fm2
                u3 = fa3 + bz * fm3
                v1 = bx * fm1
                v2 = bx * fm2
                v3 = bx * fm3
            else:
                status |= MAG_INVALID
                u1, u2, u3 = fa1, fa2, fa3
                v1 = v2 = v3 = zero
            s0 = q1 * u2 + q2 * (v3 - u1) - q3 * v2  # s / 2
            s1 = q3 * (u1 + v3) + q0 * u2 + q2 * v2 - two * q1 * u3
            s2 = q0 * (v3 - u1) + q3 * u2 + q1 * v2 - two * q2 * (u3 + v1)
            s3 = q1 * (u1 + v3) + q2 * u2 - q0 * v2 - two * q3 * v1
            n2 = s0 * s0 + s1 * s1 + s2 * s2 + s3 * s3
            if n2 > zero:
                r = beta * inv_sqrt(n2)
                s0 *= r
                s1 *= r
                s2 *= r
                s3 *= r
            else:
                s0 = s1 = s2 = s3 = zero
        else:
            status |= ACCEL_INVALID
            n2 = mx * mx + my * my + mz * mz
            if not zero < n2 < inf:
                status |= MAG_INVALID
            s0 = s1 = s2 = s3 = zero
        gx = half * gx
        gy = half * gy
        gz = half * gz
        p0 = q0 + (-(gx * q1 + gy * q2 + gz * q3) - s0) * t
        p1 = q1 + (gx * q0 + gz * q2 - gy * q3 - s1) * t
        p2 = q2 + (gy * q0 - gz * q1 + gx * q3 - s2) * t
        p3 = q3 + (gz * q0 + gy * q1 - gx * q2 - s3) * t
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
