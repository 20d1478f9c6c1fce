"""The HAL on Linux: the same drivers on a Raspberry Pi, against real chips.

``smbus2``, ``spidev`` and ``gpiod`` are imported only when a Linux bus or line is opened, so
nothing here is needed to use the emulator. Each class satisfies one protocol of :mod:`drivers.hal`.
"""

from __future__ import annotations

import importlib
import time
from types import ModuleType
from typing import Any


def _require(module: str, package: str) -> ModuleType:
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        raise ImportError(f"the Linux backend needs '{package}': pip install {package}") from exc


class LinuxI2C:
    """``I2CMaster`` (and ``I2CSingleRegisterReads``) over ``/dev/i2c-N`` with smbus2 (``i2c_rdwr``
    for write-then-read)."""

    def __init__(self, bus: int, smbus: Any = None) -> None:
        smbus2 = _require("smbus2", "smbus2")
        self._msg = smbus2.i2c_msg
        self._bus = smbus if smbus is not None else smbus2.SMBus(bus)

    def write(self, address: int, data: bytes) -> None:
        self._bus.i2c_rdwr(self._msg.write(address, bytes(data)))

    def read(self, address: int, length: int) -> bytes:
        msg = self._msg.read(address, length)
        self._bus.i2c_rdwr(msg)
        return bytes(msg)

    def write_read(self, address: int, data: bytes, length: int) -> bytes:
        read = self._msg.read(address, length)
        self._bus.i2c_rdwr(self._msg.write(address, bytes(data)), read)
        return bytes(read)

    def read_registers_singly(self, address: int, pointers: bytes) -> bytes:
        """``I2CSingleRegisterReads``: one ``write_read`` of one byte per pointer, in order."""
        return b"".join([self.write_read(address, bytes((pointer,)), 1) for pointer in pointers])

    def close(self) -> None:
        self._bus.close()


class LinuxSPI:
    """``SPIDevice`` over ``/dev/spidevB.D`` with spidev (``xfer2``: CS held for the frame)."""

    def __init__(self, bus: int, device: int, mode: int = 0, hz: int = 8_000_000,
                 spi: Any = None) -> None:
        if spi is None:
            spi = _require("spidev", "spidev").SpiDev()
            spi.open(bus, device)
        spi.mode = mode
        spi.max_speed_hz = hz
        self._spi = spi

    def transfer(self, data: bytes) -> bytes:
        return bytes(self._spi.xfer2(list(data)))

    def close(self) -> None:
        self._spi.close()


class LinuxGPIO:
    """``GPIOLine`` over the GPIO character device with libgpiod's Python binding (v2 API).

    ``chip`` is the character device (``/dev/gpiochip0`` on a Raspberry Pi), ``line`` the line
    offset (the BCM GPIO number there). An output starts at ``initial``. libgpiod reports and
    takes levels as ``gpiod.line.Value`` members, a plain ``Enum``; this class maps them to the
    HAL's 0 and 1.
    """

    def __init__(self, chip: str, line: int, direction: str = "in", consumer: str = "uavhil",
                 request: Any = None, initial: int = 0) -> None:
        if direction not in ("in", "out"):
            raise ValueError(f"direction={direction!r} is not allowed: 'in' or 'out'")
        gpiod = _require("gpiod", "gpiod")
        self._active = gpiod.line.Value.ACTIVE
        self._inactive = gpiod.line.Value.INACTIVE
        self._line = line
        if request is None:
            settings = (gpiod.LineSettings(direction=gpiod.line.Direction.OUTPUT,
                                           output_value=self._level(initial))
                        if direction == "out" else
                        gpiod.LineSettings(direction=gpiod.line.Direction.INPUT))
            request = gpiod.request_lines(chip, consumer=consumer, config={line: settings})
        self._request = request

    def _level(self, level: int) -> Any:
        return self._active if level else self._inactive

    @property
    def value(self) -> int:
        return 1 if self._request.get_value(self._line) == self._active else 0

    @value.setter
    def value(self, level: int) -> None:
        self._request.set_value(self._line, self._level(level))

    def close(self) -> None:
        self._request.release()


class LinuxTime:
    """``Delay`` and ``Clock`` from the host: busy-waits and ``time.monotonic_ns``."""

    def delay_us(self, us: float) -> None:
        end = time.perf_counter_ns() + int(us * 1000)
        if us > 2000:
            time.sleep((us - 1000) / 1e6)
        while time.perf_counter_ns() < end:
            pass

    def monotonic_ns(self) -> int:
        return time.monotonic_ns()
