"""Fakes of smbus2, spidev and gpiod at their API level, recording what the HAL backend asks.

They behave as the libraries and the kernel do where the backend can tell: smbus2 messages are
the real ``smbus2.i2c_msg`` ctypes structures, filled in place on a read as i2c-dev fills them;
a NACK is ``OSError(121)`` from the ioctl; gpiod's ``Value`` and ``Direction`` are plain
``Enum`` classes and a request's ``get_value`` returns a ``Value`` member, as in libgpiod v2.
"""

from __future__ import annotations

import ctypes
import enum
import errno
import types

import smbus2


class FakeSMBus:
    """``smbus2.SMBus`` whose ``i2c_rdwr`` is answered by auto-incrementing register files."""

    def __init__(self, bus: int | None = None, force: bool = False) -> None:
        self.opened = bus
        self.calls: list[list[tuple[int, int, bytes | int]]] = []
        self.registers: dict[int, bytearray] = {}
        self.closed = False

    def i2c_rdwr(self, *msgs: smbus2.i2c_msg) -> None:
        record = []
        pointer = 0
        for msg in msgs:
            assert isinstance(msg, smbus2.i2c_msg), "messages must be smbus2.i2c_msg"
            if msg.addr not in self.registers:
                raise OSError(errno.EREMOTEIO, "Remote I/O error")
            memory = self.registers[msg.addr]
            if msg.flags & smbus2.smbus2.I2C_M_RD:
                data = bytes(memory[(pointer + i) % 256] for i in range(msg.len))
                ctypes.memmove(msg.buf, data, msg.len)
                record.append((msg.addr, msg.flags, msg.len))
            else:
                written = bytes(msg)
                record.append((msg.addr, msg.flags, written))
                if written:  # a register chip: pointer byte, then data from there on
                    pointer = written[0]
                    for value in written[1:]:
                        memory[pointer] = value
                        pointer = (pointer + 1) % 256
        self.calls.append(record)

    def close(self) -> None:
        self.closed = True


class FakeSpiDev:
    """``spidev.SpiDev``: records open, mode, speed and every ``xfer2``; answers ``reply``."""

    def __init__(self) -> None:
        self.opened: tuple[int, int] | None = None
        self.settings: list[tuple[str, int]] = []
        self.transfers: list[list[int]] = []
        self.reply = lambda sent: [0xFF - v for v in sent]
        self.closed = False

    def open(self, bus: int, device: int) -> None:
        self.opened = (bus, device)

    def __setattr__(self, name: str, value: object) -> None:
        if name in ("mode", "max_speed_hz"):
            assert self.opened is not None, f"{name} set before open()"
            self.settings.append((name, value))
        object.__setattr__(self, name, value)

    def xfer2(self, values: list[int]) -> list[int]:
        assert isinstance(values, list), "py-spidev takes a list of ints"
        self.transfers.append(list(values))
        return self.reply(values)

    def close(self) -> None:
        self.closed = True


def fake_spidev_module(devices: list[FakeSpiDev]) -> types.ModuleType:
    module = types.ModuleType("spidev")

    def make() -> FakeSpiDev:
        dev = FakeSpiDev()
        devices.append(dev)
        return dev

    module.SpiDev = make
    return module


class Value(enum.Enum):
    INACTIVE = 0
    ACTIVE = 1


class Direction(enum.Enum):
    AS_IS = 1
    INPUT = 2
    OUTPUT = 3


class LineSettings:
    def __init__(self, direction: Direction = Direction.AS_IS,
                 output_value: Value = Value.INACTIVE, **other: object) -> None:
        self.direction = direction
        self.output_value = output_value
        self.other = other


class FakeLineRequest:
    """A libgpiod v2 ``LineRequest`` over a few line levels."""

    def __init__(self, chip: str, consumer: str, config: dict[int, LineSettings]) -> None:
        self.chip = chip
        self.consumer = consumer
        self.config = config
        self.levels = {line: s.output_value for line, s in config.items()}
        self.writes: list[tuple[int, Value]] = []
        self.released = False

    def get_value(self, line: int) -> Value:
        return self.levels[line]

    def set_value(self, line: int, value: Value) -> None:
        assert isinstance(value, Value), "libgpiod v2 takes gpiod.line.Value members"
        self.writes.append((line, value))
        self.levels[line] = value

    def release(self) -> None:
        self.released = True


def fake_gpiod_module(requests: list[FakeLineRequest]) -> tuple[types.ModuleType, ...]:
    gpiod = types.ModuleType("gpiod")
    line = types.ModuleType("gpiod.line")
    line.Value = Value
    line.Direction = Direction
    gpiod.line = line
    gpiod.LineSettings = LineSettings

    def request_lines(path: str, consumer: str = "?", config: dict | None = None):
        request = FakeLineRequest(path, consumer, dict(config or {}))
        requests.append(request)
        return request

    gpiod.request_lines = request_lines
    return gpiod, line
