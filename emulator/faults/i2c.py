"""IIC faults: what a marginal bus or a misbehaving device does to the master's transactions.

Device faults act at one address through a :class:`FaultedI2CTarget` put in the device's place
on the bus (the first fault at an address puts it there, the last one removed puts the device
back), so a bus without faults runs exactly its own code. Every installed fault is also listed in
``I2CBus.faults``, which sends :meth:`~emulator.i2c.I2CBus.write_read` through the full path.

* :class:`AddressNack`: the device does not acknowledge its address.
* :class:`ByteNack`: the device NACKs the byte at a given position of a write.
* :class:`ReadBitErrors`: bits of the data the master reads arrive flipped.
* :class:`ClockStretch`: the device holds SCL low before it sends read data; past the master's
  ``timeout_us`` the transaction is abandoned (``BusTimeoutError``).
* :class:`StuckSDA`: a device left in the middle of a byte holds SDA low; every transaction loses
  arbitration until the firmware runs :meth:`~emulator.i2c.I2CBus.recover`.
"""

from __future__ import annotations

from typing import Any

from ..chips.base import RegisterChip
from ..errors import ConfigError, check_choice
from ..i2c import I2CBus, I2CTarget, check_address
from .base import Fault
from .timing import FaultTiming


def check_bus(bus: object) -> I2CBus:
    if not isinstance(bus, I2CBus):
        raise ConfigError("target", bus, "an emulator.i2c.I2CBus")
    return bus


def check_count(argument: str, value: object, low: int, high: int) -> int:
    if not isinstance(value, int) or isinstance(value, bool) or not low <= value <= high:
        raise ConfigError(argument, value, f"an integer from {low} to {high}")
    return value


def flip_bits(data: bytes, fault: Fault, bits: int) -> bytes:
    """``data`` with ``bits`` distinct bit positions, drawn by ``fault``, inverted (all of them
    when ``data`` has fewer)."""
    word = bytearray(data)
    nbits = 8 * len(word)
    positions: set[int] = set()
    while len(positions) < min(bits, nbits):
        position = fault.random_bit(nbits)
        if position not in positions:
            positions.add(position)
            word[position >> 3] ^= 0x80 >> (position & 7)
    return bytes(word)


class FaultedI2CTarget:
    """A device with faults in front of it: every phase passes the faults, then the device.

    For a register chip's port it also works out which register each byte of a transfer
    touches (from the chip's own sub-address and pointer rules), for register faults.
    """

    def __init__(self, bus: I2CBus, address: int, inner: I2CTarget) -> None:
        self.bus = bus
        self.address = address
        self.inner = inner
        self.faults: list[DeviceFault] = []
        chip = getattr(inner, "chip", None)
        registers = isinstance(chip, RegisterChip) and hasattr(inner, "pointer")
        self.chip: RegisterChip | None = chip if registers else None
        self._expect_pointer = False

    @property
    def now_ns(self) -> int:
        return self.bus.clock.now_ns

    def i2c_start(self, read: bool) -> bool:
        for fault in self.faults:
            if not fault.address_acked(self, read):
                return False
        acked = self.inner.i2c_start(read)
        self._expect_pointer = acked and not read
        return acked

    def i2c_write(self, data: bytes) -> int:
        registers = self._write_registers(data)
        self._expect_pointer = False
        limit = len(data)
        for fault in self.faults:
            limit = min(limit, fault.write_limit(self, data, registers))
        if limit == 0:
            return 0
        return min(self.inner.i2c_write(data[:limit]), limit)

    def i2c_read(self, length: int) -> bytes:
        registers = self._read_registers(length)
        for fault in self.faults:
            fault.before_read(self, registers)
        data = bytes(self.inner.i2c_read(length))
        for fault in self.faults:
            data = fault.after_read(self, data, registers)
        return data

    def i2c_stop(self) -> None:
        self.inner.i2c_stop()

    def _write_registers(self, data: bytes) -> list[int] | None:
        """The register each written byte touches (the pointer byte: the one it selects)."""
        chip = self.chip
        if chip is None or not data:
            return None
        if self._expect_pointer:
            register, increment = chip.i2c_subaddress(data[0])
            out = [register]
            count = len(data) - 1
        else:
            register, increment = self.inner.pointer, self.inner.increment  # type: ignore
            out = []
            count = len(data)
        for _ in range(count):
            out.append(register)
            register = chip.next_address(register, increment)
        return out

    def _read_registers(self, length: int) -> list[int] | None:
        chip = self.chip
        if chip is None:
            return None
        register, increment = self.inner.pointer, self.inner.increment  # type: ignore
        out = []
        for _ in range(length):
            out.append(register)
            register = chip.next_address(register, increment)
        return out


class DeviceFault(Fault):
    """A fault of the device at ``address`` (the hooks do nothing unless overridden)."""

    layer = "i2c"

    def __init__(self, address: int, timing: FaultTiming | None = None, *,
                 name: str | None = None, seed: int = 0) -> None:
        check_address(address)
        super().__init__(timing, name=name, seed=seed)
        self.address = address
        self.bus: I2CBus | None = None

    def install(self, target: I2CBus) -> DeviceFault:
        """Put the fault in front of the device at ``address`` on the bus ``target``."""
        bus = check_bus(target)
        device = bus.devices.get(self.address)
        if device is None:
            raise ConfigError("address", self.address,
                              f"an address with a device on {bus.name}: "
                              + ", ".join(f"0x{a:02X}" for a in sorted(bus.devices)))
        self._installing(f"{bus.name} 0x{self.address:02X}")
        if not isinstance(device, FaultedI2CTarget):
            device = FaultedI2CTarget(bus, self.address, device)
            bus.devices[self.address] = device
        device.faults.append(self)
        self.bus = bus
        bus.add_fault(self)
        return self

    def remove(self) -> None:
        bus = self.bus
        if bus is None or not self.installed:
            return
        wrapper = bus.devices.get(self.address)
        if isinstance(wrapper, FaultedI2CTarget):
            wrapper.faults.remove(self)
            if not wrapper.faults:
                bus.devices[self.address] = wrapper.inner
        bus.remove_fault(self)
        self.installed = False
        self.bus = None

    def parameters(self) -> dict[str, Any]:
        return {"address": self.address}

    # -- the phases (a fault overrides those it acts in) ----------------------------------------
    def on_transaction(self, bus: I2CBus) -> None:
        """Told of every transaction on the bus before it starts."""

    def address_acked(self, target: FaultedI2CTarget, read: bool) -> bool:
        return True

    def write_limit(self, target: FaultedI2CTarget, data: bytes,
                    registers: list[int] | None) -> int:
        """How many of ``data`` the device accepts before it NACKs one."""
        return len(data)

    def before_read(self, target: FaultedI2CTarget, registers: list[int] | None) -> None:
        """Before the device sends read data (a fault may stretch the clock here)."""

    def after_read(self, target: FaultedI2CTarget, data: bytes,
                   registers: list[int] | None) -> bytes:
        return data


class AddressNack(DeviceFault):
    """The device at ``address`` does not ACK its address (each hit: one NACKed address phase).

    Hardware: a device busy, in reset or absent answers nothing; SDA stays high on the ACK
    clock and the master reads NACK (errno EREMOTEIO on Linux).
    """

    kind = "i2c.nack_address"
    unit = "address phase"

    def address_acked(self, target: FaultedI2CTarget, read: bool) -> bool:
        if self.hits(target.now_ns):
            self.injected += 1
            return False
        return True


class ByteNack(DeviceFault):
    """The device NACKs byte ``byte`` of a write message (0: the first byte after the address,
    the register pointer of a register chip), so the master stops there. One hit per message.
    """

    kind = "i2c.nack_byte"
    unit = "write message"

    def __init__(self, address: int, *, byte: int = 0, timing: FaultTiming | None = None,
                 name: str | None = None, seed: int = 0) -> None:
        super().__init__(address, timing, name=name, seed=seed)
        self.byte = check_count("byte", byte, 0, 4095)

    def parameters(self) -> dict[str, Any]:
        return {"address": self.address, "byte": self.byte}

    def write_limit(self, target: FaultedI2CTarget, data: bytes,
                    registers: list[int] | None) -> int:
        if len(data) > self.byte and self.hits(target.now_ns):
            self.injected += 1
            return self.byte
        return len(data)


class ReadBitErrors(DeviceFault):
    """``bits`` distinct random bits of a read message's data arrive inverted (one hit per
    message).

    Hardware: a glitch on SDA while SCL is high, or a slow edge sampled wrong, on a long or
    noisy bus. Nothing on the bus tells the master; only a plausibility check or a CRC can.
    """

    kind = "i2c.read_bit_errors"
    unit = "read message"

    def __init__(self, address: int, *, bits: int = 1, timing: FaultTiming | None = None,
                 name: str | None = None, seed: int = 0) -> None:
        super().__init__(address, timing, name=name, seed=seed)
        self.bits = check_count("bits", bits, 1, 64)

    def parameters(self) -> dict[str, Any]:
        return {"address": self.address, "bits": self.bits}

    def after_read(self, target: FaultedI2CTarget, data: bytes,
                   registers: list[int] | None) -> bytes:
        if data and self.hits(target.now_ns):
            self.injected += 1
            return flip_bits(data, self, self.bits)
        return data


def check_stretch(stretch_us: object) -> float:
    ok = (isinstance(stretch_us, int | float) and not isinstance(stretch_us, bool)
          and 0 < stretch_us <= 10_000_000)
    if not ok:
        raise ConfigError("stretch_us", stretch_us, "a number of microseconds > 0 and <= 1e7")
    return float(stretch_us)


class ClockStretch(DeviceFault):
    """The device holds SCL low for ``stretch_us`` before it sends the data of a read message.

    The master waits (time passes) up to its ``timeout_us`` (``I2CBus.set_timeout``); beyond it
    the transaction is abandoned with ``BusTimeoutError`` (errno ETIMEDOUT), the timeout spent.
    One hit per read message.
    """

    kind = "i2c.clock_stretch"
    unit = "read message"

    def __init__(self, address: int, *, stretch_us: float = 1000.0,
                 timing: FaultTiming | None = None, name: str | None = None,
                 seed: int = 0) -> None:
        super().__init__(address, timing, name=name, seed=seed)
        self.stretch_us = check_stretch(stretch_us)

    def parameters(self) -> dict[str, Any]:
        return {"address": self.address, "stretch_us": self.stretch_us}

    def before_read(self, target: FaultedI2CTarget, registers: list[int] | None) -> None:
        if self.hits(target.now_ns):
            self.injected += 1
            target.bus.stretch(round(self.stretch_us * 1000))


class StuckSDA(Fault):
    """SDA held low from the start of each window: every transaction loses arbitration.

    Hardware: a slave interrupted in the middle of a byte it was sending (the master reset, a
    glitch on SCL) keeps driving a 0 and waits for clocks that never come. The nine-clock
    recovery (``I2CBus.recover``) lets it shift the byte out; the STOP after it frees the bus.
    With ``hold=True`` the cause lasts the whole window (a latched-up part): recovery frees the
    bus only once the window has ended. ``injected`` counts the times SDA got stuck;
    ``blocked`` the transactions that failed on it.
    """

    kind = "i2c.stuck_sda"
    layer = "i2c"
    per_window = True
    unit = "stuck episode"

    def __init__(self, timing: FaultTiming | None = None, *, hold: bool = False,
                 name: str | None = None, seed: int = 0) -> None:
        super().__init__(timing, name=name, seed=seed)
        check_choice("hold", hold, (False, True))
        self.hold = hold
        self.blocked = 0
        self.bus: I2CBus | None = None

    def parameters(self) -> dict[str, Any]:
        return {"hold": self.hold}

    def install(self, target: I2CBus) -> StuckSDA:
        bus = check_bus(target)
        self._installing(bus.name)
        self.bus = bus
        bus.add_fault(self)
        self.follow_windows(bus.clock, self._stick, self._cause_ends)
        return self

    def remove(self) -> None:
        bus = self.bus
        if bus is None or not self.installed:
            return
        self._stop_following()
        if bus.sda_holder is self:
            bus.release_sda()
        bus.remove_fault(self)
        self.installed = False
        self.bus = None

    def _stick(self, index: int) -> None:
        assert self.bus is not None
        self.injected += 1
        self.bus.hold_sda(self)

    def _cause_ends(self, index: int) -> None:
        """A held cause ends with the window; SDA stays low until the next recovery."""

    def on_transaction(self, bus: I2CBus) -> None:
        if bus.sda_holder is self:
            self.blocked += 1

    def releases_sda(self, bus: I2CBus) -> bool:
        return not self.hold or self.timing.window_of(bus.clock.now_ns) is None
