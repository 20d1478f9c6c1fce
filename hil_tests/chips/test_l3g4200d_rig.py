"""The bench the L3G4200D tests share: one chip on an IIC bus and an SPI bus, and readers.

The helpers speak to the chip only through its front ends (or, for long filter runs, through
``read_block``, the call both front ends make). The tests at the end check the rig itself.
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass

import numpy as np

from emulator.chips.l3g4200d import L3G4200D
from emulator.clock import VirtualClock
from emulator.errors import MisuseLog
from emulator.i2c import I2CBus, I2CTiming
from emulator.spi import SPIBus

SPI_CS = 0


@dataclass
class GyroRig:
    clock: VirtualClock
    chip: L3G4200D
    bus: I2CBus
    spi: SPIBus
    misuse: MisuseLog

    @property
    def address(self) -> int:
        return self.chip.i2c_address

    # -- IIC --------------------------------------------------------------------------------------
    def read(self, reg: int, length: int = 1) -> bytes:
        return self.bus.write_read(self.address, bytes([reg]), length)

    def read1(self, reg: int) -> int:
        return self.read(reg)[0]

    def write(self, reg: int, *values: int) -> None:
        self.bus.write(self.address, bytes([reg, *values]))

    def raw(self) -> tuple[int, int, int]:
        """One X, Y, Z burst with auto-increment (little-endian, BLE = 0)."""
        return struct.unpack("<hhh", self.read(0xA8, 6))

    def dps(self) -> tuple[float, float, float]:
        s = self.chip.channels()[0].resolution * 180.0 / math.pi
        return tuple(v * s for v in self.raw())

    # -- SPI --------------------------------------------------------------------------------------
    def spi_read(self, reg: int, length: int = 1, multi: bool = True) -> bytes:
        cmd = 0x80 | (0x40 if multi and length > 1 else 0) | reg
        return self.spi.transfer(SPI_CS, bytes([cmd]) + bytes(length))[1:]

    def spi_write(self, reg: int, *values: int, multi: bool = False) -> None:
        self.spi.transfer(SPI_CS, bytes([(0x40 if multi else 0) | reg, *values]))

    # -- time -------------------------------------------------------------------------------------
    @property
    def period_ns(self) -> int:
        return 1_000_000_000 // self.chip.odr_hz

    def wait_samples(self, n: float) -> None:
        self.clock.advance(round(n * self.period_ns))

    def power_on(self, ctrl1: int = 0x0F, settle_samples: int = 40) -> None:
        """Write CTRL_REG1 (PD = 1), wait the turn-on time and let the filters settle."""
        self.write(0x20, ctrl1)
        self.clock.advance(round(self.chip.options["turn_on_ms"] * 1e6))
        self.wait_samples(settle_samples)

    def collect(self, n: int) -> np.ndarray:
        """``n`` consecutive samples (one per output period) as an (n, 3) int array, fast path."""
        out = np.empty((n, 3), dtype=np.int64)
        period = self.period_ns
        advance = self.clock.advance
        read_block = self.chip.read_block
        for i in range(n):
            advance(period)
            out[i] = struct.unpack("<hhh", read_block(0x28, 6, True)[0])
        return out


def make_rig(seed: int = 1, *, hz: int = 400_000, **options) -> GyroRig:
    """A part powered long ago (its power-up boot is over) unless ``power_on_ns`` says."""
    options.setdefault("power_on_ns", -1_000_000_000)
    clock = VirtualClock()
    misuse = MisuseLog()
    rng = np.random.default_rng(np.random.SeedSequence(seed))
    chip = L3G4200D(clock, rng=rng, misuse=misuse, **options)
    bus = I2CBus(clock, I2CTiming.hardware(hz))
    bus.attach(chip.i2c_address, chip.i2c_port())
    spi = SPIBus(clock, hz=8_000_000, mode=3)
    spi.attach(SPI_CS, chip.spi_port(), mode=3)
    return GyroRig(clock, chip, bus, spi, misuse)


def fit_amplitude(samples: np.ndarray, freq_hz: float, rate_hz: float) -> float:
    """Amplitude of the ``freq_hz`` component (least squares on sin, cos and a constant)."""
    n = np.arange(len(samples))
    w = 2 * np.pi * freq_hz / rate_hz * n
    basis = np.column_stack([np.sin(w), np.cos(w), np.ones_like(w)])
    coef, *_ = np.linalg.lstsq(basis, samples.astype(float), rcond=None)
    return float(np.hypot(coef[0], coef[1]))


# -- the rig itself -------------------------------------------------------------------------------
def test_both_front_ends_reach_the_same_chip() -> None:
    rig = make_rig()
    rig.write(0x2E, 0x5A)
    assert rig.spi_read(0x2E) == b"\x5a"
    rig.spi_write(0x38, 0x11)
    assert rig.read1(0x38) == 0x11


def test_collect_reads_one_sample_per_period() -> None:
    rig = make_rig(ideal=True, turn_on_ms=0.0)
    rig.chip.connect_input(lambda t: (0.0, 0.0, math.radians(1e-9 * t)))  # 1 dps per second
    rig.write(0x20, 0xCF)  # 800 Hz, LPF1 only
    rows = rig.collect(800)
    steps = np.diff(rows[100:, 2])
    # +1 dps/s at 8.75 mdps/LSB, 800 Hz: 0.143 LSB per sample on average
    assert abs(steps.mean() - 1 / 8.75e-3 / 800) < 0.01
