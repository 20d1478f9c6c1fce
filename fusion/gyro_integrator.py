"""Gyro-only attitude: q_dot = 1/2 q (x) w (eq. 11 corrected) integrated by RK2 (eq. 12).

K1 = 1/2 q (x) w(t), K2 = 1/2 (q + K1 T) (x) w(t+T), q <- (q + (K1 + K2) T/2) / |...|, with w(t)
the previous gyro sample and w(t+T) the new one (the first update uses the new one twice).
Accelerometer and magnetometer arguments of ``update`` are ignored.
"""

from __future__ import annotations

import math
from typing import Any

from fusion import validation
from fusion.filter_base import AttitudeFilter, Quaternion
from fusion.status import GYRO_INVALID


class GyroIntegrator(AttitudeFilter):
    """Dead reckoning of the attitude from body rates alone (drifts with any gyro bias)."""

    def __init__(self, sample_period_s: float = 0.01, *, ops: Any = None,
                 initial_quaternion: Any = None) -> None:
        super().__init__(sample_period_s, ops=ops, initial_quaternion=initial_quaternion)
        k = self.ops.const
        t = self.sample_period_s
        self._k = (k(0.5), k(0.5 * t), k(t), k(0.0), k(math.inf))
        self._inv_sqrt = self.ops.inv_sqrt
        self._isfinite = self.ops.isfinite

    def update(self, gyro: Any, accel: Any = None, mag: Any = None) -> Quaternion:
        """One gyro sample (rad/s, body axes); ``accel`` and ``mag`` are accepted and ignored."""
        try:
            gx, gy, gz = gyro
            number = self._number
            if number is not None:
                gx, gy, gz = number(gx), number(gy), number(gz)
            q = self.step(gx, gy, gz)
        except (TypeError, ValueError) as exc:
            error = validation.sample_vectors(gyro=gyro)
            if error is None:
                raise
            raise error from exc
        self._euler = self.euler(q)
        return q

    def reset(self, quaternion: Any = None, *, gyro: Any = None) -> None:
        """Restart from ``quaternion`` (or the initial attitude), the attitude one sample period
        before the next sample; ``gyro`` is the rate at that time, w(t) of the first RK2 step
        (default: the next sample's rate is used for both stages)."""
        super().reset(quaternion)
        self._w_prev = self._previous_rate(gyro)

    def _reset_state(self) -> None:
        self._w_prev = ()

    def step(self, gx: Any, gy: Any, gz: Any, ax: Any = None, ay: Any = None, az: Any = None,
             mx: Any = None, my: Any = None, mz: Any = None) -> Quaternion:
        """RK2 over one sample period; returns q."""
        half, half_t, t, zero, inf = self._k
        q0, q1, q2, q3 = self._q
        status = 0
        if not self._isfinite(gx + gy + gz):
            gx = gy = gz = zero
            status = GYRO_INVALID
        px, py, pz = self._w_prev or (gx, gy, gz)
        self._w_prev = (gx, gy, gz)
        px = half * px
        py = half * py
        pz = half * pz
        k0 = -(px * q1 + py * q2 + pz * q3)  # K1 = 1/2 q (x) w(t)
        k1 = px * q0 + pz * q2 - py * q3
        k2 = py * q0 - pz * q1 + px * q3
        k3 = pz * q0 + py * q1 - px * q2
        p0 = q0 + k0 * t
        p1 = q1 + k1 * t
        p2 = q2 + k2 * t
        p3 = q3 + k3 * t
        gx = half * gx
        gy = half * gy
        gz = half * gz
        k0 -= gx * p1 + gy * p2 + gz * p3  # + K2 = 1/2 (q + K1 T) (x) w(t+T)
        k1 += gx * p0 + gz * p2 - gy * p3
        k2 += gy * p0 - gz * p1 + gx * p3
        k3 += gz * p0 + gy * p1 - gx * p2
        p0 = q0 + k0 * half_t
        p1 = q1 + k1 * half_t
        p2 = q2 + k2 * half_t
        p3 = q3 + k3 * half_t
        n2 = p0 * p0 + p1 * p1 + p2 * p2 + p3 * p3
        if zero < n2 < inf:
            r = self._inv_sqrt(n2)
            q = (p0 * r, p1 * r, p2 * r, p3 * r)
        else:
            status |= GYRO_INVALID
            q = self._q
        self._q = q
        self._status = status
        return q
