"""Speed of the L3G4200D's hot paths (pytest-benchmark; run with --benchmark-enable -m benchmark).

Target: a six-byte data read through ``bus.write_read`` including the chip's catch-up
with virtual time, <= 5 us median.
"""

from __future__ import annotations

import pytest

from .test_l3g4200d_rig import make_rig

pytestmark = pytest.mark.benchmark


@pytest.mark.parametrize(("ctrl1", "ctrl5"), [(0x0F, 0x00), (0xFF, 0x12)],
                         ids=["100Hz-LPF1", "800Hz-HPF-LPF2"])
def test_six_byte_data_read(benchmark, ctrl1: int, ctrl5: int) -> None:
    rig = make_rig(3, hz=400_000, turn_on_ms=0.0)
    rig.chip.set_constant_input((0.1, -0.2, 1.5))
    rig.write(0x21, 0x24)
    rig.write(0x24, ctrl5)
    rig.power_on(ctrl1)
    bus, address, command = rig.bus, rig.address, bytes([0xA8])
    data = benchmark(bus.write_read, address, command, 6)
    assert len(data) == 6


def test_fifo_stream_drain(benchmark) -> None:
    """Drain 32 entries in one burst after 32 new samples (800 Hz, stream mode)."""
    rig = make_rig(3, hz=400_000, turn_on_ms=0.0)
    rig.chip.set_constant_input((0.1, -0.2, 1.5))
    rig.write(0x24, 0x40)
    rig.write(0x2E, 0x40)
    rig.power_on(0xFF)
    bus, address, command = rig.bus, rig.address, bytes([0xA8])
    period = rig.period_ns

    def drain() -> bytes:
        rig.clock.advance(32 * period)
        return bus.write_read(address, command, 192)

    assert len(benchmark(drain)) == 192


def test_one_second_of_samples(benchmark) -> None:
    """Sample production: one second at 800 Hz, noise and both filters, read every 10 ms."""
    rig = make_rig(3, hz=400_000, turn_on_ms=0.0)
    rig.chip.set_constant_input((0.1, -0.2, 1.5))
    rig.write(0x21, 0x24)
    rig.write(0x24, 0x12)
    rig.power_on(0xFF)
    chip, clock = rig.chip, rig.clock

    def second() -> None:
        for _ in range(100):
            clock.advance(10_000_000)
            chip.read_block(0x28, 6, True)

    benchmark(second)
