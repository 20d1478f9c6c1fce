"""L3G4200D gyroscope driver, written the way STM32 firmware talks to the chip, over the HAL.

Register facts come from datasheets/l3g4200d.md; the driver never looks at the emulator. On IIC a
multi-byte access sets sub-address bit 7 (auto-increment, section 2.1); on SPI the command byte is
R/W bit 7, MS bit 6 and a 6-bit address (section 2.2). Start-up follows AN3393's order with
CTRL_REG1, the power-on write, last (section 8). The paper's gyro calibration is the static bias
of eq. 4 (NOTES.md section 2): average at rest, then ``w_true = w_meas - w_bias``.

:class:`L3GD20Driver` is the same driver for the look-alike L3GD20 (WHO_AM_I 0xD4, other ODRs,
section 10); it refuses an L3G4200D, as the L3G4200D driver refuses an L3GD20.
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass
from typing import ClassVar

from .hal import (
    ONE_BYTE,
    Clock,
    Delay,
    GPIOLine,
    I2CMaster,
    SPIDevice,
    is_nack,
    read_samples_singly,
)

WHO_AM_I = 0x0F
CTRL_REG1, CTRL_REG2, CTRL_REG3, CTRL_REG4, CTRL_REG5 = 0x20, 0x21, 0x22, 0x23, 0x24
OUT_TEMP, STATUS_REG, OUT_X_L = 0x26, 0x27, 0x28
FIFO_CTRL_REG, FIFO_SRC_REG = 0x2E, 0x2F
ZYXDA = 0x08
I2C_AUTO_INCREMENT = 0x80
SPI_READ, SPI_MULTI = 0x80, 0x40
_UNPACK_LITTLE = struct.Struct("<hhh").unpack
_UNPACK_BIG = struct.Struct(">hhh").unpack
_UNPACK_EACH_LITTLE = struct.Struct("<hhh").iter_unpack  # samples back to back
_UNPACK_EACH_BIG = struct.Struct(">hhh").iter_unpack

FULL_SCALE_CODES = {250: 0b00, 500: 0b01, 2000: 0b10}
SENSITIVITY_DPS = {250: 8.75e-3, 500: 17.5e-3, 2000: 70e-3}  # section 5.4
SELF_TEST_TYP_DPS = {250: 130.0, 500: 200.0, 2000: 530.0}  # section 5.4
FIFO_MODES = {"bypass": 0, "fifo": 1, "stream": 2, "stream-to-fifo": 3, "bypass-to-stream": 4}
DEG_TO_RAD = math.pi / 180.0
LPF1_SETTLE_S = 0.08

Triple = tuple[float, float, float]
RawTriple = tuple[int, int, int]


class L3G4200DError(Exception):
    """Base of this driver's errors."""


class ChipNotFoundError(L3G4200DError, OSError):
    """Nothing acknowledges the address."""


class WrongChipError(L3G4200DError):
    """WHO_AM_I does not identify the expected part."""

    def __init__(self, part: str, expected: int, found: int, where: str) -> None:
        self.expected = expected
        self.found = found
        known = KNOWN_IDS.get(found)
        hint = f" ({known})" if known else ""
        super().__init__(f"no {part} at {where}: WHO_AM_I reads 0x{found:02X}{hint}, "
                         f"expected 0x{expected:02X}")


class DataTimeoutError(L3G4200DError):
    """No new sample arrived in time (is the chip powered up, CTRL_REG1.PD = 1?)."""


KNOWN_IDS = {0xD3: "an L3G4200D, I3G4250D or A3G4250D", 0xD4: "an L3GD20",
             0xD7: "an L3GD20H"}


@dataclass(frozen=True)
class FifoLevel:
    """FIFO_SRC_REG decoded (section 3.11): unread entries and the three flags."""

    count: int
    watermark: bool
    overrun: bool
    empty: bool


@dataclass(frozen=True)
class SelfTestResult:
    """Output change of self-test 0 (+) and 1 (-) per axis, dps, and the verdict."""

    positive_dps: Triple
    negative_dps: Triple
    expected_dps: float
    limits_dps: tuple[float, float]
    passed: bool


@dataclass(frozen=True)
class GyroBias:
    """The static bias of eq. 4, per axis, in LSB and rad/s, from ``samples`` readings."""

    raw: Triple
    rad_s: Triple
    samples: int
    full_scale_dps: int


class _I2CRegisters:
    """Register access over IIC: sub-address bit 7 set for multi-byte transfers."""

    def __init__(self, i2c: I2CMaster, address: int) -> None:
        self.i2c = i2c
        self.address = address

    def read(self, reg: int, length: int) -> bytes:
        sub = reg | I2C_AUTO_INCREMENT if length > 1 else reg
        return self.i2c.write_read(self.address, ONE_BYTE[sub], length)

    def read_samples_singly(self, reg: int, samples: int) -> bytes:
        """``samples`` times the six registers from ``reg`` on, each in a one-register read
        (no auto-increment bit), in address order (one run of the master's: the per-register
        read of every sample)."""
        return read_samples_singly(self.i2c, self.address, reg, samples)

    def write(self, reg: int, data: bytes) -> None:
        sub = reg | I2C_AUTO_INCREMENT if len(data) > 1 else reg
        self.i2c.write(self.address, bytes((sub,)) + data)

    def where(self) -> str:
        return f"IIC address 0x{self.address:02X}"


class _SPIRegisters:
    """Register access over SPI: R/W bit 7, MS bit 6 for multi-byte transfers."""

    def __init__(self, spi: SPIDevice) -> None:
        self.spi = spi

    def read(self, reg: int, length: int) -> bytes:
        cmd = SPI_READ | (SPI_MULTI if length > 1 else 0) | reg
        return bytes(self.spi.transfer(bytes((cmd,)) + bytes(length))[1:])

    def read_samples_singly(self, reg: int, samples: int) -> bytes:
        """``samples`` times the six registers from ``reg`` on, each in a one-register frame,
        in address order."""
        return b"".join([self.read(r, 1) for _ in range(samples) for r in range(reg, reg + 6)])

    def write(self, reg: int, data: bytes) -> None:
        cmd = (SPI_MULTI if len(data) > 1 else 0) | reg
        self.spi.transfer(bytes((cmd,)) + data)

    def where(self) -> str:
        return "SPI"


class L3G4200DDriver:
    """Driver of one gyroscope on IIC (``i2c``, ``address``) or SPI (``spi``)."""

    PART: ClassVar[str] = "L3G4200D"
    EXPECTED_ID: ClassVar[int] = 0xD3
    DEFAULT_ADDRESS: ClassVar[int] = 0x69
    ODR_HZ: ClassVar[tuple[float, ...]] = (100, 200, 400, 800)
    # LPF2 cut-off per [DR][BW] (section 5.1)
    BANDWIDTH_HZ: ClassVar[tuple[tuple[float, ...], ...]] = (
        (12.5, 25.0, 25.0, 25.0), (12.5, 25.0, 50.0, 70.0),
        (20.0, 25.0, 50.0, 110.0), (30.0, 35.0, 50.0, 110.0))
    SELF_TEST_LIMITS: ClassVar[tuple[float, float]] = (0.5, 1.5)  # x typical, firmware's choice

    def __init__(self, i2c: I2CMaster | None = None, address: int | None = None, *,
                 spi: SPIDevice | None = None, delay: Delay | None = None,
                 clock: Clock | None = None, drdy: GPIOLine | None = None) -> None:
        if (i2c is None) == (spi is None):
            raise ValueError("give exactly one bus: i2c=... (with address) or spi=...")
        if spi is not None:
            self._regs: _I2CRegisters | _SPIRegisters = _SPIRegisters(spi)
        else:
            self._regs = _I2CRegisters(i2c, self.DEFAULT_ADDRESS if address is None else address)
        self.delay = delay
        self.clock = clock
        self.drdy = drdy
        self.full_scale_dps = 250
        self.odr_hz: float = self.ODR_HZ[0]
        self.bias: GyroBias | None = None
        self._ctrl4 = 0x00

    # -- registers --------------------------------------------------------------------------------
    def read_register(self, reg: int) -> int:
        return self._regs.read(reg, 1)[0]

    def write_register(self, reg: int, value: int) -> None:
        self._regs.write(reg, bytes((value & 0xFF,)))

    # -- identity ---------------------------------------------------------------------------------
    def probe(self) -> int:
        """Read WHO_AM_I; raise unless it is this part's ID. Returns the ID."""
        try:
            found = self.read_register(WHO_AM_I)
        except OSError as err:
            if is_nack(err):
                raise ChipNotFoundError(err.errno, f"no {self.PART} answers at "
                                        f"{self._regs.where()}") from err
            raise
        if found != self.EXPECTED_ID:
            raise WrongChipError(self.PART, self.EXPECTED_ID, found, self._regs.where())
        return found

    # -- configuration ----------------------------------------------------------------------------
    def configure(self, odr_hz: float = 100, full_scale_dps: int = 250, *,
                  bandwidth_hz: float | None = None, high_pass_code: int | None = None,
                  bdu: bool = True, big_endian: bool = False, drdy_on_int2: bool = False,
                  fifo: str = "bypass", watermark: int = 0, discard: int | None = None) -> None:
        """Probe, program rate, LPF2 bandwidth, scale and BDU, power on, then the FIFO.

        ``bandwidth_hz`` None leaves LPF2 out of the output path (Out_Sel = 00, section 5.10);
        a cut-off from the ODR's row of section 5.1 selects it (Out_Sel = 10).
        ``high_pass_code`` (HPCF 0-9) inserts the HPF in normal mode ahead of the output.
        The first samples after turn-on are unsettled (section 5.2, 9 item 16): ``discard`` of
        them are read and dropped before the FIFO mode is enabled; by default those of
        :meth:`settle_samples`.
        """
        self.probe()
        if odr_hz not in self.ODR_HZ:
            raise ValueError(f"odr_hz={odr_hz!r} is not allowed: one of {self.ODR_HZ}")
        if full_scale_dps not in FULL_SCALE_CODES:
            raise ValueError(f"full_scale_dps={full_scale_dps!r} is not allowed: one of "
                             f"{tuple(FULL_SCALE_CODES)}")
        if high_pass_code is not None and high_pass_code not in range(10):
            raise ValueError(f"high_pass_code={high_pass_code!r} is not allowed: 0 to 9")
        dr = self.ODR_HZ.index(odr_hz)
        row = self.BANDWIDTH_HZ[dr]
        if bandwidth_hz is None:
            bw = 0
        elif bandwidth_hz in row:
            bw = row.index(bandwidth_hz)
        else:
            raise ValueError(f"bandwidth_hz={bandwidth_hz!r} is not allowed at {odr_hz} Hz: "
                             f"None or one of {sorted(set(row))}")
        if fifo not in FIFO_MODES:
            raise ValueError(f"fifo={fifo!r} is not allowed: one of {tuple(FIFO_MODES)}")
        if watermark not in range(32):
            raise ValueError(f"watermark={watermark!r} is not allowed: 0 to 31")
        if discard is None:
            discard = self.settle_samples(odr_hz, bandwidth_hz)
        elif not isinstance(discard, int) or discard < 0:
            raise ValueError(f"discard={discard!r} is not allowed: None or an integer >= 0")
        ctrl2 = 0x00 if high_pass_code is None else (0b10 << 4) | high_pass_code
        ctrl3 = 0x08 if drdy_on_int2 else 0x00
        ctrl4 = (0x80 if bdu else 0) | (0x40 if big_endian else 0) \
            | FULL_SCALE_CODES[full_scale_dps] << 4
        out_sel = 0b10 if bandwidth_hz is not None else 0b01 if high_pass_code is not None else 0
        ctrl5 = (0x10 if high_pass_code is not None else 0) | out_sel
        self.write_register(CTRL_REG2, ctrl2)
        self.write_register(CTRL_REG3, ctrl3)
        self.write_register(CTRL_REG4, ctrl4)
        self.write_register(CTRL_REG5, ctrl5)
        self.write_register(FIFO_CTRL_REG, 0x00)  # bypass: empties the FIFO
        self.write_register(CTRL_REG1, dr << 6 | bw << 4 | 0x0F)
        self.full_scale_dps = full_scale_dps
        self.odr_hz = odr_hz
        self._ctrl4 = ctrl4
        self.bias = None
        self._discard(discard)
        if fifo != "bypass":
            self.set_fifo(fifo, watermark)

    @staticmethod
    def settle_samples(odr_hz: float, bandwidth_hz: float | None = None) -> int:
        """Samples to drop after turn-on: LPF1 (cut-off undocumented, about 32 Hz at the lowest
        ODR) gets 80 ms, about 15 time constants; LPF2, when selected, 11 time constants more
        (e^-11: half an LSB of a full-scale step)."""
        seconds = LPF1_SETTLE_S + (11.0 / (2 * math.pi * bandwidth_hz) if bandwidth_hz else 0.0)
        return math.ceil(odr_hz * seconds)

    def power_down(self) -> None:
        self.write_register(CTRL_REG1, self.read_register(CTRL_REG1) & ~0x08)

    def set_fifo(self, mode: str, watermark: int = 0) -> None:
        """Select a FIFO mode (through bypass, which empties it) and the watermark level."""
        if mode not in FIFO_MODES:
            raise ValueError(f"mode={mode!r} is not allowed: one of {tuple(FIFO_MODES)}")
        if watermark not in range(32):
            raise ValueError(f"watermark={watermark!r} is not allowed: 0 to 31")
        ctrl5 = self.read_register(CTRL_REG5)
        self.write_register(FIFO_CTRL_REG, 0x00)
        if mode == "bypass":
            self.write_register(CTRL_REG5, ctrl5 & ~0x40)
            return
        self.write_register(CTRL_REG5, ctrl5 | 0x40)
        self.write_register(FIFO_CTRL_REG, FIFO_MODES[mode] << 5 | watermark)

    # -- data -------------------------------------------------------------------------------------
    def data_ready(self) -> bool:
        """STATUS_REG.ZYXDA: a new X, Y, Z set is available (section 3.8)."""
        if self.drdy is not None:
            return bool(self.drdy.value)
        return bool(self.read_register(STATUS_REG) & ZYXDA)

    def wait_data_ready(self, timeout_ms: float = 500.0, poll_us: float = 100.0) -> None:
        """Poll until a new sample is there; raise :class:`DataTimeoutError` after the timeout."""
        start = self.clock.monotonic_ns() if self.clock is not None else 0
        waited_us = 0.0
        polls = 0
        while not self.data_ready():
            polls += 1
            if self.clock is not None:
                elapsed_ms = (self.clock.monotonic_ns() - start) / 1e6
            elif self.delay is not None:
                elapsed_ms = waited_us / 1e3
            else:
                elapsed_ms = polls * 0.1  # each status read takes at least 0.1 ms of bus time
            if elapsed_ms > timeout_ms:
                raise DataTimeoutError(f"{self.PART}: no new sample within {timeout_ms} ms")
            if self.delay is not None:
                self.delay.delay_us(poll_us)
                waited_us += poll_us

    def _decode(self, data: bytes) -> RawTriple:
        """Three signed 16-bit words, big-endian when CTRL_REG4's BLE bit is set (section
        3.4)."""
        return (_UNPACK_BIG if self._ctrl4 & 0x40 else _UNPACK_LITTLE)(data)

    def _decode_samples(self, data: bytes) -> list[RawTriple]:
        """Six bytes a sample, back to back, each decoded as :meth:`_decode` does."""
        return list((_UNPACK_EACH_BIG if self._ctrl4 & 0x40 else _UNPACK_EACH_LITTLE)(data))

    def read_raw(self, per_register: bool = False) -> RawTriple:
        """One X, Y, Z sample in LSB: one 6-byte read from OUT_X_L with auto-increment.

        ``per_register`` reads OUT_X_L..OUT_Z_H in six single-byte transactions (without the
        auto-increment bit), as the GY-80 demo firmware does; BDU keeps them coherent.
        """
        if per_register:  # six transactions in address order
            return self._decode(self._regs.read_samples_singly(OUT_X_L, 1))
        return self._decode(self._regs.read(OUT_X_L, 6))

    def read_raw_samples(self, count: int, per_register: bool = False) -> list[RawTriple]:
        """``count`` samples read one after another, as ``count`` calls of :meth:`read_raw`;
        ``per_register``, their 6 * ``count`` transactions go to the master as one run."""
        if not per_register:
            return [self._decode(self._regs.read(OUT_X_L, 6)) for _ in range(count)]
        return self._decode_samples(self._regs.read_samples_singly(OUT_X_L, count))

    def read_dps(self, corrected: bool = True) -> Triple:
        """One sample in deg/s; with ``corrected`` and a calibration, bias removed (eq. 4)."""
        s = SENSITIVITY_DPS[self.full_scale_dps]
        x, y, z = self.read_raw()
        if corrected and self.bias is not None:
            b = self.bias.raw
            return ((x - b[0]) * s, (y - b[1]) * s, (z - b[2]) * s)
        return (x * s, y * s, z * s)

    def read_si(self, corrected: bool = True) -> Triple:
        """One sample in rad/s (bias removed when calibrated and ``corrected``)."""
        x, y, z = self.read_dps(corrected)
        return (x * DEG_TO_RAD, y * DEG_TO_RAD, z * DEG_TO_RAD)

    def read_temperature_raw(self) -> int:
        """OUT_TEMP as int8: -1 LSB/degC with an uncalibrated offset (section 3.7)."""
        value = self.read_register(OUT_TEMP)
        return value - 256 if value & 0x80 else value

    # -- FIFO -------------------------------------------------------------------------------------
    def fifo_level(self) -> FifoLevel:
        src = self.read_register(FIFO_SRC_REG)
        overrun = bool(src & 0x40)
        return FifoLevel((src & 0x1F) + (1 if overrun else 0), bool(src & 0x80), overrun,
                         bool(src & 0x20))

    def drain_fifo(self, burst: bool = False) -> list[RawTriple]:
        """Read every stored entry, oldest first (count = FSS + OVRN, section 6.3).

        ``burst`` reads them in one transfer (the pointer rolls from 0x2D back to 0x28 in FIFO
        modes, section 6.2); otherwise one 6-byte read per entry, as ST's Linux driver does.
        """
        count = self.fifo_level().count
        if not count:
            return []
        if burst:
            data = self._regs.read(OUT_X_L, 6 * count)
            return [self._decode(data[6 * i:6 * i + 6]) for i in range(count)]
        return [self.read_raw() for _ in range(count)]

    # -- self-test and calibration ---------------------------------------------------------------
    def _discard(self, samples: int) -> None:
        """Let the filters settle after a change: read and drop ``samples`` new samples."""
        for _ in range(samples):
            self.wait_data_ready()
            self.read_raw()

    def _average(self, samples: int, discard: int = 0) -> Triple:
        self._discard(discard)
        sx = sy = sz = 0
        for _ in range(samples):
            self.wait_data_ready()
            x, y, z = self.read_raw()
            sx += x
            sy += y
            sz += z
        return (sx / samples, sy / samples, sz / samples)

    def self_test(self, samples: int = 8, settle: int = 10) -> SelfTestResult:
        """Output change with ST = 01 (+) and ST = 11 (-), at rest (section 5.5)."""
        if samples < 1 or settle < 0:
            raise ValueError(f"samples={samples!r}, settle={settle!r}: samples >= 1, settle >= 0")
        s = SENSITIVITY_DPS[self.full_scale_dps]
        ctrl4 = self._ctrl4
        base = self._average(samples, settle)
        self.write_register(CTRL_REG4, ctrl4 | 0b01 << 1)
        plus = self._average(samples, settle)
        self.write_register(CTRL_REG4, ctrl4 | 0b11 << 1)
        minus = self._average(samples, settle)
        self.write_register(CTRL_REG4, ctrl4)
        self._discard(settle)
        positive = tuple((p - b) * s for p, b in zip(plus, base, strict=True))
        negative = tuple((b - m) * s for m, b in zip(minus, base, strict=True))
        typ = SELF_TEST_TYP_DPS[self.full_scale_dps]
        lo, hi = self.SELF_TEST_LIMITS[0] * typ, self.SELF_TEST_LIMITS[1] * typ
        passed = all(lo <= v <= hi for v in positive + negative)
        return SelfTestResult(positive, negative, typ, (lo, hi), passed)  # type: ignore[arg-type]

    def calibrate_bias(self, samples: int, settle: int = 10) -> GyroBias:
        """The paper's static calibration (eq. 4): mean of ``samples`` readings at rest."""
        if samples < 1:
            raise ValueError(f"samples={samples!r} is not allowed: at least 1")
        raw = self._average(samples, settle)
        s = SENSITIVITY_DPS[self.full_scale_dps] * DEG_TO_RAD
        self.bias = GyroBias(raw, (raw[0] * s, raw[1] * s, raw[2] * s), samples,
                             self.full_scale_dps)
        return self.bias


class L3GD20Driver(L3G4200DDriver):
    """The look-alike L3GD20 (section 10): WHO_AM_I 0xD4, IIC 0x6A/0x6B, ODR 95-760 Hz."""

    PART: ClassVar[str] = "L3GD20"
    EXPECTED_ID: ClassVar[int] = 0xD4
    DEFAULT_ADDRESS: ClassVar[int] = 0x6B
    ODR_HZ: ClassVar[tuple[float, ...]] = (95, 190, 380, 760)
    BANDWIDTH_HZ: ClassVar[tuple[tuple[float, ...], ...]] = (
        (12.5, 25.0, 25.0, 25.0), (12.5, 25.0, 50.0, 70.0),
        (20.0, 25.0, 50.0, 100.0), (30.0, 35.0, 50.0, 100.0))
