"""Speed of the timing models (run with --benchmark-enable -m benchmark)."""

import pytest

from emulator.clock import VirtualClock
from emulator.mcu import MCU
from hil import costs
from hil.profiles import PAPER, BusConfig

from .helpers import TEST_ADDRESS, BlockChip, bus_mcu, line_master, transaction_bus


def _identity(x):
    return x


@pytest.mark.benchmark(group="mcu-run")
def test_bench_mcu_run_overhead(benchmark):
    """One Compute.run of a trivial routine: a dict look-up and a clock advance."""
    mcu = MCU(VirtualClock())
    mcu.set_costs(costs.cost_table(inv_sqrt="exact"))
    result = benchmark.pedantic(mcu.run, args=(costs.ATTITUDE, _identity, 1), iterations=1000,
                                rounds=200)
    assert result == 1


@pytest.mark.benchmark(group="mcu-run")
def test_bench_direct_call_baseline(benchmark):
    """The same routine called directly (the overhead of run is the difference)."""
    assert benchmark.pedantic(_identity, args=(1,), iterations=1000, rounds=200) == 1


@pytest.mark.benchmark(group="cost-table")
def test_bench_cost_table_cached(benchmark):
    """Building a profile's cost table once its code has been counted."""
    PAPER.cost_table()
    table = benchmark(PAPER.cost_table)
    assert costs.ATTITUDE in table


@pytest.mark.benchmark(group="six-byte-read")
@pytest.mark.parametrize("bus_config", [BusConfig("alientek"), BusConfig("gy80", loop_count=6)],
                         ids=["alientek", "gy80"])
def test_bench_transaction_level_six_byte_read(benchmark, bus_config):
    mcu = bus_mcu(bus_config)
    bus = transaction_bus(mcu, bus_config, {TEST_ADDRESS: BlockChip(mcu.clock)})
    assert len(benchmark(bus.write_read, TEST_ADDRESS, b"\x20", 6)) == 6


@pytest.mark.benchmark(group="six-byte-read")
@pytest.mark.parametrize("bus_config", [BusConfig("alientek"), BusConfig("gy80", loop_count=6)],
                         ids=["alientek", "gy80"])
def test_bench_line_level_six_byte_read(benchmark, bus_config):
    mcu = bus_mcu(bus_config)
    _, master = line_master(mcu, bus_config, {TEST_ADDRESS: BlockChip(mcu.clock)})
    assert len(benchmark(master.write_read, TEST_ADDRESS, b"\x20", 6)) == 6
