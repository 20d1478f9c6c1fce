"""The paper's gradient-descent fusion (section 3.4) integrated by RK2 (eq. 12).

The fused attitude rate of eq. 23 is a function of time (through the samples) and of q:
  a = -f / |f|                          the one gravity conversion: the paper's a^b (eq. 14, 17)
                                        is the negated specific force f the accelerometer reads
  a~ = C_n^b (0, 0, -1)                 (17)  = -(T31, T32, T33)
  e_a = a - a~                          (18)
  m~ = C_n^b (0, cos d, -sin d)         (19)  = cos d (T21, T22, T23) - sin d (T31, T32, T33)
  e_m = m / |m| - m~                    (20)
  f(q) = 1/2 |(e_a, e_m)|^2, grad f = J^T (e_a, e_m) with the Jacobian of (17), (19) as printed
  q_dot_est(t, q) = 1/2 q (x) w(t) - beta grad f / |grad f|    (21-23; eq. 11 third row corrected)
and eq. 12 integrates it from the previous sample time t to the new sample time t + T:
  K1 = q_dot_est(t, q),  K2 = q_dot_est(t + T, q + K1 T),  q <- q + (K1 + K2) T/2,  q <- q/|q|
K1 uses the previous sample (w, a, m at t), K2 the new one at the predicted quaternion, so every
gradient compares a quaternion and a measurement of the same instant. (Evaluating the gradient
once at q(t) against the sample of t + T would make the estimate lead the truth by one sample's
rotation, w T.) The first update after a reset uses its sample for both stages. Only the direction
of grad f matters, so half of it is computed.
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
        self._k = (k(0.5), k(0.5 * t), k(t), k(0.0), k(math.inf))
        self._kc = (k(math.cos(delta)), k(math.sin(delta)), k(self.beta), k(2.0), k(1.0), k(0.0))
        self._inv_sqrt = self.ops.inv_sqrt
        self._isfinite = self.ops.isfinite

    def reset(self, quaternion: Any = None, *, gyro: Any = None) -> None:
        """Restart from ``quaternion`` (or the initial attitude), the attitude one sample period
        before the next sample; ``gyro`` is the rate at that time, w(t) of the first RK2 step
        (default: the next sample's rate is used for both stages). The first K1 correction uses
        the next sample's accelerometer and field, the only ones there are."""
        super().reset(quaternion)
        self._w_prev = self._previous_rate(gyro)

    def _reset_state(self) -> None:
        self._w_prev = ()
        self._ref_prev = ()

    def step(self, gx: Any, gy: Any, gz: Any, ax: Any, ay: Any, az: Any,
             mx: Any, my: Any, mz: Any) -> Quaternion:
        """RK2 of q_dot_est over one sample period (two gradient-descent corrections); returns q."""
        half, half_t, t, zero, inf = self._k
        inv_sqrt = self._inv_sqrt
        correction = self._correction
        q0, q1, q2, q3 = self._q
        status = 0
        if not self._isfinite(gx + gy + gz):
            gx = gy = gz = zero
            status = GYRO_INVALID
        n2 = ax * ax + ay * ay + az * az
        if zero < n2 < inf:
            r = -inv_sqrt(n2)  # a = -f/|f|: specific force to the paper's gravity convention
            ax *= r
            ay *= r
            az *= r
            n2 = mx * mx + my * my + mz * mz
            if zero < n2 < inf:
                r = inv_sqrt(n2)
                mx *= r
                my *= r
                mz *= r
                ref = (ax, ay, az, mx, my, mz, True)
            else:
                status |= MAG_INVALID
                ref = (ax, ay, az, zero, zero, zero, False)
        else:
            status |= ACCEL_INVALID
            n2 = mx * mx + my * my + mz * mz
            if not zero < n2 < inf:
                status |= MAG_INVALID
            ref = None
        px, py, pz = self._w_prev or (gx, gy, gz)
        ref_prev = self._ref_prev or (ref,)
        self._w_prev = (gx, gy, gz)
        self._ref_prev = (ref,)

        # K1 = q_dot_est(t, q): 1/2 q (x) w(t) (eq. 11, third row corrected) - correction
        b0, b1, b2, b3 = correction(q0, q1, q2, q3, ref_prev[0])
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
        # K2 = q_dot_est(t + T, q + K1 T)
        b0, b1, b2, b3 = correction(p0, p1, p2, p3, ref)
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

    def correction(self, q0: Any, q1: Any, q2: Any, q3: Any, ax: Any, ay: Any, az: Any,
                   mx: Any, my: Any, mz: Any) -> tuple[Any, Any, Any, Any]:
        """beta grad f / |grad f| at q for normalised a (paper convention) and m (eq. 17-23)."""
        return self._correction(q0, q1, q2, q3, (ax, ay, az, mx, my, mz, True))

    def _correction(self, q0: Any, q1: Any, q2: Any, q3: Any,
                    ref: tuple[Any, ...] | None) -> tuple[Any, Any, Any, Any]:
        c, s, beta, two, one, zero = self._kc
        if ref is None:  # no usable accelerometer: no correction
            return zero, zero, zero, zero
        ax, ay, az, mx, my, mz, mag_ok = ref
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
        if mag_ok:
            t21 = two * (q1 * q2 + q0 * q3)
            t22 = one - two * (q1q1 + q3 * q3)
            t23 = two * (q2q3 - q0q1)
            em1 = mx - c * t21 + s * t31  # (20): e_m = m/|m| - m~, (19)
            em2 = my - c * t22 + s * t32
            em3 = mz - c * t23 + s * t33
            u1 = ea1 + s * em1  # grad f = sum u_k dT3k/dq - sum v_k dT2k/dq
            u2 = ea2 + s * em2
            u3 = ea3 + s * em3
            v1 = c * em1
            v2 = c * em2
            v3 = c * em3
        else:  # gravity only
            u1, u2, u3 = ea1, ea2, ea3
            v1 = v2 = v3 = zero
        g0 = q1 * (u2 + v3) - q2 * u1 - q3 * v1  # grad f / 2
        g1 = q3 * u1 + q0 * (u2 + v3) - q2 * v1 + two * q1 * (v2 - u3)
        g2 = q3 * (u2 - v3) - q0 * u1 - q1 * v1 - two * q2 * u3
        g3 = q2 * (u2 - v3) + q1 * u1 - q0 * v1 + two * q3 * v2
        n2 = g0 * g0 + g1 * g1 + g2 * g2 + g3 * g3
        if n2 > zero:
            r = beta * self._inv_sqrt(n2)  # (23): beta grad f / |grad f|
            return g0 * r, g1 * r, g2 * r, g3 * r
        return zero, zero, zero, zero
