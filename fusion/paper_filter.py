"""The paper's gradient-descent fusion (section 3.4) with RK2 integration (eq. 12).

Per sample, with q the estimate at the previous sample time t and the new sample at t + T:
  a = -f / |f|                          the one gravity conversion: the paper's a^b (eq. 14, 17)
                                        is the negated specific force f the accelerometer reads
  a~ = C_n^b (0, 0, -1)                 (17)  = -(T31, T32, T33)
  e_a = a - a~                          (18)
  m~ = C_n^b (0, cos d, -sin d)         (19)  = cos d (T21, T22, T23) - sin d (T31, T32, T33)
  e_m = m / |m| - m~                    (20)
  f(q) = 1/2 |(e_a, e_m)|^2, grad f = J^T (e_a, e_m) with the Jacobian of (17), (19) as printed
  q_dot_est = 1/2 q (x) w - beta grad f / |grad f|             (21-23)
  K1 = q_dot_est(w(t), q),  K2 = q_dot_est(w(t+T), q + K1 T),   q <- q + (K1 + K2) T/2   (12)
  q <- q / |q|
The correction term is evaluated once per sample (from that sample's accelerometer and field) and
held over the step; w(t) is the previous gyro sample and w(t+T) the new one (the first update uses
the new one for both). Only the direction of grad f is used, so half of it is computed.
"""

from __future__ import annotations

import math
from typing import Any

from fusion import validation
from fusion.filter_base import AttitudeFilter, Quaternion
from fusion.status import ACCEL_INVALID, GYRO_INVALID, MAG_INVALID


class PaperFilter(AttitudeFilter):
    """Gradient-descent MARG fusion with a fixed magnetic reference at ``inclination_deg``."""

    def __init__(
        self,
        beta: float = 0.8,
        inclination_deg: float = 34.17,
        sample_period_s: float = 0.01,
        *,
        ops: Any = None,
        initial_quaternion: Any = None,
    ) -> None:
        self.beta = validation.non_negative("beta", beta)
        self.inclination_deg = validation.in_closed_range(
            "inclination_deg", inclination_deg, -90.0, 90.0
        )
        super().__init__(sample_period_s, ops=ops, initial_quaternion=initial_quaternion)
        delta = math.radians(self.inclination_deg)
        k = self.ops.const
        t = self.sample_period_s
        self._k = (
            k(math.cos(delta)), k(math.sin(delta)), k(self.beta), k(0.5), k(0.5 * t), k(t),
            k(2.0), k(1.0), k(0.0), k(math.inf),
        )
        self._inv_sqrt = self.ops.inv_sqrt
        self._isfinite = self.ops.isfinite

    def _reset_state(self) -> None:
        self._w_prev = ()

    def step(self, gx: Any, gy: Any, gz: Any, ax: Any, ay: Any, az: Any,
             mx: Any, my: Any, mz: Any) -> Quaternion:
        """Gradient-descent correction and RK2 integration of one sample; returns q."""
        c, s, beta, half, half_t, t, two, one, zero, inf = self._k
        inv_sqrt = self._inv_sqrt
        q0, q1, q2, q3 = self._q
        status = 0
        if not self._isfinite(gx + gy + gz):
            gx = gy = gz = zero
            status = GYRO_INVALID
        px, py, pz = self._w_prev or (gx, gy, gz)
        self._w_prev = (gx, gy, gz)

        n2 = ax * ax + ay * ay + az * az
        if zero < n2 < inf:
            r = -inv_sqrt(n2)  # a = -f/|f|: specific force to the paper's gravity convention
            ax *= r
            ay *= r
            az *= r
            q0q1 = q0 * q1
            q0q2 = q0 * q2
            q1q3 = q1 * q3
            q2q3 = q2 * q3
            q1q1 = q1 * q1
            t31 = two * (q1q3 - q0q2)
            t32 = two * (q2q3 + q0q1)
            t33 = one - two * (q1q1 + q2 * q2)
            ea1 = ax + t31  # (18): e_a = a - a~, a~ = -(T31, T32, T33)
            ea2 = ay + t32
            ea3 = az + t33
            n2 = mx * mx + my * my + mz * mz
            if zero < n2 < inf:
                r = inv_sqrt(n2)
                t21 = two * (q1 * q2 + q0 * q3)
                t22 = one - two * (q1q1 + q3 * q3)
                t23 = two * (q2q3 - q0q1)
                em1 = mx * r - c * t21 + s * t31  # (20): e_m = m/|m| - m~, (19)
                em2 = my * r - c * t22 + s * t32
                em3 = mz * r - c * t23 + s * t33
                u1 = ea1 + s * em1  # grad f = sum u_k dT3k/dq - sum v_k dT2k/dq
                u2 = ea2 + s * em2
                u3 = ea3 + s * em3
                v1 = c * em1
                v2 = c * em2
                v3 = c * em3
            else:
                status |= MAG_INVALID
                u1, u2, u3 = ea1, ea2, ea3
                v1 = v2 = v3 = zero
            g0 = q1 * (u2 + v3) - q2 * u1 - q3 * v1  # grad f / 2
            g1 = q3 * u1 + q0 * (u2 + v3) - q2 * v1 + two * q1 * (v2 - u3)
            g2 = q3 * (u2 - v3) - q0 * u1 - q1 * v1 - two * q2 * u3
            g3 = q2 * (u2 - v3) + q1 * u1 - q0 * v1 + two * q3 * v2
            n2 = g0 * g0 + g1 * g1 + g2 * g2 + g3 * g3
            if n2 > zero:
                r = beta * inv_sqrt(n2)  # (23): beta grad f / |grad f|
                b0 = g0 * r
                b1 = g1 * r
                b2 = g2 * r
                b3 = g3 * r
            else:
                b0 = b1 = b2 = b3 = zero
        else:
            status |= ACCEL_INVALID
            n2 = mx * mx + my * my + mz * mz
            if not zero < n2 < inf:
                status |= MAG_INVALID
            b0 = b1 = b2 = b3 = zero

        # (12) K1 = q_dot_est(w(t), q): 1/2 q (x) w (eq. 11, third row corrected) - correction
        px = half * px
        py = half * py
        pz = half * pz
        k0 = -(px * q1 + py * q2 + pz * q3) - b0
        k1 = px * q0 + pz * q2 - py * q3 - b1
        k2 = py * q0 - pz * q1 + px * q3 - b2
        k3 = pz * q0 + py * q1 - px * q2 - b3
        p0 = q0 + k0 * t
        p1 = q1 + k1 * t
        p2 = q2 + k2 * t
        p3 = q3 + k3 * t
        # K2 = q_dot_est(w(t+T), q + K1 T)
        gx = half * gx
        gy = half * gy
        gz = half * gz
        k0 += -(gx * p1 + gy * p2 + gz * p3) - b0
        k1 += gx * p0 + gz * p2 - gy * p3 - b1
        k2 += gy * p0 - gz * p1 + gx * p3 - b2
        k3 += gz * p0 + gy * p1 - gx * p2 - b3
        p0 = q0 + k0 * half_t
        p1 = q1 + k1 * half_t
        p2 = q2 + k2 * half_t
        p3 = q3 + k3 * half_t
        n2 = p0 * p0 + p1 * p1 + p2 * p2 + p3 * p3
        if zero < n2 < inf:
            r = inv_sqrt(n2)
            q = (p0 * r, p1 * r, p2 * r, p3 * r)
        else:  # only absurd finite rates overflow: hold the attitude
            status |= GYRO_INVALID
            q = self._q
        self._q = q
        self._status = status
        return q
