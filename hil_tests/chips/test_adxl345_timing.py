"""ADXL345 sampling over virtual time: rates, turn-on, power modes (adxl345.md 4.1, 4.2, 4.6)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from emulator.chips.adxl345 import ADXL345
from emulator.chips.base import NoiseStream
from emulator.clock import VirtualClock

from .test_adxl345_support import G, period_ns

TURN_ON_NS = 1_100_000  # tau + 1.1 ms to the first sample (4.2)


def chip_at(code: int = 0x0A, *, fifo_ctl: int = 0x80, ideal: bool = True, seed: int = 1):
    clock = VirtualClock()
    chip = ADXL345(clock, rng=np.random.default_rng(seed), ideal=ideal)
    chip.set_constant_input((0.0, 0.0, G))
    chip.write_register(0x31, 0x0B)
    chip.write_register(0x2C, code)
    chip.write_register(0x38, fifo_ctl)
    return clock, chip


def entries(chip) -> int:
    return chip.read_register(0x39) & 0x3F


@pytest.mark.parametrize("code", range(16))
def test_n_samples_after_n_periods(code):
    clock, chip = chip_at(code)
    start = clock.now_ns
    chip.write_register(0x2D, 0x08)
    period = period_ns(code)
    assert chip.odr_hz == pytest.approx(3200 / 2 ** (15 - code), rel=1e-12)
    for n in (1, 2, 5, 20, 32):
        clock.advance_to(start + TURN_ON_NS + n * period - 1)
        assert entries(chip) == n - 1
        clock.advance(1)
        assert entries(chip) == n


def test_standby_takes_no_samples_and_keeps_data():
    clock, chip = chip_at(fifo_ctl=0x00)
    clock.advance(1_000_000_000)
    assert chip.read_register(0x30) & 0x80 == 0  # no DATA_READY in standby (4.6)
    assert bytes(chip.read_register(a) for a in range(0x32, 0x38)) == bytes(6)
    chip.write_register(0x2D, 0x08)
    clock.advance(50_000_000)
    chip.write_register(0x2D, 0x00)
    last = chip.regs.values[0x32:0x38]
    clock.advance(1_000_000_000)
    assert chip.regs.values[0x32:0x38] == last
    assert last[4:6] == [0x00, 0x01]  # +1 g at 256 LSB/g


def test_rate_change_while_measuring_takes_the_new_period_from_the_write():
    clock, chip = chip_at(0x0A)
    chip.write_register(0x2D, 0x08)
    clock.advance(TURN_ON_NS + 3 * period_ns(0x0A))
    assert entries(chip) == 3
    chip.write_register(0x2C, 0x0F)  # 3200 Hz
    t = clock.now_ns
    clock.advance_to(t + 10 * period_ns(0x0F))
    assert entries(chip) == 13


def test_low_power_keeps_the_rate():
    clock, chip = chip_at(0x1A)  # LOW_POWER, 100 Hz
    chip.write_register(0x2D, 0x08)
    clock.advance(TURN_ON_NS + 10 * period_ns(0x0A))
    assert entries(chip) == 10


@pytest.mark.parametrize("wakeup, hz", [(0, 8), (1, 4), (2, 2), (3, 1)])
def test_sleep_updates_data_at_the_wakeup_rate_without_fifo_or_data_ready(wakeup, hz):
    clock, chip = chip_at(0x0A, fifo_ctl=0x00)
    chip.write_register(0x2D, 0x0C | wakeup)  # measure + sleep
    clock.advance(TURN_ON_NS + round(1e9 / hz) - 1)
    assert chip.read_register(0x37) == 0x00  # no sample yet
    clock.advance(1)
    assert chip.read_register(0x37) == 0x01  # +1 g arrived in the data registers
    assert chip.read_register(0x30) & 0x80 == 0  # DATA_READY suppressed (4.6)
    chip.write_register(0x38, 0x80)  # stream
    clock.advance(3 * round(1e9 / hz))
    assert entries(chip) == 0  # no data into the FIFO while asleep


def test_wake_from_sleep_returns_to_the_odr_after_turn_on():
    clock, chip = chip_at(0x0A)
    chip.write_register(0x2D, 0x0C)
    clock.advance(1_000_000_000)
    chip.write_register(0x2D, 0x00)  # standby first, as the datasheet recommends
    chip.write_register(0x2D, 0x08)
    t = clock.now_ns
    clock.advance_to(t + TURN_ON_NS + 4 * period_ns(0x0A))
    assert entries(chip) == 4
    assert chip.misuse.messages() == []


def test_clearing_sleep_while_measuring_is_reported():
    _, chip = chip_at(0x0A)
    chip.write_register(0x2D, 0x0C)
    chip.write_register(0x2D, 0x08)
    assert any("standby first" in m for m in chip.misuse.messages())


def test_data_ready_follows_each_sample_in_bypass():
    clock, chip = chip_at(0x0A, fifo_ctl=0x00)
    chip.write_register(0x2D, 0x08)
    clock.advance(TURN_ON_NS + period_ns(0x0A) - 1)
    assert not chip.read_register(0x30) & 0x80
    clock.advance(1)
    assert chip.read_register(0x30) & 0x80
    assert chip.read_register(0x30) & 0x80  # reading INT_SOURCE does not clear it (6.1)
    chip.read_block(0x32, 6, True)
    assert not chip.read_register(0x30) & 0x80


def test_a_long_idle_span_is_cheap_and_keeps_the_newest_32():
    clock, chip = chip_at(0x0F, ideal=False)
    chip.write_register(0x2D, 0x08)
    clock.advance(600 * 1_000_000_000)  # ten minutes at 3200 Hz: 1.9 million samples
    assert entries(chip) == 32
    assert chip.read_register(0x30) & 0x01  # overrun


def test_output_does_not_depend_on_how_often_the_chip_is_synced():
    readings = []
    for step_ns in (None, 3_000_000, 10_000_000):
        clock, chip = chip_at(0x0D, ideal=False, seed=7)  # 800 Hz, stream
        chip.write_register(0x2D, 0x08)
        end = 250_000_000
        if step_ns is not None:
            while clock.now_ns + step_ns < end:
                clock.advance(step_ns)
                chip.sync()
        clock.advance_to(end)
        readings.append([bytes(chip.read_block(0x32, 6, True)[0]) for _ in range(32)])
    assert readings[0] == readings[1] == readings[2]


def test_a_new_input_applies_from_the_moment_it_is_set():
    clock, chip = chip_at(0x0A)
    chip.write_register(0x2D, 0x08)
    clock.advance(TURN_ON_NS + 5 * period_ns(0x0A))  # five samples due, none computed yet
    chip.set_constant_input((0.0, 0.0, -G))
    clock.advance(5 * period_ns(0x0A))
    z = [int.from_bytes(chip.read_block(0x32, 6, True)[0][4:6], "little", signed=True)
         for _ in range(10)]
    assert z == [256] * 5 + [-256] * 5


@given(steps=st.lists(st.tuples(st.booleans(), st.integers(0, 3000)), max_size=12),
       block=st.sampled_from([7, 30, 4096]))
def test_skipping_noise_equals_drawing_it(steps, block):
    drawn = NoiseStream(np.random.default_rng(9), block=block)
    skipped = NoiseStream(np.random.default_rng(9), block=block)
    for skip, count in steps:
        for _ in range(count):
            drawn.next3()
        if skip:
            skipped.skip3(count)
        else:
            for _ in range(count):
                skipped.next3()
        assert drawn.next3() == skipped.next3()
