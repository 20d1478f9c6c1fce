"""HMC5883L magnetometer driver, written the way the STM32 firmware talks to the part.

Everything goes through the HAL (:mod:`drivers.hal`): register reads are ``write_read`` with a
repeated START, register writes a single ``write``. The pointer is set before every read, so the
driver works whichever pointer rule the part follows (``datasheets/hmc5883l.md`` §1.3).

What it does: probe and check the identification "H43" (§1.1); configure averaging, output
rate, gain, bias and mode (§2.1-§2.3); read a sample in the chip's X, Z, Y register order,
returning X, Y, Z and marking the -4096 overflow code per axis (§2.4); trigger a single
measurement and wait for it by time, by the status register or by the DRDY line (§1.4, §3.3);
account for the one-measurement gain latency (§2.2); run the datasheet's self-test (§4); and
the paper's min/max calibration (eq. 5-7 with the corrected eq. 6, NOTES.md §2 and §8).
"""

from __future__ import annotations

import struct
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from .hal import ONE_BYTE, Clock, Delay, GPIOLine, I2CMaster, read_samples_singly

ADDRESS = 0x1E
IDENTIFICATION = b"H43"
_UNPACK_XZY = struct.Struct(">hhh").unpack  # the data registers: X, Z, Y big-endian (§2.4)
_UNPACK_EACH_XZY = struct.Struct(">hhh").iter_unpack  # samples back to back

REG_CRA, REG_CRB, REG_MR = 0x00, 0x01, 0x02
REG_DATA, REG_SR, REG_IRA = 0x03, 0x09, 0x0A
SR_LOCK, SR_RDY = 0x02, 0x01

AVERAGES = (1, 2, 4, 8)
RATES_HZ = (0.75, 1.5, 3.0, 7.5, 15.0, 30.0, 75.0)
GAINS_LSB_PER_GAUSS = (1370, 1090, 820, 660, 440, 390, 330, 230)
BIAS_MODES = {"normal": 0, "positive": 1, "negative": 2}
MODES = {"continuous": 0, "single": 1, "idle": 2}
OVERFLOW = -4096

MEASUREMENT_US = 6000  # command to data ready (§3.3)
DRDY_POLL_US = 50  # well inside DRDY's 250 us low pulse (§1.4)
STATUS_POLL_US = 500

# Self-test (§4): strap field per axis and the pass window at 390 LSB/G, scaled by gain / 390.
SELF_TEST_GAUSS = (1.16, 1.16, 1.08)
SELF_TEST_WINDOW_390 = (243, 575)
SELF_TEST_START_GAIN = 390

Vector = tuple[float, float, float]


class HMC5883LError(Exception):
    """Base of this driver's errors."""


class ChipNotFoundError(HMC5883LError):
    """Nothing acknowledged the HMC5883L's address."""


class WrongChipError(HMC5883LError):
    """The identification registers do not read "H43"."""


class ConfigurationError(HMC5883LError, ValueError):
    """A driver argument is not one the part supports."""


class MeasurementTimeout(HMC5883LError):
    """No new data arrived in the time allowed."""


class FieldOverflowError(HMC5883LError):
    """An axis read the -4096 overflow code: the field (plus any bias) exceeds the range."""

    def __init__(self, axes: Sequence[str]) -> None:
        self.axes = tuple(axes)
        super().__init__(f"ADC overflow (-4096) on axis {', '.join(self.axes)}; "
                         "choose a lower gain (a larger range)")


class CalibrationError(HMC5883LError, ValueError):
    """The min/max data cannot give a calibration (no samples, or an axis without range)."""


def _choice(argument: str, value: object, allowed: Sequence) -> int:
    if value not in allowed:
        raise ConfigurationError(f"{argument}={value!r} is not allowed: one of "
                                 f"{', '.join(repr(a) for a in allowed)}")
    return list(allowed).index(value)


def self_test_window(gain: int) -> tuple[int, int]:
    """Pass window (counts) of the positive-bias self-test at ``gain`` LSB/G (§4)."""
    low, high = SELF_TEST_WINDOW_390
    return round(low * gain / SELF_TEST_START_GAIN), round(high * gain / SELF_TEST_START_GAIN)


@dataclass(frozen=True)
class MagSample:
    """One reading: raw counts in X, Y, Z order and the gain they were measured with."""

    raw: tuple[int, int, int]
    gain: int

    @property
    def overflow(self) -> tuple[bool, bool, bool]:
        return tuple(v == OVERFLOW for v in self.raw)  # type: ignore[return-value]

    @property
    def gauss(self) -> Vector:
        """Field in gauss (counts / gain, §3.1); raises :class:`FieldOverflowError`."""
        if OVERFLOW in self.raw:
            raise FieldOverflowError([a for a, v in zip("XYZ", self.raw, strict=True)
                                      if v == OVERFLOW])
        g = self.gain
        return self.raw[0] / g, self.raw[1] / g, self.raw[2] / g


@dataclass(frozen=True)
class SelfTestResult:
    """Outcome of :meth:`HMC5883LDriver.self_test`.

    ``counts`` are the last bias-field outputs (X, Y, Z), ``window`` the pass limits at
    ``gain`` (negative for negative bias), ``scale`` the per-axis gain correction
    nominal / measured that the bias field implies (Betaflight-style gain calibration).
    """

    passed: bool
    bias: str
    gain: int
    counts: tuple[int, int, int]
    window: tuple[int, int]
    attempts: int

    @property
    def scale(self) -> Vector:
        nominal = [s * self.gain for s in SELF_TEST_GAUSS]
        return tuple(n / abs(c) if c not in (0, OVERFLOW) else float("nan")
                     for n, c in zip(nominal, self.counts, strict=True))  # type: ignore


@dataclass(frozen=True)
class MagCalibration:
    """The paper's min/max correction: ``m_true_i = (m_i - bias_i) * k_i`` (eq. 7)."""

    bias: Vector
    scale: Vector
    minimum: Vector
    maximum: Vector
    samples: int

    def apply(self, m: Sequence[float]) -> Vector:
        b, k = self.bias, self.scale
        return (m[0] - b[0]) * k[0], (m[1] - b[1]) * k[1], (m[2] - b[2]) * k[2]


class MinMaxCalibrator:
    """Accumulates per-axis extremes of magnetometer samples taken while the airframe tumbles.

    Feed it samples (any unit, X, Y, Z) with :meth:`add`; :meth:`result` gives eq. 5
    ``bias_i = (max_i + min_i) / 2`` and the corrected eq. 6 ``k_i = M_M / (max_i - min_i)``
    with ``M_M = max_j (max_j - min_j)`` (NOTES.md §8 item 6).
    """

    def __init__(self) -> None:
        self.minimum = [float("inf")] * 3
        self.maximum = [float("-inf")] * 3
        self.samples = 0

    def add(self, m: Sequence[float]) -> None:
        lo, hi = self.minimum, self.maximum
        for i in range(3):
            v = float(m[i])
            if v < lo[i]:
                lo[i] = v
            if v > hi[i]:
                hi[i] = v
        self.samples += 1

    def result(self) -> MagCalibration:
        if self.samples == 0:
            raise CalibrationError("no samples: feed the calibrator while the airframe tumbles")
        spans = [hi - lo for lo, hi in zip(self.minimum, self.maximum, strict=True)]
        for axis, span in zip("XYZ", spans, strict=True):
            if not span > 0:
                raise CalibrationError(f"axis {axis} saw no range (max == min); rotate the "
                                       "airframe through attitudes that turn every axis")
        widest = max(spans)  # M_M
        bias = tuple((hi + lo) / 2 for lo, hi in zip(self.minimum, self.maximum, strict=True))
        scale = tuple(widest / span for span in spans)
        return MagCalibration(bias, scale, tuple(self.minimum), tuple(self.maximum),
                              self.samples)  # type: ignore[arg-type]


class HMC5883LDriver:
    """The HMC5883L through an IIC master, with an optional delay, clock and DRDY line."""

    def __init__(self, i2c: I2CMaster, address: int = ADDRESS, delay: Delay | None = None,
                 clock: Clock | None = None, drdy: GPIOLine | None = None) -> None:
        self.i2c = i2c
        self.address = address
        self.delay = delay
        self.clock = clock
        self.drdy = drdy
        # the power-on configuration (§2): 1 sample, 15 Hz, normal, 1090 LSB/G, single
        self.averaging = 1
        self.rate_hz = 15.0
        self.bias = "normal"
        self.gain = 1090
        self.mode = "single"
        # the one-measurement gain pipeline (§2.2): the gain of the part's next measurement and
        # of the data now in its registers
        self._next_gain = 1090
        self._data_gain = 1090

    # -- registers ------------------------------------------------------------------------------
    def read_registers(self, register: int, length: int) -> bytes:
        return bytes(self.i2c.write_read(self.address, ONE_BYTE[register], length))

    def write_register(self, register: int, value: int) -> None:
        self.i2c.write(self.address, bytes((register, value & 0xFF)))

    # -- identity -------------------------------------------------------------------------------
    def probe(self) -> bytes:
        """Read IRA..IRC; raise unless they are "H43" (§1.1)."""
        try:
            ident = self.read_registers(REG_IRA, 3)
        except OSError as error:
            raise ChipNotFoundError(f"no HMC5883L at 0x{self.address:02X}: {error}") from error
        if ident != IDENTIFICATION:
            raise WrongChipError(f"identification at 0x{self.address:02X} reads {ident!r} "
                                 f"(0x{ident.hex()}), expected {IDENTIFICATION!r} (0x483433)")
        return ident

    # -- configuration --------------------------------------------------------------------------
    def configure(self, averaging: int = 1, rate_hz: float = 15.0, gain: int = 1090,
                  mode: str = "continuous", bias: str = "normal") -> None:
        """Write CRA (MA, DO, MS) and CRB (GN), drop any unread result made under the old
        settings (a full data read clears RDY and LOCK, §2.5), then write MR (MD)."""
        ma = _choice("averaging", averaging, AVERAGES)
        do = _choice("rate_hz", rate_hz, RATES_HZ)
        ms = _choice("bias", bias, tuple(BIAS_MODES))
        _choice("gain", gain, GAINS_LSB_PER_GAUSS)
        _choice("mode", mode, tuple(MODES))
        self.write_register(REG_CRA, ma << 5 | do << 2 | ms)
        self.averaging, self.rate_hz, self.bias = averaging, rate_hz, bias
        self._write_gain(gain)
        self.read_registers(REG_DATA, 6)
        self.set_mode(mode)

    def set_gain(self, gain: int) -> None:
        """Write CRB; in continuous mode, discard the one result still made with the old gain."""
        _choice("gain", gain, GAINS_LSB_PER_GAUSS)
        self._write_gain(gain)
        if self.mode == "continuous":
            self._discard_old_gain_result()

    def _write_gain(self, gain: int) -> None:
        self.write_register(REG_CRB, GAINS_LSB_PER_GAUSS.index(gain) << 5)
        self.gain = gain

    def set_mode(self, mode: str) -> None:
        """Write MR's MD bits. 'single' starts one measurement (see :meth:`measure_single`)."""
        md = _choice("mode", mode, tuple(MODES))
        self.write_register(REG_MR, md)
        if self.mode == "continuous":
            self._data_gain = self.gain
        self.mode = mode
        if mode == "single":
            self._data_gain, self._next_gain = self._next_gain, self.gain
        elif mode == "continuous" and self._next_gain != self.gain:
            self._discard_old_gain_result()

    def _discard_old_gain_result(self) -> None:
        """Gain latency (§2.2): clear RDY, wait for the next result (old gain), drop it."""
        self.read_registers(REG_DATA, 6)
        self.wait_ready()
        self.read_registers(REG_DATA, 6)
        self._next_gain = self._data_gain = self.gain

    # -- status and data ------------------------------------------------------------------------
    def status(self) -> tuple[bool, bool]:
        """(LOCK, RDY) from SR (§2.5)."""
        sr = self.read_registers(REG_SR, 1)[0]
        return bool(sr & SR_LOCK), bool(sr & SR_RDY)

    def data_ready(self) -> bool:
        return bool(self.read_registers(REG_SR, 1)[0] & SR_RDY)

    def read_raw(self, per_register: bool = False) -> tuple[int, int, int]:
        """The six data bytes from 0x03 in one read (which also releases LOCK), as X, Y, Z.

        The registers hold X, Z, Y, each big-endian two's complement (§2.4). ``per_register``
        reads them in six single-byte transactions, as the GY-80 demo firmware does.
        """
        if per_register:  # six transactions in address order
            d = read_samples_singly(self.i2c, self.address, REG_DATA, 1)
        else:
            d = self.read_registers(REG_DATA, 6)
        x, z, y = _UNPACK_XZY(d)
        return x, y, z

    def read_raw_samples(self, count: int, per_register: bool = False) -> list[tuple[int, int,
                                                                                   int]]:
        """``count`` samples read one after another, as ``count`` calls of :meth:`read_raw`;
        ``per_register``, their 6 * ``count`` transactions go to the master as one run."""
        if not per_register:
            return [self.read_raw() for _ in range(count)]
        d = read_samples_singly(self.i2c, self.address, REG_DATA, count)
        return [(x, y, z) for x, z, y in _UNPACK_EACH_XZY(d)]

    def read_sample(self) -> MagSample:
        """The data registers now; in continuous mode the latest result."""
        gain = self.gain if self.mode == "continuous" else self._data_gain
        return MagSample(self.read_raw(), gain)

    def read_si(self) -> Vector:
        """The field in gauss (X, Y, Z); raises :class:`FieldOverflowError` on -4096."""
        return self.read_sample().gauss

    # -- waiting --------------------------------------------------------------------------------
    def _elapsed_us(self, start_ns: int | None, waited_us: float) -> float:
        if self.clock is not None and start_ns is not None:
            return (self.clock.monotonic_ns() - start_ns) / 1000
        return waited_us

    def _now_ns(self) -> int | None:
        return self.clock.monotonic_ns() if self.clock is not None else None

    def wait_ready(self, timeout_us: float | None = None) -> None:
        """Poll SR until RDY (§2.5). Time is measured by the clock if given, else by the delays."""
        if self.clock is None and self.delay is None:
            raise ConfigurationError("waiting for RDY needs a delay or a clock for its timeout")
        timeout = timeout_us if timeout_us is not None else self._result_timeout_us()
        start, waited = self._now_ns(), 0.0
        while not self.data_ready():
            if self._elapsed_us(start, waited) > timeout:
                raise MeasurementTimeout(f"RDY not set within {timeout:.0f} us")
            if self.delay is not None:
                self.delay.delay_us(STATUS_POLL_US)
                waited += STATUS_POLL_US

    def wait_drdy(self, timeout_us: float | None = None) -> None:
        """Wait for DRDY's low pulse to end: new data are then in the registers (§1.4)."""
        if self.drdy is None or self.delay is None:
            raise ConfigurationError("waiting for DRDY needs the DRDY line and a delay")
        timeout = timeout_us if timeout_us is not None else self._result_timeout_us()
        start, waited = self._now_ns(), 0.0
        seen_low = False
        while True:
            level = self.drdy.value
            if level == 0:
                seen_low = True
            elif seen_low:
                return
            if self._elapsed_us(start, waited) > timeout:
                raise MeasurementTimeout(f"no DRDY pulse within {timeout:.0f} us")
            self.delay.delay_us(DRDY_POLL_US)
            waited += DRDY_POLL_US

    def _result_timeout_us(self) -> float:
        """Long enough for the slowest first result: 2/f_DO in continuous mode, plus margin."""
        if self.mode == "continuous":
            return 3e6 / self.rate_hz + MEASUREMENT_US
        return 3 * MEASUREMENT_US

    # -- single measurements --------------------------------------------------------------------
    def measure_single(self, wait: str = "status") -> MagSample:
        """Start one measurement (MR = 0x01), wait for it, read it (§2.3, §3.3).

        ``wait``: 'time' (the datasheet's 6 ms), 'status' (poll RDY) or 'drdy' (the DRDY line).
        """
        _choice("wait", wait, ("time", "status", "drdy"))
        if wait == "time" and self.delay is None:
            raise ConfigurationError("wait='time' needs a delay")
        self.set_mode("single")
        if wait == "time":
            self.delay.delay_us(MEASUREMENT_US)
        elif wait == "status":
            self.wait_ready()
        else:
            self.wait_drdy()
        return self.read_sample()

    def read_fresh(self, wait: str = "status") -> MagSample:
        """Continuous mode: wait for the next result ('status': RDY, 'drdy': the line), read it."""
        _choice("wait", wait, ("status", "drdy"))
        if wait == "status":
            self.wait_ready()
        else:
            self.wait_drdy()
        return self.read_sample()

    # -- self-test (§4) -------------------------------------------------------------------------
    def self_test(self, bias: str = "positive", gain: int = SELF_TEST_START_GAIN,
                  attempts_per_gain: int = 1) -> SelfTestResult:
        """The datasheet's self-test: 8 averages, 15 Hz, bias on, continuous mode.

        Each output must lie in the window scaled to the gain (negated for negative bias).
        On a failure the gain is lowered one step (larger range) and the next result is
        discarded (gain latency), up to 230 LSB/G. The previous configuration is restored.
        """
        ms = _choice("bias", bias, ("positive", "negative")) + 1
        _choice("gain", gain, GAINS_LSB_PER_GAUSS)
        if attempts_per_gain < 1:
            raise ConfigurationError(f"attempts_per_gain={attempts_per_gain!r} is not allowed: "
                                     "an integer >= 1")
        saved = (self.averaging, self.rate_hz, self.gain, self.mode, self.bias)
        self.write_register(REG_CRA, 3 << 5 | RATES_HZ.index(15.0) << 2 | ms)
        self.averaging, self.rate_hz, self.bias = 8, 15.0, bias
        self._write_gain(gain)
        self.set_mode("continuous")
        attempts = 0
        sign = 1 if bias == "positive" else -1
        try:
            while True:
                window = self_test_window(self.gain)
                for _ in range(attempts_per_gain):
                    counts = self.read_fresh().raw
                    attempts += 1
                    low, high = sorted((sign * window[0], sign * window[1]))
                    if all(low <= c <= high for c in counts):
                        return SelfTestResult(True, bias, self.gain, counts, (low, high),
                                              attempts)
                index = GAINS_LSB_PER_GAUSS.index(self.gain)
                if index == len(GAINS_LSB_PER_GAUSS) - 1:
                    return SelfTestResult(False, bias, self.gain, counts, (low, high), attempts)
                self.set_gain(GAINS_LSB_PER_GAUSS[index + 1])
        finally:
            averaging, rate_hz, saved_gain, mode, saved_bias = saved
            self.configure(averaging, rate_hz, saved_gain,
                           "idle" if mode == "single" else mode, saved_bias)

    # -- the paper's calibration (eq. 5-7) ------------------------------------------------------
    def calibrate_min_max(self, samples: int,
                          step: Callable[[int], None] | None = None,
                          calibrator: MinMaxCalibrator | None = None) -> MagCalibration:
        """Collect ``samples`` fresh readings (gauss) into a :class:`MinMaxCalibrator`.

        The part must be in continuous mode. ``step(i)`` runs before reading sample ``i``: a
        scenario moves the airframe there (or lets it tumble). Overflowed readings are skipped.
        """
        if not isinstance(samples, int) or samples < 1:
            raise ConfigurationError(f"samples={samples!r} is not allowed: an integer >= 1")
        if self.mode != "continuous":
            raise ConfigurationError(f"mode={self.mode!r} is not allowed for calibration: "
                                     "configure mode='continuous' first")
        acc = calibrator if calibrator is not None else MinMaxCalibrator()
        for i in range(samples):
            if step is not None:
                step(i)
            sample = self.read_fresh()
            if not any(sample.overflow):
                acc.add(sample.gauss)
        return acc.result()
