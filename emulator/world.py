"""The world around the board: Earth's gravity and field, the airframe's motion and its iron.

The world answers, for any virtual time, the three physical inputs of the sensors *in each
chip's own axes*: specific force (what an accelerometer measures: ``f = a - g``, so flat and
still it reads +1 g up), angular rate, and magnetic field. Motion is a :class:`Motion` object
giving attitude, body rate and linear acceleration together, so the three are always consistent.
Units: m/s^2, rad/s, gauss; angles in degrees only at the API's edges (``hold``, ``spin``).
"""

from __future__ import annotations

import math
import weakref
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import NamedTuple, Protocol

from . import rotation as rot
from .clock import VirtualClock
from .errors import ConfigError, check_choice

Vector = tuple[float, float, float]
STANDARD_GRAVITY = 9.80665
QUANTITIES = ("specific_force", "angular_rate", "magnetic_field")
InputFn = Callable[[int], Vector]  # virtual time in ns -> a sensor's input


@dataclass(frozen=True)
class Earth:
    """Gravity and the geomagnetic field at the test site (default: the paper's Guangzhou).

    ``declination_deg`` is positive east; the paper gives 1 deg 32' west. The field's total
    intensity of about 0.46 gauss follows hmc5883l.md section 7.1.
    """

    gravity_mps2: float = STANDARD_GRAVITY
    field_gauss: float = 0.46
    inclination_deg: float = 34.17
    declination_deg: float = -(1 + 32 / 60)

    def __post_init__(self) -> None:
        if not 0 < self.gravity_mps2 < 30:
            raise ConfigError("gravity_mps2", self.gravity_mps2, "a number between 0 and 30")
        if not 0 <= self.field_gauss <= 1:
            raise ConfigError("field_gauss", self.field_gauss, "a number from 0 to 1 gauss")
        if not -90 <= self.inclination_deg <= 90:
            raise ConfigError("inclination_deg", self.inclination_deg, "a number from -90 to 90")
        if not -180 <= self.declination_deg <= 180:
            raise ConfigError("declination_deg", self.declination_deg, "a number from -180 to 180")

    @cached_property
    def field_enu(self) -> Vector:
        """The field in East-North-Up gauss: horizontal toward magnetic north, dipping down."""
        inc = math.radians(self.inclination_deg)
        dec = math.radians(self.declination_deg)
        horizontal = self.field_gauss * math.cos(inc)
        return (horizontal * math.sin(dec), horizontal * math.cos(dec),
                -self.field_gauss * math.sin(inc))


class MotionState(NamedTuple):
    """Attitude (body to ENU), body angular rate (rad/s) and linear acceleration (ENU, m/s^2).

    A named tuple: immutable like a frozen dataclass, and made for every sensor sample at a
    fraction of the cost.
    """

    attitude: rot.Quaternion
    body_rate: Vector = (0.0, 0.0, 0.0)
    linear_accel: Vector = (0.0, 0.0, 0.0)


class Motion(Protocol):
    """A motion profile: the consistent state of the airframe at any time.

    A motion may also have ``body_rate_at(t_s)``: ``state(t_s).body_rate`` computed alone,
    ``attitude_and_accel_at(t_s)``: ``(state(t_s).attitude, state(t_s).linear_accel)`` without
    the rate, ``attitude_at(t_s)``: ``state(t_s).attitude`` alone, and ``accelerates``: False
    when ``state(t_s).linear_accel`` is (0, 0, 0) at every time (the world then spares the
    gyroscope's samples the attitude, the accelerometer's and magnetometer's samples the rate,
    and with ``accelerates`` False the accelerometer's the acceleration).
    """

    def state(self, t_s: float) -> MotionState: ...


@dataclass(frozen=True)
class Hold:
    """Held still at one attitude."""

    attitude: rot.Quaternion

    def state(self, t_s: float) -> MotionState:
        return MotionState(self.attitude)


@dataclass(frozen=True)
class Spin:
    """Constant body rate from ``start`` attitude at time ``t0_s``: q(t) = q0 exp(w (t-t0)/2)."""

    start: rot.Quaternion
    body_rate: Vector
    t0_s: float = 0.0

    def state(self, t_s: float) -> MotionState:
        dt = t_s - self.t0_s
        w = self.body_rate
        q = rot.quat_multiply(self.start, rot.rotation_vector((w[0] * dt, w[1] * dt, w[2] * dt)))
        return MotionState(q, w)


@dataclass(frozen=True)
class Mount:
    """How a chip sits on the board: ``chip_from_body`` maps body-frame vectors to chip axes."""

    chip_from_body: rot.Matrix = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))

    @classmethod
    def axes(cls, x: str, y: str, z: str) -> Mount:
        """Chip axes named by body axes, e.g. ``Mount.axes('y', '-x', 'z')``."""
        names = {"x": 0, "y": 1, "z": 2}
        rows = []
        for spec in (x, y, z):
            sign = -1.0 if spec.startswith("-") else 1.0
            axis = spec.lstrip("+-")
            check_choice("axis", axis, tuple(names))
            row = [0.0, 0.0, 0.0]
            row[names[axis]] = sign
            rows.append(tuple(row))
        det = _det(rows)
        if abs(det - 1.0) > 1e-9:
            raise ConfigError("axes", (x, y, z), "a right-handed permutation of body axes")
        return cls(tuple(rows))  # type: ignore[arg-type]

    @classmethod
    def misaligned(cls, x_deg: float, y_deg: float, z_deg: float) -> Mount:
        """Small misalignment: the chip rotated by the given angles about body x, y, z."""
        q = rot.rotation_vector(tuple(math.radians(a) for a in (x_deg, y_deg, z_deg)))
        c = rot.to_matrix(q)
        return cls(tuple(tuple(c[j][i] for j in range(3)) for i in range(3)))  # type: ignore


@dataclass(frozen=True)
class Airframe:
    """The airframe's magnetic disturbance: ``B_body' = soft_iron @ B_body + hard_iron``."""

    hard_iron_gauss: Vector = (0.0, 0.0, 0.0)
    soft_iron: rot.Matrix = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))


def _det(m: Sequence[Sequence[float]]) -> float:
    return (m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]))


class WorldInput:
    """A chip's input from the world (:meth:`World.source`): ``at(t_ns)`` is the quantity at
    virtual time ``t_ns`` in the chip's axes, and so is calling the input.

    ``at`` is a function made for the world as it is: the motion in force now, its start and
    time offset, Earth, the airframe and this input's mounting bound into it. The world makes
    it again whenever one of them changes (:meth:`World.set_motion`, ``hold``, ``spin``, a new
    ``motion``, ``earth`` or ``airframe``); times before the motion's start go to the world's
    general path, which finds the motion that was in force then. A chip may keep ``at`` for
    as long as nothing but its own sampling runs.
    """

    __slots__ = ("__weakref__", "at", "chip_from_body", "quantity")

    def __init__(self, quantity: str, chip_from_body: rot.Matrix | None, at: InputFn) -> None:
        self.quantity = quantity
        self.chip_from_body = chip_from_body
        self.at = at

    def __call__(self, t_ns: int) -> Vector:
        return self.at(t_ns)


def _nothing_earlier(t_ns: int) -> Vector:
    """What comes before the start of time (the general path's ``earlier``: never asked)."""
    raise AssertionError(f"no motion before the start of time ({t_ns} ns)")


def _body_rate_at(motion: Motion) -> Callable[[float], Vector]:
    """The motion's body rate at its own time: its ``body_rate_at``, or its state's rate."""
    at = getattr(motion, "body_rate_at", None)
    if at is not None:
        return at
    return lambda t: motion.state(t).body_rate


def _attitude_and_accel_at(motion: Motion) -> Callable[[float], tuple[rot.Quaternion, Vector]]:
    """The motion's attitude and linear acceleration at its own time: its
    ``attitude_and_accel_at``, or its state's."""
    at = getattr(motion, "attitude_and_accel_at", None)
    if at is not None:
        return at

    def from_state(t: float) -> tuple[rot.Quaternion, Vector]:
        s = motion.state(t)
        return s.attitude, s.linear_accel

    return from_state


def _attitude_at(motion: Motion) -> Callable[[float], rot.Quaternion]:
    """The motion's attitude at its own time: its ``attitude_at``, or its state's."""
    at = getattr(motion, "attitude_at", None)
    if at is not None:
        return at
    return lambda t: motion.state(t).attitude


# Settings the world's inputs are made from: assigning one makes them again.
_INPUT_SETTINGS = frozenset({"motion", "earth", "airframe"})


@dataclass
class World:
    """Earth, airframe and motion, read on a rig's clock."""

    clock: VirtualClock
    earth: Earth = field(default_factory=Earth)
    airframe: Airframe = field(default_factory=Airframe)
    motion: Motion = field(default_factory=lambda: Hold((1.0, 0.0, 0.0, 0.0)))
    temperature_c: float = 25.0

    def __post_init__(self) -> None:
        self._history: list[tuple[float, Motion, float]] = []
        self.motion_start_s = -math.inf
        self._offset = 0.0
        self._inputs: weakref.WeakSet[WorldInput] = weakref.WeakSet()

    def __setattr__(self, name: str, value: object) -> None:
        object.__setattr__(self, name, value)
        if name in _INPUT_SETTINGS and "_inputs" in self.__dict__:
            self._make_inputs()

    # -- setting the motion ---------------------------------------------------------------------
    def set_motion(self, motion: Motion, *, local_time: bool = False) -> None:
        """From now on the airframe follows ``motion``; what happened before now stays as it was.

        Lazy chips may compute samples of the past after this call, so the world keeps every
        earlier motion with the time it began. ``local_time=True`` evaluates the new motion
        at the time since now (a scenario phase starting at its own zero).
        """
        start = self.clock.now_ns / 1e9
        self._history = [h for h in self._history if h[0] < start]
        self._history.append((self.motion_start_s, self.motion, self._offset))
        self.motion_start_s = start
        self._offset = start if local_time else 0.0
        self.motion = motion  # last: the inputs are made again from all three

    def hold(self, pitch: float = 0.0, roll: float = 0.0, yaw: float = 0.0) -> None:
        """Hold the airframe still at (pitch, roll, yaw) degrees, the paper's Z-X-Y order."""
        for name, v in (("pitch", pitch), ("roll", roll), ("yaw", yaw)):
            if not isinstance(v, int | float) or not math.isfinite(v):
                raise ConfigError(name, v, "a finite angle in degrees")
        self.set_motion(Hold(rot.from_euler(math.radians(pitch), math.radians(roll),
                                            math.radians(yaw))))

    def spin(self, x: float = 0.0, y: float = 0.0, z: float = 0.0) -> None:
        """From now on rotate at the body rate (x, y, z) deg/s, starting at today's attitude."""
        for name, v in (("x", x), ("y", y), ("z", z)):
            if not isinstance(v, int | float) or not math.isfinite(v):
                raise ConfigError(name, v, "a finite rate in deg/s")
        t = self.clock.now_ns / 1e9
        self.set_motion(Spin(self.state(t).attitude,
                             (math.radians(x), math.radians(y), math.radians(z)), t))

    # -- reading the world ----------------------------------------------------------------------
    def state(self, t_s: float) -> MotionState:
        """The airframe's state at ``t_s``, from the motion that was in force then."""
        motion, offset = self._motion_at(t_s)
        return motion.state(t_s - offset)

    def _motion_at(self, t_s: float) -> tuple[Motion, float]:
        """The motion in force at ``t_s`` and the time it is evaluated from."""
        if t_s >= self.motion_start_s or not self._history:
            return self.motion, self._offset
        for start, motion, offset in reversed(self._history):
            if t_s >= start:
                return motion, offset
        _, motion, offset = self._history[0]
        return motion, offset

    # The three inputs at any time: each finds the motion in force then and evaluates only what
    # it needs (the rate its ``body_rate_at``, force and field its ``attitude_and_accel_at``,
    # which give the state's very numbers).
    def specific_force(self, t_ns: int) -> Vector:
        """Specific force in body axes, m/s^2 (flat and still: (0, 0, +g))."""
        return self._general("specific_force", t_ns)

    def angular_rate(self, t_ns: int) -> Vector:
        """Body angular rate, rad/s."""
        return self._general("angular_rate", t_ns)

    def magnetic_field(self, t_ns: int) -> Vector:
        """Magnetic field in body axes, gauss (Earth field through the airframe's iron)."""
        return self._general("magnetic_field", t_ns)

    def _general(self, quantity: str, t_ns: int) -> Vector:
        motion, offset = self._motion_at(t_ns / 1e9)
        return self._input_at(quantity, motion, -math.inf, offset, None, _nothing_earlier)(t_ns)

    def euler_deg(self, t_ns: int) -> tuple[float, float, float]:
        """True (pitch, roll, yaw) in degrees at ``t_ns``."""
        return tuple(math.degrees(a) for a in rot.to_euler(self.state(t_ns / 1e9).attitude))

    def source(self, quantity: str, mount: Mount | None = None) -> WorldInput:
        """A chip's input: ``quantity`` at time t_ns in the chip's axes for ``mount``."""
        check_choice("quantity", quantity, QUANTITIES)
        m = None if mount is None or mount == Mount() else mount.chip_from_body
        world_input = WorldInput(quantity, m, self._input_now(quantity, m))
        self._inputs.add(world_input)
        return world_input

    # -- the inputs' functions ------------------------------------------------------------------
    def _make_inputs(self) -> None:
        """Make every input's function again (a setting it was made from has changed)."""
        for world_input in self._inputs:
            world_input.at = self._input_now(world_input.quantity, world_input.chip_from_body)

    def _input_now(self, quantity: str, m: rot.Matrix | None) -> InputFn:
        """``quantity``'s function for the world as it is now; earlier motions through the
        general path."""
        return self._input_at(quantity, self.motion, self.motion_start_s, self._offset, m,
                              getattr(self, quantity))

    def _input_at(self, quantity: str, motion: Motion, start: float, offset: float,
                  m: rot.Matrix | None, earlier: InputFn) -> InputFn:
        """``quantity`` at t_ns in chip axes (``m``: chip_from_body, None for body axes) while
        ``motion`` is in force, from ``start`` (seconds) on and evaluated at t - ``offset``;
        before ``start``, ``earlier(t_ns)`` in body axes. Each is one function of the sample
        time, with the settings bound, doing what reading the world did step by step."""
        apply = rot.apply
        if quantity == "angular_rate":
            rate_at = _body_rate_at(motion)

            def angular_rate(t_ns: int) -> Vector:
                t = t_ns / 1e9
                w = earlier(t_ns) if t < start else rate_at(t - offset)
                return w if m is None else apply(m, w)

            return angular_rate
        if quantity == "specific_force":
            if getattr(motion, "accelerates", True):
                return self._specific_force_at(motion, start, offset, m, earlier)
            return self._gravity_alone_at(motion, start, offset, m, earlier)
        field_enu = self.earth.field_enu
        soft_iron = self.airframe.soft_iron
        (s00, s01, s02), (s10, s11, s12), (s20, s21, s22) = soft_iron
        hx, hy, hz = self.airframe.hard_iron_gauss
        attitude_at = _attitude_at(motion)
        body_from_nav = rot.transpose_apply_rotation

        def magnetic_field(t_ns: int) -> Vector:
            t = t_ns / 1e9
            if t < start:
                b = earlier(t_ns)
            else:
                # apply(soft_iron, transpose_apply(to_matrix(q), field_enu)) + hard iron,
                # the soft iron's products and sums written out in apply's order
                fx, fy, fz = body_from_nav(attitude_at(t - offset), field_enu)
                b = (s00 * fx + s01 * fy + s02 * fz + hx,
                     s10 * fx + s11 * fy + s12 * fz + hy,
                     s20 * fx + s21 * fy + s22 * fz + hz)
            return b if m is None else apply(m, b)

        return magnetic_field

    def _specific_force_at(self, motion: Motion, start: float, offset: float,
                           m: rot.Matrix | None, earlier: InputFn) -> InputFn:
        """:meth:`_input_at`'s specific force for a motion that may accelerate."""
        attitude_at = _attitude_and_accel_at(motion)
        gravity = self.earth.gravity_mps2
        vertical, body_from_nav, apply = (rot.transpose_apply_vertical,
                                          rot.transpose_apply_rotation, rot.apply)

        def specific_force(t_ns: int) -> Vector:
            t = t_ns / 1e9
            if t < start:
                f = earlier(t_ns)
            else:
                q, a = attitude_at(t - offset)
                v_z = a[2] + gravity
                # no horizontal acceleration: C^T (0, 0, v_z) from C's third row, while its
                # terms are nonzero (rot.transpose_apply_vertical says when they are not)
                f = vertical(q, v_z) if a[0] == 0.0 and a[1] == 0.0 else None
                if f is None:
                    f = body_from_nav(q, (a[0], a[1], v_z))
            return f if m is None else apply(m, f)

        return specific_force

    def _gravity_alone_at(self, motion: Motion, start: float, offset: float,
                          m: rot.Matrix | None, earlier: InputFn) -> InputFn:
        """:meth:`_input_at`'s specific force for a motion that never accelerates: the
        acceleration (0, 0, 0) leaves ``v_z = 0.0 + g``, which is g itself (g is finite and
        nonzero), and ``rot.transpose_apply_vertical(q, g)`` written out, with its fallback."""
        attitude_at = _attitude_at(motion)
        g = self.earth.gravity_mps2
        up = (0.0, 0.0, g)
        body_from_nav, apply = rot.transpose_apply_rotation, rot.apply

        def specific_force(t_ns: int) -> Vector:
            t = t_ns / 1e9
            if t < start:
                f = earlier(t_ns)
            else:
                q = attitude_at(t - offset)
                w, x, y, z = q
                fx = 2.0 * (x * z - w * y) * g
                fy = 2.0 * (y * z + w * x) * g
                fz = (1.0 - 2.0 * (x * x + y * y)) * g
                f = (fx, fy, fz) if fx and fy and fz else body_from_nav(q, up)
            return f if m is None else apply(m, f)

        return specific_force
