"""A small bench for the HMC5883L tests: clock, world, the chip on an IIC bus, raw accesses.

Shared by the ``test_hmc5883l*`` modules (it holds no tests itself).
"""

from __future__ import annotations

import numpy as np

from drivers.hmc5883l import HMC5883LDriver
from emulator.chips.base import I2CRegisterPort
from emulator.chips.hmc5883l import HMC5883L
from emulator.clock import VirtualClock
from emulator.errors import MisuseLog
from emulator.gpio import Pin
from emulator.i2c import I2CBus, I2CTiming
from emulator.world import World

ADDR = 0x1E
MS = 1_000_000
US = 1_000
SETTLED_NS = 60 * MS  # past power-on (200 us IIC, 56 ms first measurement, §3.3)


def int16(msb: int, lsb: int) -> int:
    v = msb << 8 | lsb
    return v - 0x10000 if v & 0x8000 else v


class Delay:
    def __init__(self, clock: VirtualClock) -> None:
        self.clock = clock

    def delay_us(self, us: float) -> None:
        self.clock.advance(round(us * 1000))


class Clock:
    def __init__(self, clock: VirtualClock) -> None:
        self.clock = clock

    def monotonic_ns(self) -> int:
        return self.clock.now_ns


class Bench:
    """One HMC5883L wired to a 400 kHz IIC bus and to the world's field."""

    def __init__(self, seed: int = 0, *, settle: bool = True, world_input: bool = True,
                 **options) -> None:
        self.clock = VirtualClock()
        self.world = World(self.clock)
        self.misuse = MisuseLog()
        rng = np.random.default_rng(np.random.SeedSequence(seed))
        self.chip = HMC5883L(self.clock, rng=rng, misuse=self.misuse, **options)
        if world_input:
            self.chip.connect_input(self.world.source("magnetic_field"))
        self.bus = I2CBus(self.clock)
        self.bus.set_timing(I2CTiming.hardware(400_000))
        self.port = I2CRegisterPort(self.chip, ADDR)
        self.bus.attach(ADDR, self.port)
        self.drdy: Pin | None = None
        if settle:
            self.clock.advance_to(SETTLED_NS)

    # -- raw IIC --------------------------------------------------------------------------------
    def read(self, reg: int, n: int = 1) -> bytes:
        """Random read: S 3C reg Sr 3D <n bytes> P."""
        return self.bus.write_read(ADDR, bytes([reg]), n)

    def read1(self, reg: int) -> int:
        return self.read(reg, 1)[0]

    def read_here(self, n: int) -> bytes:
        """Read from the current pointer: S 3D <n bytes> P."""
        return self.bus.read(ADDR, n)

    def write(self, reg: int, *values: int) -> None:
        self.bus.write(ADDR, bytes([reg, *values]))

    def point(self, reg: int) -> None:
        """Move the pointer only: S 3C reg P (§1.2)."""
        self.bus.write(ADDR, bytes([reg]))

    def sr(self) -> int:
        return self.read1(0x09)

    def data(self) -> tuple[int, int, int]:
        """The six data bytes in one read, returned as (X, Y, Z)."""
        d = self.read(0x03, 6)
        return int16(d[0], d[1]), int16(d[4], d[5]), int16(d[2], d[3])

    # -- time -----------------------------------------------------------------------------------
    def wait_ns(self, ns: int) -> None:
        self.clock.advance(ns)

    def wait_ms(self, ms: float) -> None:
        self.clock.advance(round(ms * MS))

    def until(self, t_ns: int) -> None:
        self.clock.advance_to(t_ns)

    def single(self) -> tuple[int, int, int]:
        """One single measurement, 7 ms to be sure, then the data."""
        self.write(0x02, 0x01)
        self.wait_ms(7)
        return self.data()

    # -- wiring and driver -------------------------------------------------------------------------
    def connect_drdy(self) -> Pin:
        self.drdy = Pin("DRDY", self.clock)
        self.chip.connect_pin("DRDY", self.drdy)
        return self.drdy

    def driver(self, **kw) -> HMC5883LDriver:
        return HMC5883LDriver(self.bus, delay=Delay(self.clock), clock=Clock(self.clock),
                              drdy=self.drdy, **kw)

    def messages(self) -> list[str]:
        return self.misuse.messages()
