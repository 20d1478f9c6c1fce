"""Motion profiles: attitude, body rate and linear acceleration, consistent at any time.

Every profile here is built from Euler-angle trajectories whose angles *and* angle rates are
given analytically, and the body rate is derived from them exactly for the paper's Z-X-Y order:

    C_b^n = Rz(yaw) Rx(pitch) Ry(roll)
    w_b = Ry(roll)^T Rx(pitch)^T (0, 0, yaw') + Ry(roll)^T (pitch', 0, 0) + (0, roll', 0)

so integrating the reported rate reproduces the reported attitude (a test holds them together).
Angles are in degrees at the API, radians inside.
"""

from __future__ import annotations

import csv
import math
from bisect import bisect_right
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import NamedTuple

import numpy as np

from . import rotation as rot
from .errors import ConfigError
from .world import MotionState

Vector = tuple[float, float, float]
AngleFn = Callable[[float], tuple[float, float]]  # t -> (angle rad, rate rad/s)
AttitudeFn = Callable[[float], rot.Quaternion]
AttitudeAndAccelFn = Callable[[float], tuple[rot.Quaternion, Vector]]
_sin, _cos = math.sin, math.cos


def body_rate_from_euler(pitch: float, roll: float, pitch_rate: float, roll_rate: float,
                         yaw_rate: float) -> Vector:
    """Body angular rate for Z-X-Y Euler rates (see the module docstring)."""
    cp, sp = _cos(pitch), _sin(pitch)
    cr, sr = _cos(roll), _sin(roll)
    # Rx(pitch)^T (0, 0, yaw') = (0, sp*yaw', cp*yaw'); add (pitch', 0, 0); then Ry(roll)^T
    vx = pitch_rate
    vy = sp * yaw_rate
    vz = cp * yaw_rate
    return (cr * vx - sr * vz, vy + roll_rate, sr * vx + cr * vz)


@dataclass(frozen=True)
class Constant:
    """An angle held at ``angle`` rad: (angle, 0)."""

    angle: float

    def __call__(self, t: float) -> tuple[float, float]:
        return self.angle, 0.0


@dataclass(frozen=True)
class Sinusoid:
    """mean + amplitude sin(omega t + phase) rad, with its exact rate
    amplitude omega cos(omega t + phase) (``rate_amplitude`` = amplitude * omega, formed once)."""

    mean: float
    amplitude: float
    omega: float
    phase: float
    rate_amplitude: float = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "rate_amplitude", self.amplitude * self.omega)

    def __call__(self, t: float) -> tuple[float, float]:
        x = self.omega * t + self.phase
        return self.mean + self.amplitude * _sin(x), self.rate_amplitude * _cos(x)


def constant(value_deg: float) -> AngleFn:
    return Constant(math.radians(value_deg))


def sinusoid(mean_deg: float, amplitude_deg: float, frequency_hz: float,
             phase_deg: float = 0.0) -> AngleFn:
    """mean + A sin(2 pi f t + phase), with its exact rate A 2 pi f cos(2 pi f t + phase)."""
    return Sinusoid(math.radians(mean_deg), math.radians(amplitude_deg), 2 * math.pi * frequency_hz,
                    math.radians(phase_deg))


class _Axis(NamedTuple):
    """One Euler angle as :func:`_euler_functions` evaluates it: a :class:`Sinusoid`'s or a
    :class:`Constant`'s numbers (``call`` None), or any other angle function to call."""

    call: AngleFn | None
    moves: bool = False
    mean: float = 0.0
    amplitude: float = 0.0
    omega: float = 0.0
    phase: float = 0.0
    rate_amplitude: float = 0.0


def _axis(fn: AngleFn) -> _Axis:
    if type(fn) is Sinusoid:
        return _Axis(None, True, fn.mean, fn.amplitude, fn.omega, fn.phase, fn.rate_amplitude)
    if type(fn) is Constant:
        return _Axis(None, False, fn.angle)
    return _Axis(fn)


def _euler_functions(pitch: AngleFn, roll: AngleFn, yaw: AngleFn,
                     accel: Callable[[float], Vector] | None
                     ) -> tuple[Callable[[float], Vector], AttitudeFn, AttitudeAndAccelFn]:
    """``EulerMotion.body_rate_at``, ``attitude_at`` and ``attitude_and_accel_at`` for these
    angle functions.

    Each evaluates the three angles in one function: a sinusoid's or a constant's numbers
    written out (the very operations of its ``__call__``), any other angle function called.
    The rate leaves out the yaw angle, the attitude the rates: nothing they return uses them.
    """
    p_call, p_moves, pm, pa, pw, pp, paw = _axis(pitch)
    r_call, r_moves, rm, ra, rw, rp, raw = _axis(roll)
    y_call, y_moves, ym, ya, yw, yp, yaw_ = _axis(yaw)

    def body_rate_at(t: float) -> Vector:
        if p_call is not None:
            p, pd = p_call(t)
        elif p_moves:
            x = pw * t + pp
            p, pd = pm + pa * _sin(x), paw * _cos(x)
        else:
            p, pd = pm, 0.0
        if r_call is not None:
            r, rd = r_call(t)
        elif r_moves:
            x = rw * t + rp
            r, rd = rm + ra * _sin(x), raw * _cos(x)
        else:
            r, rd = rm, 0.0
        if y_call is not None:
            yd = y_call(t)[1]
        elif y_moves:
            yd = yaw_ * _cos(yw * t + yp)
        else:
            yd = 0.0
        # body_rate_from_euler(p, r, pd, rd, yd), written out
        cp, sp = _cos(p), _sin(p)
        cr, sr = _cos(r), _sin(r)
        vz = cp * yd
        return (cr * pd - sr * vz, sp * yd + rd, sr * pd + cr * vz)

    def attitude_at(t: float) -> rot.Quaternion:
        if p_call is not None:
            p = p_call(t)[0]
        elif p_moves:
            p = pm + pa * _sin(pw * t + pp)
        else:
            p = pm
        if r_call is not None:
            r = r_call(t)[0]
        elif r_moves:
            r = rm + ra * _sin(rw * t + rp)
        else:
            r = rm
        if y_call is not None:
            y = y_call(t)[0]
        elif y_moves:
            y = ym + ya * _sin(yw * t + yp)
        else:
            y = ym
        return rot.from_euler(p, r, y)

    def attitude_and_accel_at(t: float) -> tuple[rot.Quaternion, Vector]:
        return attitude_at(t), (accel(t) if accel is not None else (0.0, 0.0, 0.0))

    return body_rate_at, attitude_at, attitude_and_accel_at


@dataclass(frozen=True)
class EulerMotion:
    """Attitude from three angle functions; linear acceleration from an optional function.

    ``state`` calls the angle functions; ``body_rate_at(t_s)`` is ``state(t_s).body_rate``
    without the attitude, ``attitude_at(t_s)`` is ``state(t_s).attitude`` alone and
    ``attitude_and_accel_at(t_s)`` is ``state(t_s)``'s attitude and linear acceleration
    without the rate, each made once for the motion (the angle functions are functions of time
    only, so evaluating them again gives the same angles). ``accelerates`` is False when there
    is no ``accel``: the linear acceleration is then (0, 0, 0) at every time.
    """

    pitch: AngleFn
    roll: AngleFn
    yaw: AngleFn
    accel: Callable[[float], Vector] | None = None
    body_rate_at: Callable[[float], Vector] = field(init=False, repr=False, compare=False)
    attitude_at: AttitudeFn = field(init=False, repr=False, compare=False)
    attitude_and_accel_at: AttitudeAndAccelFn = field(init=False, repr=False, compare=False)
    accelerates: bool = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        rate, attitude, attitude_and_accel = _euler_functions(self.pitch, self.roll, self.yaw,
                                                              self.accel)
        object.__setattr__(self, "body_rate_at", rate)
        object.__setattr__(self, "attitude_at", attitude)
        object.__setattr__(self, "attitude_and_accel_at", attitude_and_accel)
        object.__setattr__(self, "accelerates", self.accel is not None)

    def state(self, t_s: float) -> MotionState:
        p, pd = self.pitch(t_s)
        r, rd = self.roll(t_s)
        y, yd = self.yaw(t_s)
        q = rot.from_euler(p, r, y)
        w = body_rate_from_euler(p, r, pd, rd, yd)
        a = self.accel(t_s) if self.accel is not None else (0.0, 0.0, 0.0)
        return MotionState(q, w, a)


def static(pitch: float = 0.0, roll: float = 0.0, yaw: float = 0.0) -> EulerMotion:
    """Still at (pitch, roll, yaw) degrees."""
    return EulerMotion(constant(pitch), constant(roll), constant(yaw))


@dataclass(frozen=True)
class TurntableAxis:
    """One axis of the three-axis rate table: mean + amplitude sin(2 pi f t)."""

    mean_deg: float
    amplitude_deg: float
    frequency_hz: float


PAPER_TURNTABLE = {
    "pitch": TurntableAxis(0.0, 25.0, 0.5),
    "roll": TurntableAxis(0.0, 20.0, 1.0),
    "yaw": TurntableAxis(180.0, 20.0, 1.0),
}


def turntable(axes: Sequence[str] = ("pitch", "roll", "yaw"),
              table: dict[str, TurntableAxis] | None = None) -> EulerMotion:
    """The paper's turntable (NOTES section 7): the named axes swing, the others hold their mean."""
    table = table or PAPER_TURNTABLE
    for axis in axes:
        if axis not in table:
            raise ConfigError("axes", axis, f"a turntable axis: {', '.join(table)}")
    fns = {}
    for name, spec in table.items():
        if name in axes:
            fns[name] = sinusoid(spec.mean_deg, spec.amplitude_deg, spec.frequency_hz)
        else:
            fns[name] = constant(spec.mean_deg)
    return EulerMotion(fns["pitch"], fns["roll"], fns["yaw"])


def _smoothstep(u: float) -> tuple[float, float]:
    """s(u) = 3u^2 - 2u^3 on [0, 1] and its derivative."""
    u = min(1.0, max(0.0, u))
    return u * u * (3 - 2 * u), 6 * u * (1 - u)


@dataclass(frozen=True)
class Waypoints:
    """Held attitudes joined by smooth (smoothstep) moves: the calibration procedures.

    ``points`` is a list of (pitch, roll, yaw) degrees; each is held for ``hold_s`` and reached
    from the previous one in ``move_s``.
    """

    points: tuple[tuple[float, float, float], ...]
    hold_s: float
    move_s: float

    def __post_init__(self) -> None:
        if not self.points:
            raise ConfigError("points", self.points, "at least one attitude")
        if not self.hold_s > 0 or not self.move_s >= 0:
            raise ConfigError("hold_s/move_s", (self.hold_s, self.move_s),
                              "hold_s > 0 and move_s >= 0 seconds")

    @property
    def duration_s(self) -> float:
        return len(self.points) * self.hold_s + (len(self.points) - 1) * self.move_s

    def segment(self, t_s: float) -> tuple[int, bool, float]:
        """(index of the held point, whether it is being held, time into the segment)."""
        period = self.hold_s + self.move_s
        k = int(max(0.0, t_s) // period)
        if k >= len(self.points):
            return len(self.points) - 1, True, 0.0
        into = t_s - k * period
        return k, into < self.hold_s or k == len(self.points) - 1, into

    def state(self, t_s: float) -> MotionState:
        k, holding, into = self.segment(t_s)
        a = [math.radians(v) for v in self.points[k]]
        if holding:
            return MotionState(rot.from_euler(*a))
        b = [math.radians(v) for v in self.points[k + 1]]
        s, ds = _smoothstep((into - self.hold_s) / self.move_s)
        angles = [x + (y - x) * s for x, y in zip(a, b, strict=True)]
        rates = [(y - x) * ds / self.move_s for x, y in zip(a, b, strict=True)]
        q = rot.from_euler(*angles)
        return MotionState(q, body_rate_from_euler(angles[0], angles[1], *rates))

    def hold_windows(self, settle_s: float = 0.0) -> list[tuple[float, float]]:
        """(start, end) seconds of each hold, skipping the first ``settle_s`` of it."""
        period = self.hold_s + self.move_s
        return [(k * period + settle_s, k * period + self.hold_s) for k in range(len(self.points))]


# Six faces for the accelerometer's six-position calibration (NOTES section 2): each body axis
# up (+1 g) and then down (-1 g), as (pitch, roll, yaw) degrees.
SIX_FACES = (
    (0.0, 0.0, 0.0),     # +Z up (flat)
    (0.0, 180.0, 0.0),   # -Z up (upside down)
    (0.0, -90.0, 0.0),   # +X up (right side up)
    (0.0, 90.0, 0.0),    # -X up
    (90.0, 0.0, 0.0),    # +Y up (nose up)
    (-90.0, 0.0, 0.0),   # -Y up
)


def six_faces(hold_s: float = 2.0, move_s: float = 1.0) -> Waypoints:
    return Waypoints(SIX_FACES, hold_s, move_s)


def tumble(duration_s: float = 40.0, rates_dps: Vector = (113.0, 71.0, 157.0)) -> EulerMotion:
    """A tumbling sequence for magnetometer min/max calibration: incommensurate Euler sweeps.

    Pitch swings over +-80 deg, roll and yaw turn through full circles, so every body axis
    points near every direction of the field within ``duration_s``.
    """
    pitch_hz = rates_dps[0] / 360.0

    def roll(t: float) -> tuple[float, float]:
        w = math.radians(rates_dps[1])
        return (w * t + math.pi) % (2 * math.pi) - math.pi, w

    def yaw(t: float) -> tuple[float, float]:
        w = math.radians(rates_dps[2])
        return (w * t + math.pi) % (2 * math.pi) - math.pi, w

    return EulerMotion(sinusoid(0.0, 80.0, pitch_hz), roll, yaw)


@dataclass(frozen=True)
class VibrationBurst:
    start_s: float
    duration_s: float
    frequency_hz: float
    phase: float


@dataclass
class MicroVibration:
    """Intermittent, low-frequency, small-amplitude vibration (the paper's disturbance).

    Bursts arrive as a Poisson process (``burst_rate_hz``), each lasting ``burst_s`` with a
    Hann envelope, at a frequency drawn uniformly in ``frequency_hz``. During a burst the frame
    translates with peak acceleration ``accel_mps2`` along ``accel_axis_weights`` (body axes)
    and rocks by ``jitter_deg`` in pitch and roll (peak), which is the angular jitter that
    linear vibration of a resiliently mounted board causes. Everything is seeded.
    """

    base: tuple[float, float, float] = (0.0, 0.0, 0.0)
    burst_rate_hz: float = 0.5
    burst_s: float = 0.8
    frequency_hz: tuple[float, float] = (2.0, 8.0)
    accel_mps2: float = 0.6
    jitter_deg: float = 0.35
    accel_axis_weights: Vector = (0.5, 0.5, 1.0)
    seed: int = 0
    horizon_s: float = 3600.0
    bursts: list[VibrationBurst] = field(init=False)

    def __post_init__(self) -> None:
        for name in ("burst_rate_hz", "burst_s", "accel_mps2", "jitter_deg"):
            value = getattr(self, name)
            if not isinstance(value, int | float) or value < 0:
                raise ConfigError(name, value, "a number >= 0")
        lo, hi = self.frequency_hz
        if not 0 < lo <= hi:
            raise ConfigError("frequency_hz", self.frequency_hz, "(low, high) with 0 < low <= high")
        rng = np.random.default_rng(np.random.SeedSequence(self.seed, spawn_key=(0x56494252,)))
        bursts = []
        t = 0.0
        while self.burst_rate_hz > 0:
            t += rng.exponential(1.0 / self.burst_rate_hz)
            if t > self.horizon_s:
                break
            bursts.append(VibrationBurst(t, self.burst_s, float(rng.uniform(lo, hi)),
                                         float(rng.uniform(0, 2 * math.pi))))
            t += self.burst_s
        self.bursts = bursts
        self._starts = [b.start_s for b in bursts]
        self._base = tuple(math.radians(v) for v in self.base)
        norm = math.sqrt(sum(w * w for w in self.accel_axis_weights)) or 1.0
        self._axis = tuple(w / norm for w in self.accel_axis_weights)

    def _burst(self, t_s: float) -> VibrationBurst | None:
        i = bisect_right(self._starts, t_s) - 1
        if i < 0:
            return None
        b = self.bursts[i]
        return b if t_s < b.start_s + b.duration_s else None

    def state(self, t_s: float) -> MotionState:
        pitch, roll, yaw = self._base
        b = self._burst(t_s)
        if b is None:
            return MotionState(rot.from_euler(pitch, roll, yaw))
        u = (t_s - b.start_s) / b.duration_s
        env = 0.5 - 0.5 * math.cos(2 * math.pi * u)
        denv = math.pi * math.sin(2 * math.pi * u) / b.duration_s
        w = 2 * math.pi * b.frequency_hz
        s, c = math.sin(w * t_s + b.phase), math.cos(w * t_s + b.phase)
        j = math.radians(self.jitter_deg)
        dp = j * env * s
        dp_rate = j * (denv * s + env * w * c)
        dr = j * env * math.sin(w * t_s + b.phase + 1.3)
        dr_rate = j * (denv * math.sin(w * t_s + b.phase + 1.3)
                       + env * w * math.cos(w * t_s + b.phase + 1.3))
        p, r = pitch + dp, roll + dr
        q = rot.from_euler(p, r, yaw)
        rate = body_rate_from_euler(p, r, dp_rate, dr_rate, 0.0)
        a_body = tuple(self.accel_mps2 * env * s * k for k in self._axis)
        a_nav = rot.apply(rot.to_matrix(q), a_body)
        return MotionState(q, rate, a_nav)


@dataclass(frozen=True)
class Phase:
    name: str
    duration_s: float
    motion: object


class PhasedMotion:
    """Motions one after another; each phase's time starts at zero."""

    def __init__(self, phases: Sequence[Phase]) -> None:
        if not phases:
            raise ConfigError("phases", phases, "at least one phase")
        self.phases = tuple(phases)
        self.starts = []
        t = 0.0
        for phase in self.phases:
            if not phase.duration_s > 0:
                raise ConfigError(f"{phase.name}.duration_s", phase.duration_s, "a duration > 0")
            self.starts.append(t)
            t += phase.duration_s
        self.duration_s = t

    def phase_at(self, t_s: float) -> tuple[int, float]:
        i = max(0, min(len(self.phases) - 1, bisect_right(self.starts, t_s) - 1))
        return i, t_s - self.starts[i]

    def state(self, t_s: float) -> MotionState:
        i, local = self.phase_at(t_s)
        return self.phases[i].motion.state(local)


class RecordedTrajectory:
    """A trajectory from a CSV file: columns ``t_s, pitch_deg, roll_deg, yaw_deg``.

    Angles are interpolated linearly (yaw unwrapped), and the body rate is the exact rate of
    that interpolation, so attitude and rate stay consistent. Optional columns ``ax, ay, az``
    (ENU linear acceleration, m/s^2) are interpolated too.
    """

    REQUIRED = ("t_s", "pitch_deg", "roll_deg", "yaw_deg")

    def __init__(self, path: str | Path) -> None:
        path = Path(path)
        try:
            with path.open(newline="") as handle:
                rows = list(csv.DictReader(handle))
        except OSError as exc:
            reason = f"a readable CSV file ({exc.strerror})"
            raise ConfigError("trajectory", str(path), reason) from None
        if not rows:
            raise ConfigError("trajectory", str(path), "a CSV with a header and >= 2 rows")
        missing = [c for c in self.REQUIRED if c not in rows[0]]
        if missing:
            raise ConfigError("trajectory", str(path), f"columns {', '.join(self.REQUIRED)} "
                              f"(missing {', '.join(missing)})")
        try:
            data = np.array([[float(r[c]) for c in self.REQUIRED] for r in rows])
            accel = (np.array([[float(r[c]) for c in ("ax", "ay", "az")] for r in rows])
                     if "ax" in rows[0] else None)
        except ValueError as exc:
            raise ConfigError("trajectory", str(path), f"numbers in every column ({exc})") from None
        if len(data) < 2 or np.any(np.diff(data[:, 0]) <= 0):
            raise ConfigError("trajectory", str(path), ">= 2 rows with increasing t_s")
        self.t = data[:, 0] - data[0, 0]
        angles = np.radians(data[:, 1:4])
        angles[:, 2] = np.unwrap(angles[:, 2])
        self.angles = angles
        self.accel = accel
        self.duration_s = float(self.t[-1])

    def state(self, t_s: float) -> MotionState:
        t = self.t
        i = int(min(max(np.searchsorted(t, t_s, side="right") - 1, 0), len(t) - 2))
        dt = t[i + 1] - t[i]
        u = min(max((t_s - t[i]) / dt, 0.0), 1.0)
        a0, a1 = self.angles[i], self.angles[i + 1]
        moving = 0.0 <= t_s - t[i] <= dt
        angles = [float(x + (y - x) * u) for x, y in zip(a0, a1, strict=True)]
        rates = [float((y - x) / dt) if moving else 0.0 for x, y in zip(a0, a1, strict=True)]
        q = rot.from_euler(*angles)
        w = body_rate_from_euler(angles[0], angles[1], *rates)
        acc = (0.0, 0.0, 0.0)
        if self.accel is not None:
            acc = tuple(float(x + (y - x) * u) for x, y in
                        zip(self.accel[i], self.accel[i + 1], strict=True))
        return MotionState(q, w, acc)
