"""Shared bench for the ADXL345 tests: a board with the chip on IIC bus 1 (and SPI bus 0).

No tests live here; the other ``test_adxl345_*`` modules import it.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

import numpy as np

from emulator.board import Board
from emulator.chips.adxl345 import ADXL345
from emulator.clock import VirtualClock
from emulator.i2c import I2CBus, I2CTiming
from emulator.world import STANDARD_GRAVITY

G = STANDARD_GRAVITY
ADDR = 0x53


@dataclass
class Bench:
    clock: VirtualClock
    board: Board
    bus: I2CBus
    chip: ADXL345

    @property
    def address(self) -> int:
        return self.chip.i2c_address

    def rd(self, reg: int, n: int = 1) -> bytes:
        return self.bus.write_read(self.address, bytes([reg]), n)

    def rd1(self, reg: int) -> int:
        return self.rd(reg)[0]

    def wr(self, reg: int, *values: int) -> None:
        self.bus.write(self.address, bytes([reg, *values]))

    def sample(self) -> tuple[int, int, int]:
        """One six-byte data read, as signed words."""
        return struct.unpack("<hhh", self.rd(0x32, 6))

    def entries(self) -> int:
        return self.rd1(0x39) & 0x3F

    def advance_us(self, us: float) -> None:
        self.clock.advance(round(us * 1000))

    def advance_ms(self, ms: float) -> None:
        self.clock.advance(round(ms * 1_000_000))

    def measure(self, data_format: int = 0x0B, bw_rate: int = 0x0A, fifo_ctl: int | None = None):
        """Configure in standby (DATA_FORMAT, BW_RATE, FIFO_CTL) and start measuring."""
        self.wr(0x2D, 0x00)
        self.wr(0x31, data_format)
        self.wr(0x2C, bw_rate)
        if fifo_ctl is not None:
            self.wr(0x38, fifo_ctl)
        self.wr(0x2D, 0x08)


def make_bench(*, seed: int = 1, ideal: bool = False, hz: int = 400_000,
               g: tuple[float, float, float] | None = (0.0, 0.0, 1.0), **options) -> Bench:
    """A board 'uav' with the chip on IIC bus 1 at its address; input in g (None: no input)."""
    clock = VirtualClock()
    board = Board("uav", clock)
    bus = board.add_i2c(1, I2CTiming.hardware(hz))
    chip = ADXL345(clock, rng=np.random.default_rng(seed), ideal=ideal, **options)
    if g is not None:
        chip.set_constant_input(tuple(v * G for v in g))
    bus.attach(chip.i2c_address, chip.i2c_port())
    return Bench(clock, board, bus, chip)


def period_ns(code: int) -> int:
    """BW_RATE period from the datasheet rule ODR = 3200 / 2^(15 - code) (adxl345.md 4.1)."""
    return round(1e9 * (1 << (15 - code)) / 3200)


def signed16(word: int) -> int:
    return word - 0x10000 if word & 0x8000 else word
