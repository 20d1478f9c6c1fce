"""Batch forms: one filter over a whole recording, and many independent filters at once.

``run_filter`` drives any scalar filter over arrays (N, 3) and returns arrays; it runs the scalar
code itself, so its output is bit-for-bit that of calling ``update`` sample by sample.

``PaperFilterBank`` is the paper's filter (paper_filter.py) vectorised over M independent lanes
(Monte Carlo runs, parameter sweeps): each numpy expression mirrors the scalar step operation for
operation, so quaternions are bit-for-bit those of M scalar PaperFilter instances (float64 or
float32 with exact inverse square root); Euler angles may differ in the last bits where numpy's
arcsin/arctan2 differ from the math module's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fusion import validation
from fusion.errors import FusionConfigError
from fusion.status import ACCEL_INVALID, GYRO_INVALID, MAG_INVALID


@dataclass(frozen=True)
class BatchResult:
    """Per-sample outputs: quaternion (..., 4), euler_deg (..., 3), status flags (...) uint8."""

    quaternion: NDArray[Any]
    euler_deg: NDArray[Any]
    status: NDArray[np.uint8]


def _recording(name: str, value: ArrayLike, n: int | None) -> NDArray[np.float64]:
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim != 2 or arr.shape[1] != 3 or (n is not None and arr.shape[0] != n):
        expected = "(N, 3)" if n is None else f"({n}, 3) like gyro"
        raise FusionConfigError(f"{name} has shape {arr.shape}; allowed: {expected}")
    return arr


def run_filter(filt: Any, gyro: ArrayLike, accel: ArrayLike, mag: ArrayLike) -> BatchResult:
    """Run ``filt`` (any scalar filter, from its current state) over arrays of shape (N, 3)."""
    g = _recording("gyro", gyro, None)
    n = g.shape[0]
    a = _recording("accel", accel, n)
    m = _recording("mag", mag, n)
    quats = np.empty((n, 4))
    euler = np.empty((n, 3))
    status = np.empty(n, dtype=np.uint8)
    update = filt.update
    for k, (gk, ak, mk) in enumerate(zip(g.tolist(), a.tolist(), m.tolist(), strict=True)):
        quats[k] = update(gk, ak, mk)
        euler[k] = filt.euler_deg
        status[k] = filt.last_status
    return BatchResult(quats, euler, status)


def _lane_parameter(name: str, value: Any, n: int, check: Any) -> NDArray[np.float64]:
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim == 0:
        arr = np.full(n, arr)
    if arr.shape != (n,):
        raise FusionConfigError(
            f"{name} has shape {arr.shape}; allowed: a number or an array of shape ({n},)"
        )
    return np.array([check(name, v) for v in arr.tolist()])


class PaperFilterBank:
    """M independent PaperFilter lanes stepped together with numpy.

    ``beta`` and ``inclination_deg`` may be numbers or arrays (M,). ``dtype`` float64 (default) or
    float32 (every operation rounded to single precision, as Float32Ops with exact 1/sqrt).
    """

    def __init__(
        self,
        n_filters: int,
        beta: ArrayLike = 0.8,
        inclination_deg: ArrayLike = 34.17,
        sample_period_s: float = 0.01,
        *,
        dtype: Any = np.float64,
        initial_quaternion: ArrayLike | None = None,
    ) -> None:
        if isinstance(n_filters, bool) or not isinstance(n_filters, int | np.integer) \
                or n_filters < 1:
            raise FusionConfigError(f"n_filters={n_filters!r}; allowed: an integer >= 1")
        self.n_filters = int(n_filters)
        self.dtype = np.dtype(dtype)
        if self.dtype not in (np.dtype(np.float64), np.dtype(np.float32)):
            raise FusionConfigError(f"dtype={dtype!r}; allowed: numpy.float64 or numpy.float32")
        self.sample_period_s = validation.positive("sample_period_s", sample_period_s)
        n = self.n_filters
        self.beta = _lane_parameter("beta", beta, n, validation.non_negative)
        self.inclination_deg = _lane_parameter(
            "inclination_deg", inclination_deg, n,
            lambda name, v: validation.in_closed_range(name, v, -90.0, 90.0),
        )
        t = self.sample_period_s
        cast = self.dtype.type
        self._cos = np.array([math.cos(math.radians(v)) for v in self.inclination_deg.tolist()],
                             dtype=self.dtype)
        self._sin = np.array([math.sin(math.radians(v)) for v in self.inclination_deg.tolist()],
                             dtype=self.dtype)
        self._beta = self.beta.astype(self.dtype)
        self._half, self._half_t, self._t = cast(0.5), cast(0.5 * t), cast(t)
        self._one, self._two = cast(1.0), cast(2.0)
        self._deg = cast(180.0 / math.pi)
        self._initial = self._lanes_quaternion("initial_quaternion", initial_quaternion)
        self.reset()

    def _lanes_quaternion(self, name: str, value: ArrayLike | None) -> NDArray[Any]:
        if value is None:
            q = np.zeros((self.n_filters, 4))
            q[:, 0] = 1.0
        else:
            q = np.asarray(value, dtype=np.float64)
            if q.shape == (4,):
                q = np.broadcast_to(q, (self.n_filters, 4))
            if q.shape != (self.n_filters, 4):
                raise FusionConfigError(
                    f"{name} has shape {q.shape}; allowed: (4,) or ({self.n_filters}, 4)"
                )
            q = np.array([validation.unit_quaternion(name, row) for row in q.tolist()])
        return q.astype(self.dtype).T.copy()

    def reset(self, quaternion: ArrayLike | None = None) -> None:
        """Restart every lane from ``quaternion`` ((4,) or (M, 4)) or the initial attitude."""
        q = self._initial if quaternion is None else self._lanes_quaternion("quaternion",
                                                                            quaternion)
        self._q = tuple(q.copy())
        self._w_prev: tuple[NDArray[Any], ...] = ()
        self._ref_prev: tuple[NDArray[Any], ...] = ()
        self._status = np.zeros(self.n_filters, dtype=np.uint8)

    @property
    def quaternion(self) -> NDArray[Any]:
        """(M, 4) body->ENU quaternions."""
        return np.stack(self._q, axis=-1)

    @property
    def euler_deg(self) -> NDArray[Any]:
        """(M, 3) pitch, roll, yaw in degrees (eq. 10)."""
        return self.euler(self.quaternion)

    @property
    def last_status(self) -> NDArray[np.uint8]:
        """(M,) FusionStatus flags of the last update."""
        return self._status

    def _columns(self, name: str, value: ArrayLike) -> tuple[NDArray[Any], ...]:
        arr = np.asarray(value, dtype=self.dtype)
        if arr.shape == (3,):
            arr = np.broadcast_to(arr, (self.n_filters, 3))
        if arr.shape != (self.n_filters, 3):
            raise FusionConfigError(
                f"{name} has shape {arr.shape}; allowed: (3,) or ({self.n_filters}, 3)"
            )
        return tuple(np.ascontiguousarray(arr.T))

    def update(self, gyro: ArrayLike, accel: ArrayLike, mag: ArrayLike) -> NDArray[Any]:
        """One sample per lane, arrays (M, 3) (or (3,) shared by all lanes); returns (M, 4)."""
        self._step(*self._columns("gyro", gyro), *self._columns("accel", accel),
                   *self._columns("mag", mag))
        return self.quaternion

    def run(self, gyro: ArrayLike, accel: ArrayLike, mag: ArrayLike) -> BatchResult:
        """Arrays (N, M, 3) (or (N, 3) shared by all lanes) in; (N, M, ...) results out."""
        columns = [self._recording(name, value) for name, value in
                   (("gyro", gyro), ("accel", accel), ("mag", mag))]
        n = columns[0].shape[0]
        if any(c.shape[0] != n for c in columns):
            raise FusionConfigError(
                "gyro, accel and mag have different numbers of samples; allowed: the same N"
            )
        quats = np.empty((n, 4, self.n_filters), dtype=self.dtype)
        status = np.empty((n, self.n_filters), dtype=np.uint8)
        step = self._step
        g, a, m = columns
        for k in range(n):
            gk, ak, mk = g[k], a[k], m[k]
            step(gk[0], gk[1], gk[2], ak[0], ak[1], ak[2], mk[0], mk[1], mk[2])
            quats[k] = self._q
            status[k] = self._status
        q = np.moveaxis(quats, 1, -1)
        return BatchResult(np.ascontiguousarray(q), self.euler(q), status)

    def _recording(self, name: str, value: ArrayLike) -> NDArray[Any]:
        arr = np.asarray(value, dtype=self.dtype)
        if arr.ndim == 2 and arr.shape[1] == 3:
            arr = np.broadcast_to(arr[:, None, :], (arr.shape[0], self.n_filters, 3))
        if arr.ndim != 3 or arr.shape[1:] != (self.n_filters, 3):
            raise FusionConfigError(
                f"{name} has shape {arr.shape}; allowed: (N, 3) or (N, {self.n_filters}, 3)"
            )
        return np.ascontiguousarray(np.moveaxis(arr, -1, 1))  # (N, 3, M)

    def euler(self, q: ArrayLike) -> NDArray[Any]:
        """(pitch, roll, yaw) degrees of quaternions (..., 4), as the scalar euler computes it."""
        q = np.asarray(q, dtype=self.dtype)
        q0, q1, q2, q3 = np.moveaxis(q, -1, 0)
        one, two, deg = self._one, self._two, self._deg
        q1q1 = q1 * q1
        t32 = np.clip(two * (q2 * q3 + q0 * q1), -one, one)
        pitch = np.arcsin(t32) * deg
        roll = np.arctan2(two * (q0 * q2 - q1 * q3), one - two * (q1q1 + q2 * q2)) * deg
        yaw = np.arctan2(two * (q0 * q3 - q1 * q2), one - two * (q1q1 + q3 * q3)) * deg
        return np.stack((pitch, roll, yaw), axis=-1)

    def _step(self, gx: NDArray[Any], gy: NDArray[Any], gz: NDArray[Any], ax: NDArray[Any],
              ay: NDArray[Any], az: NDArray[Any], mx: NDArray[Any], my: NDArray[Any],
              mz: NDArray[Any]) -> None:
        """PaperFilter.step on every lane (same operations; branches become masks)."""
        half, half_t, t, one = self._half, self._half_t, self._t, self._one
        zero = self.dtype.type(0.0)
        q0, q1, q2, q3 = self._q
        with np.errstate(all="ignore"):
            gyro_ok = np.isfinite(gx + gy + gz)
            if not gyro_ok.all():
                gx, gy, gz = (np.where(gyro_ok, v, zero) for v in (gx, gy, gz))
            n2 = ax * ax + ay * ay + az * az
            accel_ok = (n2 > zero) & (n2 < np.inf)
            r = -(one / np.sqrt(n2 if accel_ok.all() else np.where(accel_ok, n2, one)))
            ax = ax * r
            ay = ay * r
            az = az * r
            n2 = mx * mx + my * my + mz * mz
            mag_ok = (n2 > zero) & (n2 < np.inf)
            r = one / np.sqrt(n2 if mag_ok.all() else np.where(mag_ok, n2, one))
            ref = (ax, ay, az, mx * r, my * r, mz * r, accel_ok, mag_ok & accel_ok)
            px, py, pz = self._w_prev or (gx, gy, gz)
            ref_prev = self._ref_prev or ref
            self._w_prev = (gx, gy, gz)
            self._ref_prev = ref

            b0, b1, b2, b3 = self._correction(q0, q1, q2, q3, ref_prev)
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
            b0, b1, b2, b3 = self._correction(p0, p1, p2, p3, ref)
            gx = half * gx
            gy = half * gy
            gz = half * gz
            k0 = k0 + (-(gx * p1 + gy * p2 + gz * p3) - b0)
            k1 = k1 + (gx * p0 + gz * p2 - gy * p3 - b1)
            k2 = k2 + (gy * p0 - gz * p1 + gx * p3 - b2)
            k3 = k3 + (gz * p0 + gy * p1 - gx * p2 - b3)
            p0 = q0 + k0 * half_t
            p1 = q1 + k1 * half_t
            p2 = q2 + k2 * half_t
            p3 = q3 + k3 * half_t
            n2 = p0 * p0 + p1 * p1 + p2 * p2 + p3 * p3
            norm_ok = (n2 > zero) & (n2 < np.inf)
            if norm_ok.all():
                r = one / np.sqrt(n2)
                self._q = (p0 * r, p1 * r, p2 * r, p3 * r)
            else:
                r = one / np.sqrt(np.where(norm_ok, n2, one))
                self._q = tuple(np.where(norm_ok, p * r, q) for p, q in
                                ((p0, q0), (p1, q1), (p2, q2), (p3, q3)))
        status = np.where(gyro_ok & norm_ok, 0, GYRO_INVALID).astype(np.uint8)
        status |= np.where(accel_ok, 0, ACCEL_INVALID).astype(np.uint8)
        status |= np.where(mag_ok, 0, MAG_INVALID).astype(np.uint8)
        self._status = status

    def _correction(self, q0: NDArray[Any], q1: NDArray[Any], q2: NDArray[Any],
                    q3: NDArray[Any], ref: tuple[NDArray[Any], ...]) -> tuple[NDArray[Any], ...]:
        """PaperFilter._correction on every lane."""
        c, s, beta, one, two = self._cos, self._sin, self._beta, self._one, self._two
        zero = self.dtype.type(0.0)
        ax, ay, az, mx, my, mz, accel_ok, mag_ok = ref
        q0q1 = q0 * q1
        q0q2 = q0 * q2
        q1q3 = q1 * q3
        q2q3 = q2 * q3
        q1q1 = q1 * q1
        t31 = two * (q1q3 - q0q2)
        t32 = two * (q2q3 + q0q1)
        t33 = one - two * (q1q1 + q2 * q2)
        ea1 = ax + t31
        ea2 = ay + t32
        ea3 = az + t33
        t21 = two * (q1 * q2 + q0 * q3)
        t22 = one - two * (q1q1 + q3 * q3)
        t23 = two * (q2q3 - q0q1)
        em1 = mx - c * t21 + s * t31
        em2 = my - c * t22 + s * t32
        em3 = mz - c * t23 + s * t33
        u1 = ea1 + s * em1
        u2 = ea2 + s * em2
        u3 = ea3 + s * em3
        v1 = c * em1
        v2 = c * em2
        v3 = c * em3
        if not mag_ok.all():  # the scalar's gravity-only branch: u = e_a, v = 0
            u1, u2, u3 = (np.where(mag_ok, u, e) for u, e in ((u1, ea1), (u2, ea2), (u3, ea3)))
            v1, v2, v3 = (np.where(mag_ok, v, zero) for v in (v1, v2, v3))
        g0 = q1 * (u2 + v3) - q2 * u1 - q3 * v1
        g1 = q3 * u1 + q0 * (u2 + v3) - q2 * v1 + two * q1 * (v2 - u3)
        g2 = q3 * (u2 - v3) - q0 * u1 - q1 * v1 - two * q2 * u3
        g3 = q2 * (u2 - v3) + q1 * u1 - q0 * v1 + two * q3 * v2
        n2 = g0 * g0 + g1 * g1 + g2 * g2 + g3 * g3
        correct = n2 > zero
        if accel_ok.all() and correct.all():
            r = beta * (one / np.sqrt(n2))
            return g0 * r, g1 * r, g2 * r, g3 * r
        correct &= accel_ok
        r = beta * (one / np.sqrt(np.where(correct, n2, one)))
        return tuple(np.where(correct, g * r, zero) for g in (g0, g1, g2, g3))
