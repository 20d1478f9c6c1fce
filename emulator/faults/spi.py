"""SPI faults on one chip select: bits that flip on the wires, a MISO line nobody drives.

The faults sit in a :class:`FaultedSPITarget` put on the chip select in place of the device
(``SPIBus.replace_device``); the last one removed puts the device back.

* :class:`SPIBitErrors`: ``bits`` random bits of an exchange inverted on MISO (what the master
  reads) or MOSI (what the device receives: a command or a value it then acts on).
* :class:`FloatingMISO`: in each window MISO is not driven (a cracked joint, SDO left
  floating): the master reads the pull-up, 0xFF; the device still receives MOSI.
"""

from __future__ import annotations

from typing import Any

from ..errors import ConfigError, check_choice
from ..spi import SPIBus, SPITarget
from .base import Fault
from .i2c import check_count, flip_bits
from .timing import FaultTiming


class FaultedSPITarget:
    """A device behind its chip select's faults."""

    def __init__(self, bus: SPIBus, cs: int, inner: SPITarget) -> None:
        self.bus = bus
        self.cs = cs
        self.inner = inner
        self.faults: list[SPIFault] = []

    def spi_select(self) -> None:
        self.inner.spi_select()

    def spi_exchange(self, data: bytes) -> bytes:
        now = self.bus.clock.now_ns
        for fault in self.faults:
            data = fault.mosi(now, data)
        out = bytes(self.inner.spi_exchange(data))
        for fault in self.faults:
            out = fault.miso(now, out)
        return out

    def spi_deselect(self) -> None:
        self.inner.spi_deselect()


class SPIFault(Fault):
    """A fault on chip select ``cs`` of the SPI bus it is installed on."""

    layer = "spi"

    def __init__(self, cs: int, timing: FaultTiming | None = None, *, name: str | None = None,
                 seed: int = 0) -> None:
        super().__init__(timing, name=name, seed=seed)
        self.cs = check_count("cs", cs, 0, 255)
        self.bus: SPIBus | None = None

    def parameters(self) -> dict[str, Any]:
        return {"cs": self.cs}

    def install(self, target: SPIBus) -> SPIFault:
        if not isinstance(target, SPIBus):
            raise ConfigError("target", target, "an emulator.spi.SPIBus")
        device = target.attached(self.cs)
        self._installing(f"{target.name} cs{self.cs}")
        if not isinstance(device, FaultedSPITarget):
            device = FaultedSPITarget(target, self.cs, device)
            target.replace_device(self.cs, device)
        device.faults.append(self)
        self.bus = target
        return self

    def remove(self) -> None:
        bus = self.bus
        if bus is None or not self.installed:
            return
        wrapper = bus.attached(self.cs)
        if isinstance(wrapper, FaultedSPITarget):
            wrapper.faults.remove(self)
            if not wrapper.faults:
                bus.replace_device(self.cs, wrapper.inner)
        self.installed = False
        self.bus = None

    def mosi(self, now_ns: int, data: bytes) -> bytes:
        return data

    def miso(self, now_ns: int, data: bytes) -> bytes:
        return data


class SPIBitErrors(SPIFault):
    """``bits`` random bits of an exchange inverted on ``line`` (one count per exchange)."""

    kind = "spi.bit_errors"
    unit = "exchange"

    def __init__(self, cs: int, line: str = "miso", bits: int = 1,
                 timing: FaultTiming | None = None, *, name: str | None = None,
                 seed: int = 0) -> None:
        super().__init__(cs, timing, name=name, seed=seed)
        check_choice("line", line, ("miso", "mosi"))
        self.line = line
        self.bits = check_count("bits", bits, 1, 64)

    def parameters(self) -> dict[str, Any]:
        return {"cs": self.cs, "line": self.line, "bits": self.bits}

    def _corrupt(self, now_ns: int, data: bytes) -> bytes:
        if data and self.hits(now_ns):
            self.injected += 1
            return flip_bits(data, self, self.bits)
        return data

    def mosi(self, now_ns: int, data: bytes) -> bytes:
        return self._corrupt(now_ns, data) if self.line == "mosi" else data

    def miso(self, now_ns: int, data: bytes) -> bytes:
        return self._corrupt(now_ns, data) if self.line == "miso" else data


class FloatingMISO(SPIFault):
    """MISO reads 0xFF in each window (one count per exchange it blanked)."""

    kind = "spi.floating_miso"
    per_window = True
    unit = "exchange"

    def miso(self, now_ns: int, data: bytes) -> bytes:
        if data and self.active_at(now_ns):
            self.injected += 1
            return b"\xff" * len(data)
        return data
