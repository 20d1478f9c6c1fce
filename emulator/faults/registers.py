"""Register faults: one register of an IIC register chip misbehaves as the bus sees it.

They sit in front of the chip's IIC port (:class:`~.i2c.FaultedI2CTarget`), which knows from the
chip's own pointer rules which register every byte of a transfer touches, so a burst read that
runs through the register is affected at that byte only.

* :class:`RegisterNack`: a write to the register, or the pointer byte selecting it, is NACKed;
  a burst read running into it reads 0xFF from it on (a slave cannot NACK what it sends: it lets
  SDA go, and the pull-up gives ones).
* :class:`RegisterStuck`: reads of it give one value (a given one, or the value it showed at its
  first read in the window: it stops updating).
* :class:`RegisterGarbage`: each read of it gives a random byte.
* :class:`RegisterDelay`: the chip stretches SCL on every access to it.
* :class:`StuckOutput`: the sensor's output registers stop updating (a stuck-at output).

Register faults need a chip on a register port (``I2CRegisterPort`` or one with ``chip``,
``pointer`` and ``increment``).
"""

from __future__ import annotations

from typing import Any

from ..errors import ConfigError
from .i2c import DeviceFault, FaultedI2CTarget, check_count, check_stretch
from .timing import FaultTiming


class RegisterFault(DeviceFault):
    """A fault of register ``register`` of the chip at ``address``."""

    def __init__(self, address: int, register: int, timing: FaultTiming | None = None, *,
                 name: str | None = None, seed: int = 0) -> None:
        super().__init__(address, timing, name=name, seed=seed)
        self.register = check_count("register", register, 0, 255)

    def install(self, target: Any) -> RegisterFault:
        super().install(target)
        assert self.bus is not None
        wrapper = self.bus.devices[self.address]
        if not isinstance(wrapper, FaultedI2CTarget) or wrapper.chip is None:
            self.remove()
            raise ConfigError("address", self.address,
                              "the address of a register chip's IIC port (chip and pointer)")
        return self

    def parameters(self) -> dict[str, Any]:
        return {"address": self.address, "register": self.register}


class RegisterNack(RegisterFault):
    """Accesses of the register are refused (see the module docstring); one hit per message."""

    kind = "register.nack"
    unit = "access"

    def write_limit(self, target: FaultedI2CTarget, data: bytes,
                    registers: list[int] | None) -> int:
        if registers and self.register in registers and self.hits(target.now_ns):
            self.injected += 1
            return registers.index(self.register)
        return len(data)

    def after_read(self, target: FaultedI2CTarget, data: bytes,
                   registers: list[int] | None) -> bytes:
        if registers and self.register in registers and self.hits(target.now_ns):
            self.injected += 1
            first = registers.index(self.register)
            return data[:first] + b"\xff" * (len(data) - first)
        return data


class RegisterStuck(RegisterFault):
    """Reads of the register give ``value``; ``value=None``: the value read first in each
    window, for the rest of it (the register stops updating). One count per window."""

    kind = "register.stuck"
    per_window = True
    unit = "window"

    def __init__(self, address: int, register: int, *, value: int | None = None,
                 timing: FaultTiming | None = None, name: str | None = None,
                 seed: int = 0) -> None:
        super().__init__(address, register, timing, name=name, seed=seed)
        if value is not None:
            check_count("value", value, 0, 255)
        self.value = value
        self._held: dict[int, int] = {}
        self._window = -1

    def parameters(self) -> dict[str, Any]:
        return {"address": self.address, "register": self.register, "value": self.value}

    def _stuck(self, now_ns: int) -> bool:
        index = self.timing.window_of(now_ns)
        if index is None or not self.window_happens(index):
            return False
        if index != self._window:
            self._window = index
            self._held = {}
            self.injected += 1
        return True

    def stuck_registers(self, target: FaultedI2CTarget) -> tuple[int, ...]:
        return (self.register,)

    def after_read(self, target: FaultedI2CTarget, data: bytes,
                   registers: list[int] | None) -> bytes:
        if not registers:
            return data
        stuck = self.stuck_registers(target)
        if not any(r in stuck for r in registers) or not self._stuck(target.now_ns):
            return data
        out = bytearray(data)
        held = self._held
        for i, register in enumerate(registers):
            if register in stuck:
                if self.value is not None:
                    out[i] = self.value
                else:
                    out[i] = held.setdefault(register, out[i])
        return bytes(out)


class RegisterGarbage(RegisterFault):
    """Each read byte of the register is replaced by a random byte (one count per byte)."""

    kind = "register.garbage"
    unit = "byte"

    def after_read(self, target: FaultedI2CTarget, data: bytes,
                   registers: list[int] | None) -> bytes:
        if not registers or self.register not in registers:
            return data
        out = bytearray(data)
        for i, register in enumerate(registers):
            if register == self.register and self.hits(target.now_ns):
                self.injected += 1
                out[i] = self.random_byte()
        return bytes(out)


class RegisterDelay(RegisterFault):
    """The chip holds SCL low for ``stretch_us`` on each message that touches the register
    (writes and reads; the master's timeout applies as for ``ClockStretch``)."""

    kind = "register.delay"
    unit = "access"

    def __init__(self, address: int, register: int, *, stretch_us: float = 1000.0,
                 timing: FaultTiming | None = None, name: str | None = None,
                 seed: int = 0) -> None:
        super().__init__(address, register, timing, name=name, seed=seed)
        self.stretch_us = check_stretch(stretch_us)

    def parameters(self) -> dict[str, Any]:
        return {"address": self.address, "register": self.register,
                "stretch_us": self.stretch_us}

    def _maybe_stretch(self, target: FaultedI2CTarget, registers: list[int] | None) -> None:
        if registers and self.register in registers and self.hits(target.now_ns):
            self.injected += 1
            target.bus.stretch(round(self.stretch_us * 1000))

    def write_limit(self, target: FaultedI2CTarget, data: bytes,
                    registers: list[int] | None) -> int:
        self._maybe_stretch(target, registers)
        return len(data)

    def before_read(self, target: FaultedI2CTarget, registers: list[int] | None) -> None:
        self._maybe_stretch(target, registers)


class StuckOutput(RegisterStuck):
    """The sensor's output (data) registers stop updating: each window they read ``value``
    (every byte), or by default what each showed at its first read in the window.

    Hardware: a hung signal chain or a data path that no longer latches; the status bits still
    say new data, the numbers never change. One count per window.
    """

    kind = "sensor.stuck"
    layer = "sensor"

    def __init__(self, address: int, *, value: int | None = None,
                 timing: FaultTiming | None = None, name: str | None = None,
                 seed: int = 0) -> None:
        super().__init__(address, 0, value=value, timing=timing, name=name, seed=seed)

    def install(self, target: Any) -> StuckOutput:
        super().install(target)
        assert self.bus is not None
        chip = self.bus.devices[self.address].chip  # type: ignore[union-attr]
        if not chip.output_registers:
            self.remove()
            raise ConfigError("address", self.address,
                              "the address of a sensor with declared output registers")
        return self

    def parameters(self) -> dict[str, Any]:
        return {"address": self.address, "value": self.value}

    def stuck_registers(self, target: FaultedI2CTarget) -> tuple[int, ...]:
        assert target.chip is not None
        return target.chip.output_registers
