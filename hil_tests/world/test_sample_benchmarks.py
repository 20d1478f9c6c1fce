"""Speed of the sensors' sample generation: the world's truth and each chip's catch-up.

Run with ``python -m pytest hil_tests/world/test_sample_benchmarks.py --benchmark-enable -m
benchmark``. The whole chain's budget is 100 us per 10 ms frame (``test_bench_chain.py``);
these are the parts that make the samples: one input of the turntable world per sample, and one
5 ms catch-up of each chip of the booted paper chain (two of them per frame) with the six
one-register data reads that follow it.
"""

from __future__ import annotations

import pytest

from emulator.clock import VirtualClock
from emulator.motion import turntable
from emulator.world import QUANTITIES, World
from hil.chain import build_chain

pytestmark = pytest.mark.benchmark

SAMPLES_PER_ROUND = 100
STEP_NS = 5_000_000  # half the paper's 10 ms frame: the firmware reads each chip twice a frame
DATA_REGISTERS = {"l3g4200d": 0x28, "adxl345": 0x32, "hmc5883l": 0x03}


@pytest.mark.parametrize("quantity", QUANTITIES)
def test_world_input_per_sample(benchmark, quantity):
    world = World(VirtualClock())
    world.set_motion(turntable())
    at = world.source(quantity).at
    seen = []

    def samples():
        seen.append([at(i * 2_500_000) for i in range(SAMPLES_PER_ROUND)])

    benchmark(samples)
    assert len({v for round_ in seen for v in round_}) == SAMPLES_PER_ROUND  # all distinct


@pytest.fixture(scope="module")
def chain():
    chain = build_chain(0)
    chain.rig.world.set_motion(turntable())
    for _ in range(50):
        chain.frame()
    return chain


@pytest.mark.parametrize("name", sorted(DATA_REGISTERS))
def test_chip_catch_up_and_data_read(benchmark, chain, name):
    chip = chain.rig.chips[name]
    clock = chain.rig.clock
    first = DATA_REGISTERS[name]
    data = []

    def catch_up_and_read():
        clock.advance(STEP_NS)
        chip.sync()
        data.append(bytes(chip.read_block(a, 1, True)[0][0] for a in range(first, first + 6)))
        chip.end_access()

    benchmark(catch_up_and_read)
    for _ in range(4):  # 20 ms more: a new result of even the slowest chip (75 Hz)
        catch_up_and_read()
    assert len(set(data)) > 1  # the turntable moves: new samples reach the data registers
