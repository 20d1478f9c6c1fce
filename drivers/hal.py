"""The firmware's hardware abstraction: the only way drivers reach hardware.

Each protocol is as small as the firmware needs. The emulator's buses, pins and boards satisfy
them structurally (nothing here imports the emulator); :mod:`drivers.linux` satisfies them on a
Raspberry Pi over ``smbus2`` and ``spidev``. A NACK on IIC raises :class:`OSError` with errno
EREMOTEIO (121) on both, as Linux's i2c-dev does.
"""

from __future__ import annotations

import errno
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol, TypeVar, runtime_checkable

EREMOTEIO = errno.EREMOTEIO
T = TypeVar("T")
# the one-byte buffer of each byte value, made once (a register pointer is sent as one of these;
# a value outside 0..255 raises KeyError)
ONE_BYTE: dict[int, bytes] = {value: bytes((value,)) for value in range(256)}
# the six pointer bytes from each first register on (a value above 250 raises KeyError)
SIX_POINTERS: dict[int, bytes] = {first: bytes(range(first, first + 6)) for first in range(251)}


@runtime_checkable
class I2CMaster(Protocol):
    """An IIC master: combined write-then-read with a repeated START, plain write, plain read."""

    def write(self, address: int, data: bytes) -> None: ...

    def read(self, address: int, length: int) -> bytes: ...

    def write_read(self, address: int, data: bytes, length: int) -> bytes: ...


@runtime_checkable
class BusRecovery(Protocol):
    """An IIC master that can free a bus held by a slave: nine SCL clocks, then STOP."""

    def recover(self) -> bool: ...


@runtime_checkable
class I2CSingleRegisterReads(Protocol):
    """An IIC master that also takes a run of single-register reads in one call."""

    def read_registers_singly(self, address: int, pointers: bytes) -> bytes:
        """For each pointer byte in turn one transaction: START, address+W, the pointer,
        repeated START, address+R, one byte, STOP. Returns the bytes read, in order; a NACK
        raises as ``write_read`` does."""


def read_samples_singly(i2c: I2CMaster, address: int, first: int, samples: int) -> bytes:
    """``samples`` samples of the six registers from ``first`` on, one after another, each
    register in its own transaction (pointer, repeated START, one byte), in address order:
    the per-register sample of the GY-80 demo firmware. A master that takes such a run in one
    call (:class:`I2CSingleRegisterReads`) gets it so; any other, one ``write_read`` per
    register."""
    pointers = SIX_POINTERS[first] * samples
    read_singly = getattr(i2c, "read_registers_singly", None)
    if read_singly is not None:
        return read_singly(address, pointers)
    write_read = i2c.write_read
    return b"".join([write_read(address, ONE_BYTE[pointer], 1) for pointer in pointers])


@runtime_checkable
class SPIDevice(Protocol):
    """One SPI chip select: ``transfer`` holds CS low for the whole exchange."""

    def transfer(self, data: bytes) -> bytes: ...


@runtime_checkable
class GPIOLine(Protocol):
    """A GPIO line; ``value`` reads the level and, for an output, sets it."""

    value: int


@runtime_checkable
class SerialPort(Protocol):
    """A UART: ``write`` queues bytes for transmission; ``read`` returns what has arrived."""

    def write(self, data: bytes) -> int: ...

    def read(self, size: int = -1) -> bytes: ...


@runtime_checkable
class Delay(Protocol):
    """Busy-wait delays, as the firmware's ``delay_us``."""

    def delay_us(self, us: float) -> None: ...


@runtime_checkable
class Clock(Protocol):
    """A monotonic time source in nanoseconds (SysTick-like)."""

    def monotonic_ns(self) -> int: ...


@runtime_checkable
class Compute(Protocol):
    """Runs a named firmware routine. An emulated MCU also spends the routine's modelled
    compute time on the clock; real hardware simply runs it."""

    def run(self, routine: str, fn: Callable[..., T], *args: Any) -> T: ...


class DirectCompute:
    """``Compute`` on real hardware: run the routine, nothing else."""

    def run(self, routine: str, fn: Callable[..., T], *args: Any) -> T:
        return fn(*args)


def is_nack(error: OSError) -> bool:
    """True for the error an IIC NACK raises (errno EREMOTEIO, or EIO on some adapters)."""
    return error.errno in (EREMOTEIO, errno.EIO)


@dataclass
class Platform:
    """What a firmware image is given: buses, lines, a delay and a clock."""

    i2c: dict[int, I2CMaster] = field(default_factory=dict)
    spi: dict[tuple[int, int], SPIDevice] = field(default_factory=dict)
    pins: dict[str, GPIOLine] = field(default_factory=dict)
    delay: Delay | None = None
    clock: Clock | None = None
    compute: Compute = field(default_factory=DirectCompute)
