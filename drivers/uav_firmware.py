"""The UAV's firmware: the paper's frame loop over the HAL.

Each frame (paper section 1, Fig. 1):

1. acquire: read each sensor ``mean_samples`` times (one six-byte burst, or six single-register
   transactions as the GY-80 demo code does) and average (:func:`drivers.acquisition.mean_filter`);
   the HMC5883L either runs continuously or is triggered once per frame (single-measurement
   mode) and read when its conversion is done;
2. calibrate: the six-position accelerometer fit, the gyro's static bias and the magnetometer's
   min/max fit (eq. 1-7), all in raw counts;
3. fuse: the paper's gradient-descent filter with RK2 and Euler extraction
   (:class:`fusion.PaperFilter`);
4. pack the telemetry payload (angles, sequence number, status) and transmit it.

Every routine with a compute cost runs through the platform's ``Compute`` (``mean_filter``,
``calibrate``, ``attitude``, ``accel_mag_attitude``), so an emulated MCU charges its modelled
time; bus traffic and delays spend their own time. The frame is paced by
:class:`drivers.scheduler.FrameScheduler` and every frame's timing is returned.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from fusion import AccelMagEstimator, PaperFilter, PaperFilterAsPrinted

from . import telemetry
from .acquisition import mean_filter
from .hal import BusRecovery, Clock, Compute, Delay, DirectCompute
from .l3g4200d import SENSITIVITY_DPS
from .nrf24l01 import RadioSettings
from .radio_link import PAPER_LINK, configure_link
from .scheduler import FrameScheduler, FrameTiming
from .telemetry import Status

SENSORS = ("accel", "gyro", "mag")
READ_MODES = ("burst", "single_register")
MAG_MODES = ("continuous", "single")
ROUTINES = ("mean_filter", "calibrate", "attitude", "accel_mag_attitude")
# How the fusion code evaluates the gradient (eq. 21-22): shared subexpressions, or the printed
# Jacobian term by term; the same filter, different code (docs/fusion.md).
FILTERS = {"factored": PaperFilter, "as-printed": PaperFilterAsPrinted}
ACCEL_FULL_RES_LSB_PER_G = 256.0  # ADXL345 FULL_RES, adxl345.md 3.1
HMC5883L_CONVERSION_US = 6000.0  # single measurement, command to data (hmc5883l.md 3.3)
BOOT_SETTLE_US = 100_000.0  # after configuring: every sensor has produced fresh samples
READ_RETRIES = 1  # a failed sensor read is retried once, after a bus recovery
STALE_FRAMES = 10  # identical raw means this many frames in a row: the sensor is stuck
# Plausibility windows (firmware's choice, docs/faults.md): specific force magnitude in g
# (the bench's motions stay well inside), and the field magnitude against the Earth's 0.46 G.
ACCEL_PLAUSIBLE_G = (0.5, 1.6)
MAG_PLAUSIBLE_GAUSS = (0.2, 0.8)
GYRO_SATURATION_LSB = 32767
ACCEL_SATURATION_LSB = 4095  # 13-bit full resolution at +-16 g


@dataclass(frozen=True)
class AcquisitionPlan:
    """What one frame reads: read style, samples per sensor, the magnetometer's mode."""

    read_mode: str = "burst"
    mean_samples: tuple[int, int, int] = (1, 1, 1)  # accel, gyro, mag
    mag_mode: str = "continuous"
    mag_wait: bool = False  # single mode: wait for this frame's conversion (else last frame's)
    mean_window: int | None = None  # sliding mean over this many frames instead

    def __post_init__(self) -> None:
        if self.read_mode not in READ_MODES:
            raise ValueError(f"read_mode={self.read_mode!r} is not allowed: one of {READ_MODES}")
        if self.mag_mode not in MAG_MODES:
            raise ValueError(f"mag_mode={self.mag_mode!r} is not allowed: one of {MAG_MODES}")
        if len(self.mean_samples) != 3 or any(not isinstance(n, int) or n < 1
                                              for n in self.mean_samples):
            raise ValueError(f"mean_samples={self.mean_samples!r} is not allowed: three "
                             "integers >= 1 (accel, gyro, mag)")
        if self.mean_window is not None and self.mean_window < 1:
            raise ValueError(f"mean_window={self.mean_window!r} is not allowed: None or >= 1")


@dataclass(frozen=True)
class SensorRates:
    """Output data rates and ranges the firmware programs into the sensors."""

    accel_hz: float = 100.0
    gyro_hz: float = 100.0
    gyro_full_scale_dps: int = 500
    mag_hz: float = 75.0
    mag_gain: int = 1090
    accel_range_g: int = 16


@dataclass(frozen=True)
class FirmwareSettings:
    frame_period_ns: int = 10_000_000
    scheduling: str = "timer"
    beta: float = 0.8
    inclination_deg: float = 34.17
    acquisition: AcquisitionPlan = field(default_factory=AcquisitionPlan)
    sensors: SensorRates = field(default_factory=SensorRates)
    accel_mag_attitude: bool = False  # the section 3.3 attitude computed every frame too
    gradient: str = "factored"  # a key of FILTERS
    transmit: bool = True
    radio: RadioSettings = PAPER_LINK


@dataclass(frozen=True)
class Calibration:
    """The coefficients the firmware applies, in raw counts (None: not calibrated)."""

    accel: Any = None  # PerAxisCalibration: output in LSB at 256 LSB/g (eq. 3)
    gyro: Any = None  # GyroBiasCalibration in LSB (eq. 4)
    mag: Any = None  # per-axis min/max fit in gauss (eq. 7)

    @property
    def complete(self) -> bool:
        return self.accel is not None and self.gyro is not None and self.mag is not None

    def apply(self, accel: tuple, gyro: tuple, mag: tuple) -> tuple[tuple, tuple, tuple]:
        """Apply what is there; missing coefficients leave that sensor as read."""
        a = self.accel.apply(accel) if self.accel is not None else accel
        g = self.gyro.apply(gyro) if self.gyro is not None else gyro
        m = self.mag.apply(mag) if self.mag is not None else mag
        return a, g, m


@dataclass
class FaultCounters:
    """What the firmware detected and did about it (docs/faults.md)."""

    read_errors: dict[str, int] = field(default_factory=lambda: dict.fromkeys(SENSORS, 0))
    recoveries: int = 0
    implausible: dict[str, int] = field(default_factory=lambda: dict.fromkeys(SENSORS, 0))
    stale: dict[str, int] = field(default_factory=lambda: dict.fromkeys(SENSORS, 0))
    saturated: int = 0
    tx_failed: int = 0
    frames_without: dict[str, int] = field(default_factory=lambda: dict.fromkeys(SENSORS, 0))


@dataclass
class FrameRecord:
    """What one frame did and when (times in ns on the firmware's clock)."""

    seq: int
    timing: FrameTiming
    acquisition_ns: int
    fusion_ns: int
    radio_ns: int
    read_times_ns: tuple[int, int, int]
    euler_deg: tuple[float, float, float]
    quaternion: tuple[float, float, float, float]
    status: int
    tx_ok: bool | None
    retransmits: int
    gyro_rad_s: tuple[float, float, float]
    accel_g: tuple[float, float, float]
    mag_gauss: tuple[float, float, float]


FAULT_BITS = {"accel": Status.ACCEL_FAULT, "gyro": Status.GYRO_FAULT, "mag": Status.MAG_FAULT}


def _norm(v: tuple[float, float, float]) -> float:
    return math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])


def _clipped(raw: tuple[float, float, float] | None, limit: int) -> bool:
    """Whether a sensor's mean reached its full-scale code on some axis."""
    return raw is not None and (abs(raw[0]) >= limit or abs(raw[1]) >= limit
                                or abs(raw[2]) >= limit)


def _within(value: float, bounds: tuple[float, float]) -> bool:
    return bounds[0] <= value <= bounds[1]


class UAVFirmware:
    """The airborne firmware: boots the chips, then runs one frame per call of :meth:`frame`."""

    def __init__(self, accel: Any, gyro: Any, mag: Any, radio: Any, *, clock: Clock,
                 delay: Delay, compute: Compute | None = None,
                 settings: FirmwareSettings | None = None,
                 calibration: Calibration | None = None,
                 bus_recovery: BusRecovery | None = None) -> None:
        self.accel = accel
        self.gyro = gyro
        self.mag = mag
        self.radio = radio
        self.clock = clock
        self.delay = delay
        self.compute = compute or DirectCompute()
        self.settings = settings or FirmwareSettings()
        self.calibration = calibration or Calibration()
        period_s = self.settings.frame_period_ns / 1e9
        if self.settings.gradient not in FILTERS:
            raise ValueError(f"gradient={self.settings.gradient!r} is not allowed: one of "
                             f"{', '.join(FILTERS)}")
        self.filter = FILTERS[self.settings.gradient](self.settings.beta,
                                                      self.settings.inclination_deg, period_s)
        self.accel_mag = AccelMagEstimator() if self.settings.accel_mag_attitude else None
        self.scheduler = FrameScheduler(clock, delay, self.settings.frame_period_ns,
                                        self.settings.scheduling)
        self.bus_recovery = bus_recovery
        self.faults = FaultCounters()
        self._last_good: dict[str, tuple[float, float, float]] = {}
        self._repeats = dict.fromkeys(SENSORS, 0)
        self.seq = 0
        self.previous_overrun = False
        self._window: dict[str, deque] = {}
        self._gyro_scale = math.radians(1.0)
        self._mag_scale = 1.0 / self.settings.sensors.mag_gain

    # -- boot -----------------------------------------------------------------------------------
    def boot(self) -> None:
        """Probe and configure the sensors (and the radio), then align the filter."""
        s = self.settings.sensors
        plan = self.settings.acquisition
        self.accel.probe()
        self.accel.configure(range_g=s.accel_range_g, full_resolution=True, rate_hz=s.accel_hz)
        self.gyro.probe()
        self.gyro.configure(odr_hz=s.gyro_hz, full_scale_dps=s.gyro_full_scale_dps)
        self.mag.probe()
        self.mag.configure(rate_hz=s.mag_hz if plan.mag_mode == "continuous" else 15.0,
                           gain=s.mag_gain, mode=plan.mag_mode)
        self.delay.delay_us(BOOT_SETTLE_US)
        self._gyro_scale = math.radians(SENSITIVITY_DPS[s.gyro_full_scale_dps])
        if self.radio is not None and self.settings.transmit:
            self.radio.init()
            configure_link(self.radio, self.settings.radio)
        self.window_reset()
        a, _, m = self._acquire()[0]
        r = self._mag_scale
        a, _, m = self.calibration.apply(a, (0.0, 0.0, 0.0), (m[0] * r, m[1] * r, m[2] * r))
        self.filter.align(a, m)
        self.scheduler.start()

    def window_reset(self) -> None:
        n = self.settings.acquisition.mean_window
        self._window = {name: deque(maxlen=n) for name in SENSORS} if n else {}

    # -- one frame ------------------------------------------------------------------------------
    def _acquire(self) -> tuple[tuple[tuple, tuple, tuple], tuple[int, int, int], int]:
        plan = self.settings.acquisition
        now = self.clock.monotonic_ns
        run = self.compute.run
        status = 0
        single = plan.mag_mode == "single"
        if single:
            self.mag.set_mode("single")  # trigger this frame's conversion
            triggered = now()
        wait_for_mag = single and plan.mag_wait
        per_register = plan.read_mode == "single_register"
        means = []
        times = []
        for name, sensor, count in zip(SENSORS, (self.accel, self.gyro, self.mag),
                                       plan.mean_samples, strict=True):
            if wait_for_mag and name == "mag":
                remaining = HMC5883L_CONVERSION_US - (now() - triggered) / 1000
                if remaining > 0:
                    self.delay.delay_us(remaining)
            t0 = now()
            try:
                samples = sensor.read_raw_samples(count, per_register)
            except OSError:
                samples, recovered = self._retry_read(name, sensor.read_raw_samples,
                                                      per_register, count)
                if recovered:
                    status |= Status.BUS_RECOVERED
            times.append((t0 + now()) // 2)
            if samples is None:
                status |= FAULT_BITS[name]
                means.append(None)
                continue
            if plan.mean_window:
                window = self._window[name]
                window.extend(samples)
                samples = list(window)
            means.append(run("mean_filter", mean_filter, samples))
        return (means[0], means[1], means[2]), (times[0], times[1], times[2]), status

    def _retry_read(self, name: str,
                    read_samples: Callable[[int, bool], list[tuple[int, int, int]]],
                    per_register: bool, count: int) -> tuple[list | None, bool]:
        """After ``read_samples(count, per_register)`` failed with a bus error: count the error,
        recover the bus and read again, ``READ_RETRIES`` times at most. Returns the samples
        (None when every attempt failed) and whether the bus was recovered."""
        recovered = False
        for _ in range(READ_RETRIES):
            self.faults.read_errors[name] += 1
            if self.bus_recovery is not None:
                self.bus_recovery.recover()
                self.faults.recoveries += 1
                recovered = True
            try:
                return read_samples(count, per_register), recovered
            except OSError:
                pass
        self.faults.read_errors[name] += 1
        return None, recovered

    def _check(self, name: str, value: tuple[float, float, float] | None,
               plausible: bool) -> tuple[bool, bool]:
        """(usable, stale) for one sensor's mean this frame; ``plausible`` says whether its
        value passes the sensor's plausibility window (not looked at when the value is None)."""
        if value is None:
            self._repeats[name] = 0
            return False, False
        stale = False
        if value == self._last_good.get(name):
            self._repeats[name] += 1
            stale = self._repeats[name] >= STALE_FRAMES
        else:
            self._repeats[name] = 0
        self._last_good[name] = value
        if stale:
            self.faults.stale[name] += 1
        if not plausible:
            self.faults.implausible[name] += 1
            return False, stale
        return not stale, stale

    def frame(self) -> FrameRecord:
        """Run one frame: acquire, calibrate, fuse, transmit; then wait for the next tick."""
        scheduler = self.scheduler
        clock = self.clock
        run = self.compute.run
        start = scheduler.begin_frame()
        (a_raw, g_raw, m_raw), read_times, status = self._acquire()
        t_acq = clock.monotonic_ns()
        r = self._mag_scale
        zero = (0.0, 0.0, 0.0)
        m_gauss = (m_raw[0] * r, m_raw[1] * r, m_raw[2] * r) if m_raw is not None else None
        a, g, m = run("calibrate", self.calibration.apply, a_raw or zero, g_raw or zero,
                      m_gauss or zero)
        # plausibility: a sensor that failed, reads nonsense or is stuck is left out of the
        # fusion (a zero vector: the filter skips that correction, docs/fusion.md)
        ok_a, stale_a = self._check("accel", a_raw, _within(
            _norm(a) / ACCEL_FULL_RES_LSB_PER_G, ACCEL_PLAUSIBLE_G))
        ok_g, stale_g = self._check("gyro", g_raw, True)
        ok_m, stale_m = self._check("mag", m_gauss, _within(_norm(m), MAG_PLAUSIBLE_GAUSS))
        if stale_a or stale_g or stale_m:
            status |= Status.STALE
        accel_clipped = _clipped(a_raw, ACCEL_SATURATION_LSB)
        if accel_clipped or _clipped(g_raw, GYRO_SATURATION_LSB):
            # a clipped accelerometer misleads the tilt: fuse the gyro alone
            self.faults.saturated += 1
            status |= Status.SATURATED
            ok_a = ok_a and not accel_clipped
        if not (ok_a and ok_g and ok_m):
            for name, ok in (("accel", ok_a), ("gyro", ok_g), ("mag", ok_m)):
                if not ok:
                    status |= FAULT_BITS[name]
                    self.faults.frames_without[name] += 1
        k = self._gyro_scale
        gyro = (g[0] * k, g[1] * k, g[2] * k) if ok_g else zero
        q = run("attitude", self.filter.update, gyro, a if ok_a else zero, m if ok_m else zero)
        pitch, roll, yaw = self.filter.euler_deg
        if self.accel_mag is not None:
            run("accel_mag_attitude", self.accel_mag.update, gyro, a, m)
        t_fuse = clock.monotonic_ns()
        if self.calibration.complete:
            status |= Status.CALIBRATED
        if self.previous_overrun:
            status |= Status.OVERRUN
        tx_ok = None
        retransmits = 0
        if self.radio is not None and self.settings.transmit:
            payload = telemetry.pack_telemetry(self.seq, pitch, roll, yaw, status)
            try:
                result = self.radio.send(payload)
                tx_ok = bool(result.ok)
                retransmits = int(getattr(result, "retransmits", 0))
            except OSError:
                tx_ok = False
            if not tx_ok:
                self.faults.tx_failed += 1
        t_tx = clock.monotonic_ns()
        timing = scheduler.end_frame()
        self.previous_overrun = timing.overrun
        record = FrameRecord(
            self.seq, timing, t_acq - start, t_fuse - t_acq, t_tx - t_fuse, read_times,
            (pitch, roll, yaw), q, int(status), tx_ok, retransmits, gyro,
            (a[0] / ACCEL_FULL_RES_LSB_PER_G, a[1] / ACCEL_FULL_RES_LSB_PER_G,
             a[2] / ACCEL_FULL_RES_LSB_PER_G), m_gauss or zero)
        self.seq = (self.seq + 1) % telemetry.SEQ_MODULUS
        return record
