"""Shared pieces of the timing tests: a register chip, a mean filter, both IIC buses."""

from __future__ import annotations

from drivers.acquisition import mean_filter as mean_filter
from drivers.soft_i2c import DelayLoopI2C, DelayUsI2C
from emulator.chips.base import I2CRegisterPort, RegisterChip
from emulator.clock import VirtualClock
from emulator.i2c import I2CBus
from emulator.i2c_lines import I2CLines, LineCosts
from emulator.mcu import MCU
from emulator.regmap import Access, Register, RegisterMap
from hil.profiles import BusConfig

TEST_ADDRESS = 0x2A
DATA = 0x20
DATA_END = 0x25


class BlockChip(RegisterChip):
    """A small register chip with the rules real sensors have.

    ID (RO), eight RW configuration registers (0x01-0x08, 0x08 only its low nibble writable),
    STATUS (clear on read of bit 0), INT (write-1-to-clear), a six-byte data block 0x20-0x25
    whose pointer wraps back to 0x20 (like the HMC5883L's re-point rule) and whose contents
    advance once per finished transaction (like a FIFO pop at the end of an access).
    """

    part = "block-chip"
    i2c_address = TEST_ADDRESS
    register_map = RegisterMap("block-chip", [
        Register(0x00, "ID", 0xA5, Access.RO),
        *[Register(a, f"CFG{a}", a * 3) for a in range(0x01, 0x08)],
        Register(0x08, "CFG8", 0x00, Access.RW, writable=0x0F),
        Register(0x10, "STATUS", 0x81, Access.RO, clear_on_read=0x01),
        Register(0x11, "INT", 0x00, Access.RW, w1c=0xF0, writable=0x0F),
        *[Register(DATA + i, f"D{i}", 0, Access.RO) for i in range(6)],
    ], 0x30)

    def __init__(self, clock: VirtualClock) -> None:
        super().__init__(clock)
        self.pops = 0
        self._fill()

    def _fill(self) -> None:
        for i in range(6):
            self.regs.values[DATA + i] = (0x11 * (i + 1) + 7 * self.pops) & 0xFF

    def next_address(self, addr: int, increment: bool) -> int:
        if increment and addr == DATA_END:
            return DATA
        return super().next_address(addr, increment)

    def end_access(self) -> None:
        self.pops += 1
        self._fill()


def bus_mcu(bus: BusConfig, optimisation: str = "O2") -> MCU:
    """An MCU (STM32F103, 72 MHz) with the cost of the master's delay loop installed."""
    mcu = MCU(VirtualClock(), optimisation=optimisation)
    bus.install(mcu)
    return mcu


def ports(chips: dict) -> dict:
    """IIC front ends of register chips keyed by address."""
    return {address: I2CRegisterPort(chip, address) for address, chip in chips.items()}


def transaction_bus(mcu: MCU, bus: BusConfig, chips: dict) -> I2CBus:
    """The fast default: the transaction-level bus with the master's modelled timing."""
    return transaction_bus_with(mcu, bus, ports(chips))


def transaction_bus_with(mcu: MCU, bus: BusConfig, targets: dict) -> I2CBus:
    i2c = I2CBus(mcu.clock, bus.timing(mcu))
    for address, target in targets.items():
        i2c.attach(address, target)
    return i2c


def line_master(mcu: MCU, bus: BusConfig, chips: dict, **options):
    """The fidelity mode: the firmware's bit-bang master on two decoded lines."""
    return line_master_with(mcu, bus, ports(chips), **options)


def line_master_with(mcu: MCU, bus: BusConfig, targets: dict, **options):
    lines = I2CLines(mcu.clock, LineCosts.from_mcu(mcu))
    for address, target in targets.items():
        lines.attach(address, target)
    if bus.kind == "alientek":
        master = DelayUsI2C(lines.scl_line, lines.sda_line, mcu, **options)
    else:
        master = DelayLoopI2C(lines.scl_line, lines.sda_line, mcu, mcu, bus.loop_count,
                              **options)
    return lines, master
