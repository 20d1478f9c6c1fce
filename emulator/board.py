"""A board: the MCU's buses, GPIO lines and UARTs on one clock, and its Linux-style front ends.

The firmware sees a board through the HAL: its IIC buses are ``I2CMaster`` objects, ``spi(n)
.device(cs)`` an ``SPIDevice``, ``pin(name)`` a ``GPIOLine``, and the board itself a ``Delay``
and a ``Clock``. Code written for a Raspberry Pi sees the same hardware through ``smbus(n)``
and ``spidev()``.
"""

from __future__ import annotations

from .clock import VirtualClock
from .errors import ConfigError, MisuseLog
from .gpio import Pin
from .i2c import I2CBus, I2CTiming
from .linux import SMBus, SpiDev
from .spi import SPIBus
from .uart import UART, UARTFormat


def _known(kind: str, known: dict) -> str:
    names = ", ".join(repr(k) for k in sorted(known)) or "none"
    return f"one of this board's {kind}: {names}"


class Board:
    """One emulated board (the UAV's or the ground station's)."""

    def __init__(self, name: str, clock: VirtualClock, misuse: MisuseLog | None = None) -> None:
        self.name = name
        self.clock = clock
        self.misuse = misuse if misuse is not None else MisuseLog()
        self._i2c: dict[int, I2CBus] = {}
        self._spi: dict[int, SPIBus] = {}
        self._pins: dict[str, Pin] = {}
        self._uarts: dict[int, UART] = {}

    # -- building the board ---------------------------------------------------------------------
    def add_i2c(self, number: int, timing: I2CTiming | None = None) -> I2CBus:
        self._check_new("bus", number, self._i2c)
        bus = I2CBus(self.clock, timing, name=f"{self.name}.i2c{number}")
        self._i2c[number] = bus
        return bus

    def add_spi(self, number: int, hz: int = 9_000_000, mode: int = 0) -> SPIBus:
        self._check_new("bus", number, self._spi)
        bus = SPIBus(self.clock, name=f"{self.name}.spi{number}", hz=hz, mode=mode,
                     misuse=self.misuse)
        self._spi[number] = bus
        return bus

    def add_pin(self, name: str, direction: str = "in", level: int = 0) -> Pin:
        if not isinstance(name, str) or not name:
            raise ConfigError("name", name, "a non-empty pin name")
        if name in self._pins:
            raise ConfigError("name", name, "a pin name not yet used on this board")
        pin = Pin(name, self.clock, direction, level, self.misuse)
        self._pins[name] = pin
        return pin

    def add_uart(self, number: int, fmt: UARTFormat | None = None) -> UART:
        self._check_new("uart", number, self._uarts)
        uart = UART(self.clock, f"{self.name}.uart{number}", fmt, misuse=self.misuse)
        self._uarts[number] = uart
        return uart

    @staticmethod
    def _check_new(argument: str, number: int, existing: dict) -> None:
        if not isinstance(number, int) or isinstance(number, bool) or number < 0:
            raise ConfigError(argument, number, "an integer >= 0")
        if number in existing:
            raise ConfigError(argument, number, "a number not yet used on this board")

    # -- what the firmware reaches --------------------------------------------------------------
    def i2c(self, number: int) -> I2CBus:
        try:
            return self._i2c[number]
        except (KeyError, TypeError):
            raise ConfigError("bus", number, _known("IIC buses", self._i2c)) from None

    def spi(self, number: int) -> SPIBus:
        try:
            return self._spi[number]
        except (KeyError, TypeError):
            raise ConfigError("bus", number, _known("SPI buses", self._spi)) from None

    def pin(self, name: str) -> Pin:
        try:
            return self._pins[name]
        except (KeyError, TypeError):
            raise ConfigError("name", name, _known("pins", self._pins)) from None

    def uart(self, number: int) -> UART:
        try:
            return self._uarts[number]
        except (KeyError, TypeError):
            raise ConfigError("uart", number, _known("UARTs", self._uarts)) from None

    @property
    def pins(self) -> dict[str, Pin]:
        return dict(self._pins)

    @property
    def i2c_buses(self) -> dict[int, I2CBus]:
        return dict(self._i2c)

    @property
    def spi_buses(self) -> dict[int, SPIBus]:
        return dict(self._spi)

    @property
    def uarts(self) -> dict[int, UART]:
        return dict(self._uarts)

    def delay_us(self, us: float) -> None:
        """Busy-wait ``us`` microseconds of virtual time (HAL ``Delay``)."""
        if not isinstance(us, int | float) or not us >= 0:
            raise ConfigError("us", us, "a delay >= 0 microseconds")
        self.clock.advance(round(us * 1000))

    def monotonic_ns(self) -> int:
        """Virtual time (HAL ``Clock``)."""
        return self.clock.now_ns

    # -- Linux user-space front ends ------------------------------------------------------------
    def smbus(self, number: int) -> SMBus:
        """An open object with the API of ``smbus2.SMBus(number)`` on IIC bus ``number``."""
        return SMBus(number, resolver=self._resolve_i2c)

    def spidev(self) -> SpiDev:
        """An object with the API of ``spidev.SpiDev()``; ``open(bus, device)`` it."""
        return SpiDev(resolver=self._resolve_spi)

    def _resolve_i2c(self, number: int) -> I2CBus:
        if number not in self._i2c:
            raise FileNotFoundError(2, f"/dev/i2c-{number}: no such device "
                                       f"(buses: {sorted(self._i2c)})")
        return self._i2c[number]

    def _resolve_spi(self, number: int) -> SPIBus:
        if number not in self._spi:
            raise FileNotFoundError(2, f"/dev/spidev{number}.*: no such device "
                                       f"(buses: {sorted(self._spi)})")
        return self._spi[number]

    def __repr__(self) -> str:
        return (f"<Board {self.name}: i2c {sorted(self._i2c)}, spi {sorted(self._spi)}, "
                f"pins {sorted(self._pins)}, uart {sorted(self._uarts)}>")
