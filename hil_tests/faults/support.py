"""A small register chip and a bus for the fault tests."""

from emulator.chips.base import I2CRegisterPort, RegisterChip
from emulator.clock import VirtualClock
from emulator.i2c import I2CBus, I2CTiming
from emulator.regmap import Access, Register, RegisterMap

ADDRESS = 0x2A
REGISTERS = [Register(0x00, "ID", 0xA5, Access.RO)] + [
    Register(a, f"R{a:02X}", a, Access.RW) for a in range(1, 0x10)]


class PlainChip(RegisterChip):
    """Sixteen registers: an ID at 0x00 (0xA5), then read/write registers holding their address."""

    part = "plain"
    register_map = RegisterMap("plain", REGISTERS, 0x10)
    identity_registers = (0x00,)


def bus_with_chip(hz: int = 100_000) -> tuple[VirtualClock, I2CBus, PlainChip]:
    clock = VirtualClock()
    bus = I2CBus(clock, I2CTiming.hardware(hz), name="test.i2c")
    chip = PlainChip(clock)
    bus.attach(ADDRESS, I2CRegisterPort(chip, ADDRESS))
    return clock, bus, chip
