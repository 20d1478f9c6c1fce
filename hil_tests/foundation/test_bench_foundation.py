"""Speed of the foundation's hot paths (run with --benchmark-enable or `uavhil bench`)."""

import pytest

from emulator.chips.base import I2CRegisterPort, RegisterChip
from emulator.clock import VirtualClock
from emulator.i2c import I2CBus, I2CTiming
from emulator.regmap import Register, RegisterMap


class SixByteChip(RegisterChip):
    """A register chip with a data block at 0x32..0x37 read through a block fast path."""

    part = "bench"
    register_map = RegisterMap("bench", [Register(a, f"R{a:02X}", a) for a in range(0x40)], 0x40)

    def read_block(self, addr, length, increment):
        self.sync()
        values = self.regs.values
        return bytes(values[addr:addr + length]), addr + length


@pytest.mark.benchmark(group="foundation")
def test_bench_hal_six_byte_read(benchmark):
    clock = VirtualClock()
    bus = I2CBus(clock, I2CTiming.hardware(400_000))
    bus.attach(0x53, I2CRegisterPort(SixByteChip(clock), 0x53))
    result = benchmark(bus.write_read, 0x53, b"\x32", 6)
    assert result == bytes(range(0x32, 0x38))


@pytest.mark.benchmark(group="foundation")
def test_bench_clock_advance_without_due_events(benchmark):
    clock = VirtualClock()
    clock.schedule_at(10**15, lambda: None)
    benchmark(clock.advance, 1000)
    assert clock.pending == 1
