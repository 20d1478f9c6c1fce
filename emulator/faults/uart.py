"""UART line faults on the bytes arriving at a port, each byte decided at its own stop bit.

* :class:`FramingErrors`: the byte's stop bit is read as 0 (a glitch, a baud mismatch for one
  byte). The port counts it in ``framing_errors``; the byte is delivered as 0x00, which is what
  a Linux tty in raw mode hands a reader for a byte with a framing error (no IGNPAR, no PARMRK).
* :class:`DroppedBytes`: the byte never arrives (lost in a receive overrun or a line dropout).
* :class:`CorruptedBytes`: ``bits`` bits of the byte arrive inverted (noise, no parity to see it).

Install on the *receiving* port: ``rig.pc_port`` for the ground station's line to the PC.
"""

from __future__ import annotations

from typing import Any

from ..errors import ConfigError
from ..uart import UART
from .base import Fault
from .i2c import check_count, flip_bits
from .timing import FaultTiming


class UARTFault(Fault):
    """A fault of the line into the port it is installed on; one count per byte hit."""

    layer = "uart"
    unit = "byte"

    def __init__(self, timing: FaultTiming | None = None, *, name: str | None = None,
                 seed: int = 0) -> None:
        super().__init__(timing, name=name, seed=seed)
        self.port: UART | None = None

    def install(self, target: UART) -> UARTFault:
        if not isinstance(target, UART):
            raise ConfigError("target", target, "an emulator.uart.UART (the receiving port)")
        self._installing(target.name)
        target.add_rx_fault(self)
        self.port = target
        return self

    def remove(self) -> None:
        if self.port is None or not self.installed:
            return
        self.port.remove_rx_fault(self)
        self.installed = False
        self.port = None

    def on_receive(self, uart: UART, start_ps: int, step_ps: int,
                   arriving: list[tuple[int, int]]) -> list[tuple[int, int]]:
        out = []
        for i, byte in arriving:
            if self.hits((start_ps + (i + 1) * step_ps) // 1000):
                self.injected += 1
                changed = self.change(uart, byte)
                if changed is not None:
                    out.append((i, changed))
            else:
                out.append((i, byte))
        return out

    def change(self, uart: UART, byte: int) -> int | None:
        """What arrives instead of ``byte`` (None: nothing)."""
        raise NotImplementedError


class FramingErrors(UARTFault):
    kind = "uart.framing"

    def change(self, uart: UART, byte: int) -> int | None:
        uart.framing_errors += 1
        return 0x00


class DroppedBytes(UARTFault):
    kind = "uart.drop"

    def change(self, uart: UART, byte: int) -> int | None:
        return None


class CorruptedBytes(UARTFault):
    kind = "uart.corrupt"

    def __init__(self, bits: int = 1, timing: FaultTiming | None = None, *,
                 name: str | None = None, seed: int = 0) -> None:
        super().__init__(timing, name=name, seed=seed)
        self.bits = check_count("bits", bits, 1, 8)

    def parameters(self) -> dict[str, Any]:
        return {"bits": self.bits}

    def change(self, uart: UART, byte: int) -> int | None:
        return flip_bits(bytes((byte,)), self, self.bits)[0]
