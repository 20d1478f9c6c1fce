"""Speed: a six-byte data read through the bus, the chip brought up to date (pytest-benchmark)."""

from __future__ import annotations

import pytest

from .test_hmc5883l_rig import Bench


@pytest.mark.benchmark
def test_six_byte_data_read(benchmark):
    bench = Bench(seed=1)
    bench.write(0x00, 0x18)  # 75 Hz continuous: new samples keep arriving
    bench.write(0x02, 0x00)
    bus, clock = bench.bus, bench.clock
    reg = bytes([0x03])

    def read() -> bytes:
        clock.advance(10_000)
        return bus.write_read(0x1E, reg, 6)

    data = benchmark(read)
    assert len(data) == 6
    assert bench.chip.mode == "continuous"


@pytest.mark.benchmark
def test_six_byte_data_read_without_time_passing(benchmark):
    bench = Bench(seed=1)
    bus = bench.bus
    reg = bytes([0x03])
    data = benchmark(bus.write_read, 0x1E, reg, 6)
    assert len(data) == 6
