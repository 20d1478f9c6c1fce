"""Linux user-space interfaces on an emulated board, so Raspberry Pi code runs unmodified.

* :class:`SMBus` has the API of ``smbus2.SMBus`` over an emulated IIC bus. As with i2c-dev, a
  NACK raises ``OSError`` with errno 121 (EREMOTEIO). ``i2c_rdwr`` accepts real
  ``smbus2.i2c_msg`` messages when smbus2 is installed, or this module's :class:`i2c_msg`.
* :class:`SpiDev` has the API of ``spidev.SpiDev`` over an emulated SPI bus. ``xfer`` and
  ``xfer2`` both hold chip select for the whole list, which is what py-spidev does unless it is
  built with SPIDEV_SINGLE.
"""

from __future__ import annotations

import ctypes
import errno
from collections.abc import Callable, Iterable
from typing import Any

from .i2c import I2CBus
from .spi import SPIBus

I2C_M_RD = 0x0001
I2C_SMBUS_BLOCK_MAX = 32


def _byte(name: str, value: int) -> int:
    if not isinstance(value, int) or not 0 <= value <= 0xFF:
        raise ValueError(f"{name}={value!r} is not allowed: an integer from 0 to 255")
    return value


class i2c_msg:  # the name smbus2 gives it
    """One message of :meth:`SMBus.i2c_rdwr` (same fields and constructors as smbus2's)."""

    def __init__(self, addr: int, flags: int, buf: bytearray) -> None:
        self.addr = addr
        self.flags = flags
        self.buf = buf

    @property
    def len(self) -> int:
        return len(self.buf)

    @staticmethod
    def read(address: int, length: int) -> i2c_msg:
        return i2c_msg(address, I2C_M_RD, bytearray(length))

    @staticmethod
    def write(address: int, buf: bytes | str | Iterable[int]) -> i2c_msg:
        data = bytes(map(ord, buf)) if isinstance(buf, str) else bytes(buf)
        return i2c_msg(address, 0, bytearray(data))

    def __iter__(self):
        return iter(self.buf)

    def __len__(self) -> int:
        return len(self.buf)

    def __bytes__(self) -> bytes:
        return bytes(self.buf)

    def __repr__(self) -> str:
        return f"i2c_msg({self.addr},{self.flags},{bytes(self.buf)!r})"


def _fill_read_message(msg: Any, data: bytes) -> None:
    if isinstance(msg, i2c_msg):
        msg.buf[:] = data
    else:  # smbus2.i2c_msg: a ctypes structure whose buf points at a string buffer
        ctypes.memmove(msg.buf, data, len(data))


class SMBus:
    """The ``smbus2.SMBus`` API on an emulated IIC bus (``board.smbus(n)`` opens one)."""

    def __init__(self, bus: int | None = None, force: bool = False, *,
                 resolver: Callable[[int], I2CBus] | None = None) -> None:
        self._resolver = resolver
        self._bus: I2CBus | None = None
        self.fd: int | None = None
        self.address: int | None = None
        self.force = force
        self.pec = 0
        if bus is not None:
            self.open(bus)

    def open(self, bus: int) -> None:
        if self._resolver is None:
            raise FileNotFoundError(errno.ENOENT, "no emulated board behind this SMBus object")
        self._bus = self._resolver(bus)
        self.fd = bus

    def close(self) -> None:
        self._bus = None
        self.fd = None

    def __enter__(self) -> SMBus:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _i2c(self) -> I2CBus:
        if self._bus is None:
            raise OSError(errno.EBADF, "SMBus is not open")
        return self._bus

    # -- plain bytes ----------------------------------------------------------------------------
    def write_quick(self, i2c_addr: int, force: bool | None = None) -> None:
        self._i2c().write(i2c_addr, b"")

    def read_byte(self, i2c_addr: int, force: bool | None = None) -> int:
        return self._i2c().read(i2c_addr, 1)[0]

    def write_byte(self, i2c_addr: int, value: int, force: bool | None = None) -> None:
        self._i2c().write(i2c_addr, bytes((_byte("value", value),)))

    # -- register access ------------------------------------------------------------------------
    def read_byte_data(self, i2c_addr: int, register: int, force: bool | None = None) -> int:
        return self._i2c().write_read(i2c_addr, bytes((_byte("register", register),)), 1)[0]

    def write_byte_data(self, i2c_addr: int, register: int, value: int,
                        force: bool | None = None) -> None:
        self._i2c().write(i2c_addr, bytes((_byte("register", register), _byte("value", value))))

    def read_word_data(self, i2c_addr: int, register: int, force: bool | None = None) -> int:
        data = self._i2c().write_read(i2c_addr, bytes((_byte("register", register),)), 2)
        return data[0] | data[1] << 8

    def write_word_data(self, i2c_addr: int, register: int, value: int,
                        force: bool | None = None) -> None:
        if not isinstance(value, int) or not 0 <= value <= 0xFFFF:
            raise ValueError(f"value={value!r} is not allowed: an integer from 0 to 65535")
        self._i2c().write(i2c_addr, bytes((_byte("register", register), value & 0xFF,
                                           value >> 8)))

    def process_call(self, i2c_addr: int, register: int, value: int,
                     force: bool | None = None) -> int:
        if not isinstance(value, int) or not 0 <= value <= 0xFFFF:
            raise ValueError(f"value={value!r} is not allowed: an integer from 0 to 65535")
        data = self._i2c().write_read(
            i2c_addr, bytes((_byte("register", register), value & 0xFF, value >> 8)), 2)
        return data[0] | data[1] << 8

    def read_i2c_block_data(self, i2c_addr: int, register: int, length: int,
                            force: bool | None = None) -> list[int]:
        if not isinstance(length, int) or not 0 <= length <= I2C_SMBUS_BLOCK_MAX:
            raise ValueError(f"length={length!r} is not allowed: 0 to {I2C_SMBUS_BLOCK_MAX} "
                             "bytes (I2C_SMBUS_BLOCK_MAX)")
        return list(self._i2c().write_read(i2c_addr, bytes((_byte("register", register),)),
                                           length))

    def write_i2c_block_data(self, i2c_addr: int, register: int, data: Iterable[int],
                             force: bool | None = None) -> None:
        payload = bytes(_byte("data", v) for v in data)
        if len(payload) > I2C_SMBUS_BLOCK_MAX:
            raise ValueError(f"data of {len(payload)} bytes is not allowed: at most "
                             f"{I2C_SMBUS_BLOCK_MAX} bytes (I2C_SMBUS_BLOCK_MAX)")
        self._i2c().write(i2c_addr, bytes((_byte("register", register),)) + payload)

    def read_block_data(self, i2c_addr: int, register: int,
                        force: bool | None = None) -> list[int]:
        """SMBus block read: the device sends a count byte, then that many bytes."""
        data = self._i2c().write_read(i2c_addr, bytes((_byte("register", register),)),
                                      1 + I2C_SMBUS_BLOCK_MAX)
        count = min(data[0], I2C_SMBUS_BLOCK_MAX)
        return list(data[1:1 + count])

    def write_block_data(self, i2c_addr: int, register: int, data: Iterable[int],
                         force: bool | None = None) -> None:
        payload = bytes(_byte("data", v) for v in data)
        if len(payload) > I2C_SMBUS_BLOCK_MAX:
            raise ValueError(f"data of {len(payload)} bytes is not allowed: at most "
                             f"{I2C_SMBUS_BLOCK_MAX} bytes")
        self._i2c().write(i2c_addr, bytes((_byte("register", register), len(payload)))
                          + payload)

    # -- combined transactions ------------------------------------------------------------------
    def i2c_rdwr(self, *i2c_msgs: Any) -> None:
        """Combined transaction; read messages are filled in place (as with i2c-dev)."""
        messages: list[tuple[int, bytes | int]] = []
        for msg in i2c_msgs:
            if msg.flags & I2C_M_RD:
                messages.append((msg.addr, int(msg.len)))
            else:
                messages.append((msg.addr, bytes(msg)))
        results = iter(self._i2c().transfer(messages))
        for msg in i2c_msgs:
            if msg.flags & I2C_M_RD:
                _fill_read_message(msg, next(results))


class SpiDev:
    """The ``spidev.SpiDev`` API on an emulated SPI bus (``board.spidev()`` makes one)."""

    def __init__(self, bus: int | None = None, device: int | None = None, *,
                 resolver: Callable[[int], SPIBus] | None = None) -> None:
        self._resolver = resolver
        self._bus: SPIBus | None = None
        self._cs: int | None = None
        self._mode = 0
        self._max_speed_hz = 125_000_000 // 256
        self.bits_per_word = 8
        self.no_cs = False
        self.lsbfirst = False
        self.cshigh = False
        self.threewire = False
        self.loop = False
        if bus is not None and device is not None:
            self.open(bus, device)

    def open(self, bus: int, device: int) -> None:
        if self._resolver is None:
            raise FileNotFoundError(errno.ENOENT, "no emulated board behind this SpiDev object")
        spi = self._resolver(bus)
        if device not in spi.chip_selects:
            raise FileNotFoundError(
                errno.ENOENT, f"/dev/spidev{bus}.{device}: no such device "
                f"(chip selects on bus {bus}: {spi.chip_selects})")
        self._bus = spi
        self._cs = device

    def close(self) -> None:
        self._bus = None
        self._cs = None

    def __enter__(self) -> SpiDev:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def fileno(self) -> int:
        return -1 if self._cs is None else self._cs

    @property
    def mode(self) -> int:
        return self._mode

    @mode.setter
    def mode(self, value: int) -> None:
        if value not in (0, 1, 2, 3):
            raise TypeError("The mode attribute must be an integer between 0 and 3.")
        self._mode = value

    @property
    def max_speed_hz(self) -> int:
        return self._max_speed_hz

    @max_speed_hz.setter
    def max_speed_hz(self, value: int) -> None:
        if not isinstance(value, int) or value <= 0:
            raise TypeError("The max_speed_hz attribute must be a positive integer.")
        self._max_speed_hz = value

    def _frame(self, data: Iterable[int], speed_hz: int = 0) -> list[int]:
        if self._bus is None or self._cs is None:
            raise OSError(errno.EBADF, "SpiDev is not open")
        if self.bits_per_word != 8:
            raise OSError(errno.EINVAL, f"bits_per_word={self.bits_per_word}: the emulated "
                          "controller supports 8")
        payload = bytes(_byte("data", v) for v in data)
        spi = self._bus
        spi.set_mode(self._mode, self.lsbfirst)
        spi.set_clock(min(speed_hz or self._max_speed_hz, 50_000_000))
        if self.no_cs:
            return list(spi.exchange_unselected(payload))
        return list(spi.transfer(self._cs, payload))

    def xfer(self, values: Iterable[int], speed_hz: int = 0, delay_usecs: int = 0,
             bits_per_word: int = 0) -> list[int]:
        return self._frame(values, speed_hz)

    def xfer2(self, values: Iterable[int], speed_hz: int = 0, delay_usecs: int = 0,
              bits_per_word: int = 0) -> list[int]:
        return self._frame(values, speed_hz)

    def xfer3(self, values: Iterable[int], speed_hz: int = 0, delay_usecs: int = 0,
              bits_per_word: int = 0) -> tuple[int, ...]:
        return tuple(self._frame(values, speed_hz))

    def readbytes(self, length: int) -> list[int]:
        return self._frame(bytes(length))

    def writebytes(self, values: Iterable[int]) -> None:
        self._frame(values)

    def writebytes2(self, values: Iterable[int]) -> None:
        self._frame(values)
