"""What every attitude filter shares: configuration, state reset, the update entry point.

Subclasses implement ``step(gx, gy, gz, ax, ay, az, mx, my, mz) -> q`` on values of the ops'
number type. ``update`` unpacks the three vectors, converts them with ``ops.number`` when the ops
define one, runs ``step`` and then ``euler`` (Euler extraction), the two pieces a cost model counts.
"""

from __future__ import annotations

from typing import Any

from fusion import validation
from fusion.accel_mag import accel_mag_quaternion
from fusion.scalar_euler import make_euler_deg
from fusion.scalar_ops import MATH_OPS
from fusion.status import FusionStatus

Quaternion = tuple[Any, Any, Any, Any]


class AttitudeFilter:
    """Base of the scalar filters: body Right-Forward-Up in, body->ENU quaternion out."""

    # Maps the state returned by step() to body->ENU when the filter works in another frame.
    _to_nav: Any = None

    def __init__(
        self,
        sample_period_s: float,
        *,
        ops: Any = None,
        initial_quaternion: Any = None,
    ) -> None:
        self.sample_period_s = validation.positive("sample_period_s", sample_period_s)
        self.ops = MATH_OPS if ops is None else ops
        self._number = self.ops.number
        self.euler = make_euler_deg(self.ops)
        self._initial = (
            (1.0, 0.0, 0.0, 0.0)
            if initial_quaternion is None
            else validation.unit_quaternion("initial_quaternion", initial_quaternion)
        )
        self.reset()

    def reset(self, quaternion: Any = None) -> None:
        """Restart from ``quaternion`` (body->ENU), or from the initial attitude if None."""
        start = (
            self._initial
            if quaternion is None
            else validation.unit_quaternion("quaternion", quaternion)
        )
        const = self.ops.const
        self._store_quaternion(tuple(const(c) for c in start))
        self._status = 0
        self._reset_state()
        self._euler = self.euler(self.quaternion)

    def _previous_rate(self, gyro: Any) -> tuple[Any, ...]:
        """w(t) for the first RK2 step: ``gyro`` if given, else () (the first sample is used)."""
        if gyro is None:
            return ()
        const = self.ops.const
        return tuple(const(v) for v in validation.rate_vector("gyro", gyro))

    def _store_quaternion(self, q_nav: Quaternion) -> None:
        self._q = q_nav

    def _reset_state(self) -> None:
        """Clear filter memory other than the quaternion (previous rate, integrators)."""

    def update(self, gyro: Any, accel: Any, mag: Any) -> Quaternion:
        """One sample: gyro (rad/s), accel (specific force, any unit), mag (any unit), body axes."""
        try:
            gx, gy, gz = gyro
            ax, ay, az = accel
            mx, my, mz = mag
            number = self._number
            if number is not None:
                gx, gy, gz = number(gx), number(gy), number(gz)
                ax, ay, az = number(ax), number(ay), number(az)
                mx, my, mz = number(mx), number(my), number(mz)
            q = self.step(gx, gy, gz, ax, ay, az, mx, my, mz)
        except (TypeError, ValueError) as exc:
            error = validation.sample_vectors(gyro=gyro, accel=accel, mag=mag)
            if error is None:
                raise
            raise error from exc
        to_nav = self._to_nav
        if to_nav is not None:
            q = to_nav(q)
        self._euler = self.euler(q)
        return q

    def step(self, gx: Any, gy: Any, gz: Any, ax: Any, ay: Any, az: Any,
             mx: Any, my: Any, mz: Any) -> Quaternion:
        raise NotImplementedError

    @property
    def quaternion(self) -> Quaternion:
        """(q0, q1, q2, q3) rotating body vectors into navigation ENU."""
        return self._q

    @property
    def euler_deg(self) -> tuple[Any, Any, Any]:
        """(pitch, roll, yaw) in degrees per eq. 10, from the latest quaternion."""
        return self._euler

    @property
    def last_status(self) -> FusionStatus:
        """Flags of the inputs the last update could not use."""
        return FusionStatus(self._status)

    def align(self, accel: Any, mag: Any) -> Quaternion:
        """Restart from the accelerometer/magnetometer attitude of one sample (eq. 14-16)."""
        self.reset(accel_mag_quaternion(accel, mag))
        return self.quaternion
