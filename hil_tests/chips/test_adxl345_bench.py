"""Speed of the firmware's six-byte data read on the emulated ADXL345 (target: 5 us median)."""

from __future__ import annotations

import pytest

from .test_adxl345_support import make_bench


@pytest.mark.benchmark(group="adxl345")
@pytest.mark.parametrize("fifo_ctl, bw_rate", [(0x00, 0x0A), (0x80, 0x0A), (0x80, 0x0D),
                                               (0x80, 0x0F)],
                         ids=["bypass-100Hz", "stream-100Hz", "stream-800Hz", "stream-3200Hz"])
def test_six_byte_data_read(benchmark, fifo_ctl, bw_rate):
    """400 kHz IIC. 800 Hz is the fastest rate the datasheet allows there (adxl345.md 1.4);
    at 3200 Hz (an SPI rate) most reads also compute the sample that arrived meanwhile."""
    bench = make_bench(seed=1)
    bench.measure(data_format=0x0B, bw_rate=bw_rate, fifo_ctl=fifo_ctl)
    bench.advance_ms(20)
    bus, address, reg = bench.bus, bench.address, bytes([0x32])
    data = benchmark(bus.write_read, address, reg, 6)
    assert len(data) == 6
