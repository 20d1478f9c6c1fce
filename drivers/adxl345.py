"""ADXL345 driver, written the way the STM32 firmware talks to the chip, over the HAL only.

Register facts are the datasheet's (datasheets/adxl345.md): DEVID 0xE5, data at 0x32-0x37
little-endian, FIFO_STATUS entries in D5:D0, 256 LSB/g in full resolution. Configuration is done
in standby and measurement is started last (section 6.1: configure, map, then enable), and the
driver caches what it wrote instead of reading configuration back, as Zephyr's driver does.

Two transports: IIC (``write`` for register writes, ``write_read`` with a repeated START for
reads) and SPI (command byte R/W bit 7, multi-byte bit 6, mode 3). Polling DATA_READY reads
INT_SOURCE, which also clears its latched event bits (section 6.1): firmware that uses tap or
activity interrupts must read ACT_TAP_STATUS and INT_SOURCE itself.

The paper's six-position accelerometer calibration (NOTES.md section 2, eq. 1-3) is here too:
:meth:`ADXL345Driver.calibrate_six_position` averages each face as something else positions the
board, and :func:`six_position_calibration` hands the six face averages to fusion's fit.
"""

from __future__ import annotations

import struct
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from itertools import pairwise

from fusion.calibration_inertial import PerAxisCalibration, fit_accel_six_position

from .hal import ONE_BYTE, Delay, I2CMaster, SPIDevice, is_nack, read_samples_singly

# -- the chip's registers (datasheet section 2.1) ----------------------------------------------
REG_DEVID = 0x00
REG_OFSX = 0x1E
REG_BW_RATE = 0x2C
REG_POWER_CTL = 0x2D
REG_INT_ENABLE = 0x2E
REG_INT_MAP = 0x2F
REG_INT_SOURCE = 0x30
REG_DATA_FORMAT = 0x31
REG_DATAX0 = 0x32
REG_FIFO_CTL = 0x38
REG_FIFO_STATUS = 0x39

DEVID_ADXL345 = 0xE5
ADDRESS_ALT_LOW = 0x53
ADDRESS_ALT_HIGH = 0x1D
POWER_MEASURE = 0x08
BW_LOW_POWER = 0x10
FORMAT_SELF_TEST = 0x80
FORMAT_SPI_3WIRE = 0x40
FORMAT_INT_INVERT = 0x20
FORMAT_FULL_RES = 0x08
FORMAT_JUSTIFY = 0x04
INT_DATA_READY = 0x80
FIFO_ENTRIES_MASK = 0x3F
FIFO_TRIGGERED = 0x80
SPI_READ = 0x80
SPI_MULTI_BYTE = 0x40

STANDARD_GRAVITY = 9.80665
NOMINAL_LSB_PER_G = 256.0  # full resolution, DS Table 1 typ
RANGES_G = (2, 4, 8, 16)
FIFO_MODES = ("bypass", "fifo", "stream", "trigger")
# BW_RATE codes: exact ODR 3200 / 2^(15 - code) Hz and the datasheet's rounded labels (4.1).
RATE_EXACT_HZ = tuple(3200.0 / (1 << (15 - code)) for code in range(16))
RATE_LABEL_HZ = (0.10, 0.20, 0.39, 0.78, 1.56, 3.13, 6.25, 12.5, 25.0, 50.0, 100.0, 200.0, 400.0,
                 800.0, 1600.0, 3200.0)
SELF_TEST_RATE_CODE = 0x0A  # 100 Hz, inside the valid 100-800 Hz span (section 4.5)
SELF_TEST_SETTLE_SAMPLES = 4  # "wait about 4 samples" after toggling SELF_TEST (4.5)
# Self-test limits, LSB in full resolution at VS = 2.5 V, and their supply factors (4.5).
SELF_TEST_LIMITS_LSB = ((50.0, 540.0), (-540.0, -50.0), (75.0, 875.0))
SELF_TEST_SUPPLY_FACTORS = ((2.0, 0.64, 0.80), (2.5, 1.00, 1.00), (3.3, 1.77, 1.47),
                            (3.6, 2.11, 1.69))
FIFO_READ_SPACING_US = 5  # between FIFO reads on fast SPI (section 5.3)

FACES = ("+x", "-x", "+y", "-y", "+z", "-z")

Raw = tuple[int, int, int]
Vector = tuple[float, float, float]
_UNPACK = struct.Struct("<hhh").unpack
_UNPACK_EACH = struct.Struct("<hhh").iter_unpack  # samples back to back


class ADXL345Error(Exception):
    """Anything the ADXL345 driver reports."""


class NoResponseError(ADXL345Error):
    """Nothing acknowledged the part's address."""


class WrongChipError(ADXL345Error):
    """The part answered, but its DEVID is not the ADXL345's."""


class DataTimeoutError(ADXL345Error):
    """No new sample arrived while polling."""


class DriverConfigError(ADXL345Error, ValueError):
    """A driver argument is not allowed: ``<argument>=<value!r> is not allowed: <allowed>``."""

    def __init__(self, argument: str, value: object, allowed: str) -> None:
        self.argument = argument
        self.value = value
        super().__init__(f"{argument}={value!r} is not allowed: {allowed}")


def _choice(argument: str, value: object, allowed: Sequence) -> None:
    if value not in allowed or isinstance(value, bool) != isinstance(allowed[0], bool):
        raise DriverConfigError(argument, value, "one of " + ", ".join(repr(a) for a in allowed))


# -- transports ---------------------------------------------------------------------------------
class _I2CRegisters:
    """Register access over IIC: pointer byte, then data or a repeated-START read."""

    def __init__(self, i2c: I2CMaster, address: int) -> None:
        self.i2c = i2c
        self.address = address
        self.spacing_us = 0

    def read(self, reg: int, length: int) -> bytes:
        return self.i2c.write_read(self.address, ONE_BYTE[reg], length)

    def read_samples_singly(self, reg: int, samples: int) -> bytes:
        """``samples`` times the six registers from ``reg`` on, each in a one-register read,
        in address order (one run of the master's: the per-register read of every sample)."""
        return read_samples_singly(self.i2c, self.address, reg, samples)

    def write(self, reg: int, data: bytes) -> None:
        self.i2c.write(self.address, bytes((reg,)) + data)

    def where(self) -> str:
        return f"IIC address 0x{self.address:02X}"


class _SPIRegisters:
    """Register access over SPI: command byte R/W (bit 7), MB (bit 6), address (bits 5..0)."""

    def __init__(self, spi: SPIDevice) -> None:
        self.spi = spi
        self.spacing_us = FIFO_READ_SPACING_US

    def read(self, reg: int, length: int) -> bytes:
        cmd = SPI_READ | (SPI_MULTI_BYTE if length > 1 else 0) | reg
        return bytes(self.spi.transfer(bytes((cmd,)) + bytes(length))[1:])

    def read_samples_singly(self, reg: int, samples: int) -> bytes:
        """``samples`` times the six registers from ``reg`` on, each in a one-register frame,
        in address order."""
        return b"".join([self.read(r, 1) for _ in range(samples) for r in range(reg, reg + 6)])

    def write(self, reg: int, data: bytes) -> None:
        cmd = (SPI_MULTI_BYTE if len(data) > 1 else 0) | reg
        self.spi.transfer(bytes((cmd,)) + data)

    def where(self) -> str:
        return "SPI"


# -- results ------------------------------------------------------------------------------------
@dataclass(frozen=True)
class OutputConfig:
    """What the driver last wrote to DATA_FORMAT and BW_RATE."""

    range_g: int = 2
    full_resolution: bool = False
    rate_code: int = 0x0A
    low_power: bool = False
    justify_left: bool = False

    @property
    def bits(self) -> int:
        """Significant bits of the output word (section 3.1)."""
        return 10 + RANGES_G.index(self.range_g) if self.full_resolution else 10

    @property
    def lsb_per_g(self) -> float:
        """Nominal LSB/g: 256 in full resolution, 256 / (range / 2) in 10-bit modes."""
        return NOMINAL_LSB_PER_G if self.full_resolution else NOMINAL_LSB_PER_G * 2 / self.range_g

    @property
    def rate_hz(self) -> float:
        return RATE_EXACT_HZ[self.rate_code]


@dataclass(frozen=True)
class SelfTestResult:
    """Self-test outcome: output change (LSB, full resolution) against the datasheet limits.

    Passing needs at least the minimum magnitude on every axis; exceeding the maximum is not a
    failure by itself (section 4.5), so ``within_window`` says that separately.
    """

    delta_lsb: Vector
    limits_lsb: tuple[tuple[float, float], ...]
    passed: bool
    within_window: bool


def six_position_calibration(averages: Mapping[str, Sequence[float]],
                             lsb_per_g: float = NOMINAL_LSB_PER_G) -> PerAxisCalibration:
    """Bias and scale from the average raw reading on each face (NOTES.md section 2, eq. 1-2).

    ``averages[face]`` is the mean (x, y, z) with that axis pointing up ("+x") or down ("-x");
    the fit is fusion's (``k = 2 * lsb_per_g / (a_+1g - a_-1g)``, the paper's 512 / ... at
    256 LSB/g), and its ``apply`` (eq. 3) gives readings at exactly ``lsb_per_g``.
    """
    missing = [face for face in FACES if face not in averages]
    if missing:
        raise DriverConfigError("averages", sorted(averages), f"all six faces {FACES}; "
                                f"missing {missing}")
    return fit_accel_six_position(*(averages[face] for face in FACES), one_g=lsb_per_g)


def self_test_limits_lsb(supply_v: float = 2.5) -> tuple[tuple[float, float], ...]:
    """Full-resolution self-test limits at supply ``supply_v`` (section 4.5)."""
    if not 2.0 <= supply_v <= 3.6:
        raise DriverConfigError("supply_v", supply_v, "a supply from 2.0 to 3.6 V")
    table = SELF_TEST_SUPPLY_FACTORS
    fxy = fz = 1.0
    for (v0, a0, b0), (v1, a1, b1) in pairwise(table):
        if v0 <= supply_v <= v1:
            f = (supply_v - v0) / (v1 - v0)
            fxy, fz = a0 + f * (a1 - a0), b0 + f * (b1 - b0)
            break
    factors = (fxy, fxy, fz)
    return tuple((lo * f, hi * f) for (lo, hi), f in zip(SELF_TEST_LIMITS_LSB, factors,
                                                         strict=True))


# -- the driver ---------------------------------------------------------------------------------
class ADXL345Driver:
    """Firmware-style ADXL345 driver over an IIC master (or SPI, see :meth:`over_spi`)."""

    def __init__(self, i2c: I2CMaster, address: int = ADDRESS_ALT_LOW,
                 delay: Delay | None = None, max_polls: int = 100_000) -> None:
        _choice("address", address, (ADDRESS_ALT_LOW, ADDRESS_ALT_HIGH))
        self._regs: _I2CRegisters | _SPIRegisters = _I2CRegisters(i2c, address)
        self._init(delay, max_polls, three_wire=False)

    @classmethod
    def over_spi(cls, spi: SPIDevice, delay: Delay | None = None, three_wire: bool = False,
                 max_polls: int = 100_000) -> ADXL345Driver:
        """The same driver on an SPI chip select (mode 3); ``three_wire`` for SDIO wiring."""
        driver = cls.__new__(cls)
        driver._regs = _SPIRegisters(spi)
        driver._init(delay, max_polls, three_wire)
        return driver

    def _init(self, delay: Delay | None, max_polls: int, three_wire: bool) -> None:
        self.delay = delay
        self.max_polls = max_polls
        self.three_wire = bool(three_wire)
        self.int_active_low = False
        self.output = OutputConfig()
        self.fifo_mode = "bypass"
        self.watermark = 0

    # -- registers ------------------------------------------------------------------------------
    def read_register(self, reg: int) -> int:
        return self._regs.read(reg, 1)[0]

    def read_registers(self, reg: int, length: int) -> bytes:
        return self._regs.read(reg, length)

    def write_register(self, reg: int, value: int) -> None:
        self._regs.write(reg, bytes((value & 0xFF,)))

    def _data_format_value(self, self_test: bool = False) -> int:
        out = self.output
        return ((FORMAT_SELF_TEST if self_test else 0)
                | (FORMAT_SPI_3WIRE if self.three_wire else 0)
                | (FORMAT_INT_INVERT if self.int_active_low else 0)
                | (FORMAT_FULL_RES if out.full_resolution else 0)
                | (FORMAT_JUSTIFY if out.justify_left else 0)
                | RANGES_G.index(out.range_g))

    # -- bring-up -------------------------------------------------------------------------------
    def probe(self) -> int:
        """Check that an ADXL345 answers: DEVID must read 0xE5 (section 1.1)."""
        try:
            if self.three_wire:  # reads come back on SDIO only once the part is told so
                self.write_register(REG_DATA_FORMAT, self._data_format_value())
            devid = self.read_register(REG_DEVID)
        except OSError as error:
            if is_nack(error):
                raise NoResponseError(f"no ADXL345 at {self._regs.where()}: "
                                      "the address was not acknowledged") from error
            raise
        if devid != DEVID_ADXL345:
            raise WrongChipError(f"the part at {self._regs.where()} reads DEVID 0x{devid:02X}, "
                                 f"an ADXL345 reads 0x{DEVID_ADXL345:02X}")
        return devid

    def configure(self, *, range_g: int = 16, full_resolution: bool = True,
                  rate_hz: float = 100.0, low_power: bool = False, justify_left: bool = False,
                  fifo_mode: str = "bypass", watermark: int = 0, measure: bool = True) -> None:
        """Set range, resolution, rate and FIFO mode in standby, then start measuring."""
        _choice("range_g", range_g, RANGES_G)
        _choice("full_resolution", full_resolution, (False, True))
        _choice("low_power", low_power, (False, True))
        _choice("justify_left", justify_left, (False, True))
        _choice("measure", measure, (False, True))
        code = rate_code(rate_hz)
        self._check_fifo(fifo_mode, watermark)
        self.output = OutputConfig(range_g, full_resolution, code, low_power, justify_left)
        self.standby()
        self.write_register(REG_DATA_FORMAT, self._data_format_value())
        self.write_register(REG_BW_RATE, (BW_LOW_POWER if low_power else 0) | code)
        self._write_fifo(fifo_mode, watermark, trigger_int2=False)
        if measure:
            self.measure()

    def standby(self) -> None:
        self.write_register(REG_POWER_CTL, 0)

    def measure(self) -> None:
        self.write_register(REG_POWER_CTL, POWER_MEASURE)

    @staticmethod
    def _check_fifo(mode: str, watermark: int) -> None:
        _choice("fifo_mode", mode, FIFO_MODES)
        if not isinstance(watermark, int) or isinstance(watermark, bool) \
                or not 0 <= watermark <= 31:
            raise DriverConfigError("watermark", watermark, "an integer from 0 to 31 samples")

    def _write_fifo(self, mode: str, watermark: int, trigger_int2: bool) -> None:
        value = FIFO_MODES.index(mode) << 6 | (0x20 if trigger_int2 else 0) | watermark
        self.write_register(REG_FIFO_CTL, value)
        self.fifo_mode = mode
        self.watermark = watermark

    def set_fifo(self, mode: str, watermark: int = 0, trigger_int2: bool = False) -> None:
        """FIFO mode and samples field (watermark, or samples kept before a trigger)."""
        self._check_fifo(mode, watermark)
        _choice("trigger_int2", trigger_int2, (False, True))
        self._write_fifo(mode, watermark, trigger_int2)

    def set_interrupts(self, enable: int, int2: int = 0, active_low: bool = False) -> None:
        """Route sources (INT_MAP: 1 = INT2), set polarity, then enable them (section 6.1)."""
        for argument, value in (("enable", enable), ("int2", int2)):
            if not isinstance(value, int) or not 0 <= value <= 0xFF:
                raise DriverConfigError(argument, value, "an 8-bit INT_ENABLE/INT_MAP mask")
        _choice("active_low", active_low, (False, True))
        self.write_register(REG_INT_ENABLE, 0)
        self.int_active_low = active_low
        self.write_register(REG_DATA_FORMAT, self._data_format_value())
        self.write_register(REG_INT_MAP, int2)
        self.write_register(REG_INT_ENABLE, enable)

    def write_offsets(self, x: int, y: int, z: int) -> None:
        """OFSX/OFSY/OFSZ, signed, 15.6 mg/LSB (section 3.5)."""
        for argument, value in (("x", x), ("y", y), ("z", z)):
            if not isinstance(value, int) or not -128 <= value <= 127:
                raise DriverConfigError(argument, value, "an integer from -128 to 127")
        self._regs.write(REG_OFSX, bytes((x & 0xFF, y & 0xFF, z & 0xFF)))

    # -- data -----------------------------------------------------------------------------------
    def _decode(self, data: bytes) -> Raw:
        x, y, z = _UNPACK(data)
        if self.output.justify_left:
            shift = 16 - self.output.bits
            return x >> shift, y >> shift, z >> shift
        return x, y, z

    def _decode_samples(self, data: bytes) -> list[Raw]:
        """Six bytes a sample, back to back, each decoded as :meth:`_decode` does."""
        if self.output.justify_left:
            return [self._decode(data[i:i + 6]) for i in range(0, len(data), 6)]
        return list(_UNPACK_EACH(data))

    def read_raw(self, per_register: bool = False) -> Raw:
        """One sample (x, y, z) in LSB, from one six-byte read (coherent, pops one entry).

        ``per_register`` reads the six data registers in six transactions instead, as the
        GY-80 demo firmware does (not coherent: section 5.3 asks for a multi-byte read).
        """
        if per_register:  # six transactions in address order
            return self._decode(self._regs.read_samples_singly(REG_DATAX0, 1))
        return self._decode(self._regs.read(REG_DATAX0, 6))

    def read_raw_samples(self, count: int, per_register: bool = False) -> list[Raw]:
        """``count`` samples read one after another, as ``count`` calls of :meth:`read_raw`;
        ``per_register``, their 6 * ``count`` transactions go to the master as one run."""
        if not per_register:
            return [self._decode(self._regs.read(REG_DATAX0, 6)) for _ in range(count)]
        return self._decode_samples(self._regs.read_samples_singly(REG_DATAX0, count))

    def read_g(self) -> Vector:
        f = 1.0 / self.output.lsb_per_g
        x, y, z = self.read_raw()
        return x * f, y * f, z * f

    def read_si(self) -> Vector:
        """One sample in m/s^2 (nominal scale of the configured format)."""
        f = STANDARD_GRAVITY / self.output.lsb_per_g
        x, y, z = self.read_raw()
        return x * f, y * f, z * f

    def data_ready(self) -> bool:
        """DATA_READY from INT_SOURCE (reading it clears the latched event bits)."""
        return bool(self.read_register(REG_INT_SOURCE) & INT_DATA_READY)

    def _poll(self, done: Callable[[], bool], what: str) -> None:
        period_us = 1e6 / self.output.rate_hz
        for _ in range(self.max_polls):
            if done():
                return
            if self.delay is not None:
                self.delay.delay_us(period_us / 8)
        raise DataTimeoutError(f"{what} after {self.max_polls} polls: is the part measuring?")

    def read_fresh_raw(self) -> Raw:
        """Wait for DATA_READY, then read that sample."""
        self._poll(self.data_ready, "no new sample")
        return self.read_raw()

    def fifo_status(self) -> tuple[bool, int]:
        """(trigger occurred, entries) from FIFO_STATUS (entries mask 0x3F, section 2.3)."""
        status = self.read_register(REG_FIFO_STATUS)
        return bool(status & FIFO_TRIGGERED), status & FIFO_ENTRIES_MASK

    def drain_fifo(self, limit: int = 33) -> list[Raw]:
        """Read every entry FIFO_STATUS counts (at most ``limit``), one six-byte read each."""
        _, entries = self.fifo_status()
        samples = []
        for i in range(min(entries, limit)):
            if i and self._regs.spacing_us and self.delay is not None:
                self.delay.delay_us(self._regs.spacing_us)
            samples.append(self.read_raw())
        return samples

    def average_raw(self, samples: int) -> Vector:
        """Mean of ``samples`` new samples (older buffered data is discarded first)."""
        if not isinstance(samples, int) or samples < 1:
            raise DriverConfigError("samples", samples, "an integer >= 1")
        sums = [0.0, 0.0, 0.0]
        got = 0
        if self.fifo_mode == "bypass":
            self.read_raw()  # clears DATA_READY of a sample taken before now
            while got < samples:
                x, y, z = self.read_fresh_raw()
                sums[0] += x
                sums[1] += y
                sums[2] += z
                got += 1
        else:
            _, entries = self.fifo_status()
            for _ in range(entries + 1):  # a full FIFO holds one more in its output stage (5.3)
                self.read_raw()
            while got < samples:
                self._poll(lambda: self.fifo_status()[1] > 0, "the FIFO stays empty")
                for x, y, z in self.drain_fifo(limit=samples - got):
                    sums[0] += x
                    sums[1] += y
                    sums[2] += z
                    got += 1
        return sums[0] / got, sums[1] / got, sums[2] / got

    # -- self-test (section 4.5) ----------------------------------------------------------------
    def self_test(self, samples: int = 16, supply_v: float = 2.5) -> SelfTestResult:
        """Datasheet self-test in full resolution, +-16 g, 100 Hz; the configuration returns."""
        limits = self_test_limits_lsb(supply_v)
        saved = (self.output, self.fifo_mode, self.watermark)
        self.output = OutputConfig(16, True, SELF_TEST_RATE_CODE, False, False)
        self.standby()
        self.write_register(REG_DATA_FORMAT, self._data_format_value())
        self.write_register(REG_BW_RATE, SELF_TEST_RATE_CODE)
        self._write_fifo("bypass", 0, trigger_int2=False)
        self.measure()
        for _ in range(SELF_TEST_SETTLE_SAMPLES):
            self.read_fresh_raw()
        off = self.average_raw(samples)
        self.write_register(REG_DATA_FORMAT, self._data_format_value(self_test=True))
        for _ in range(SELF_TEST_SETTLE_SAMPLES):
            self.read_fresh_raw()
        on = self.average_raw(samples)
        self.write_register(REG_DATA_FORMAT, self._data_format_value())
        for _ in range(SELF_TEST_SETTLE_SAMPLES):
            self.read_fresh_raw()
        output, fifo_mode, watermark = saved
        self.configure(range_g=output.range_g, full_resolution=output.full_resolution,
                       rate_hz=output.rate_hz, low_power=output.low_power,
                       justify_left=output.justify_left, fifo_mode=fifo_mode,
                       watermark=watermark)
        delta = (on[0] - off[0], on[1] - off[1], on[2] - off[2])
        (xl, xh), (yl, yh), (zl, zh) = limits
        passed = delta[0] >= xl and delta[1] <= yh and delta[2] >= zl
        within = passed and delta[0] <= xh and delta[1] >= yl and delta[2] <= zh
        return SelfTestResult(delta, limits, passed, within)

    # -- six-position calibration (NOTES.md section 2) ------------------------------------------
    def calibrate_six_position(self, position: Callable[[str], object] | Iterable[str],
                               samples: int = 32) -> PerAxisCalibration:
        """Average each of the six faces and return eq. 1-2's bias and scale per axis.

        ``position`` puts the board on a face: either a callable given each face of
        :data:`FACES` in turn (it returns once the board rests there), or an iterable (e.g. a
        generator) that positions the board and yields the face it set, once per face.
        """
        averages: dict[str, Vector] = {}
        for face in _faces(position):
            averages[face] = self.average_raw(samples)
        return six_position_calibration(averages, self.output.lsb_per_g)


def _faces(position: Callable[[str], object] | Iterable[str]) -> Iterator[str]:
    if callable(position):
        for face in FACES:
            position(face)
            yield face
        return
    for face in position:
        _choice("face", face, FACES)
        yield face


def rate_code(rate_hz: float) -> int:
    """BW_RATE code of an output data rate, given exactly or as the datasheet's label (4.1)."""
    if isinstance(rate_hz, int | float) and not isinstance(rate_hz, bool):
        for code, (exact, label) in enumerate(zip(RATE_EXACT_HZ, RATE_LABEL_HZ, strict=True)):
            if rate_hz in (exact, label):
                return code
    shown = ", ".join(f"{r:g}" for r in RATE_LABEL_HZ)
    raise DriverConfigError("rate_hz", rate_hz, f"one of {shown} Hz (or the exact "
                            "3200 / 2^n values)")
