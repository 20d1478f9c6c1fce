"""ADXL345 interrupts: INT_ENABLE / INT_MAP / INT_SOURCE and the INT pins (adxl345.md 6.1)."""

from __future__ import annotations

import numpy as np
import pytest

from emulator.chips.adxl345 import ADXL345
from emulator.clock import VirtualClock
from emulator.errors import ConfigError
from emulator.gpio import Pin

from .test_adxl345_support import G

PERIOD = 10_000_000
TURN_ON = 1_100_000


def wired_chip(fifo_ctl: int = 0x00, data_format: int = 0x0B):
    clock = VirtualClock()
    chip = ADXL345(clock, rng=np.random.default_rng(2), ideal=True)
    chip.set_constant_input((0.0, 0.0, G))
    int1, int2 = Pin("INT1", clock), Pin("INT2", clock)
    chip.connect_pin("INT1", int1)
    chip.connect_pin("INT2", int2)
    chip.write_register(0x31, data_format)
    chip.write_register(0x38, fifo_ctl)
    return clock, chip, int1, int2


def test_status_bits_are_set_without_enable_but_pins_stay_quiet():
    clock, chip, int1, int2 = wired_chip(fifo_ctl=0x80 | 2)
    chip.write_register(0x2D, 0x08)
    clock.advance(TURN_ON + 40 * PERIOD)
    assert chip.read_register(0x30) & 0x83 == 0x83  # DATA_READY, watermark, overrun (6.1)
    assert (int1.value, int2.value) == (0, 0)


def test_data_ready_on_int1_until_the_data_are_read():
    clock, chip, int1, int2 = wired_chip()
    chip.write_register(0x2E, 0x80)
    chip.write_register(0x2D, 0x08)
    clock.advance(TURN_ON + PERIOD - 1)
    assert int1.value == 0
    clock.advance(1)
    assert (int1.value, int2.value) == (1, 0)
    chip.read_register(0x30)  # INT_SOURCE read does not release DATA_READY
    assert int1.value == 1
    chip.read_block(0x32, 6, True)
    assert int1.value == 0


def test_int_map_routes_to_int2_and_sources_on_a_pin_are_ored():
    clock, chip, int1, int2 = wired_chip(fifo_ctl=0x80 | 3)
    chip.write_register(0x2F, 0x82)  # DATA_READY and watermark to INT2
    chip.write_register(0x2E, 0x83)  # DATA_READY, watermark, overrun
    chip.write_register(0x2D, 0x08)
    clock.advance(TURN_ON + 33 * PERIOD)
    assert (int1.value, int2.value) == (1, 1)  # overrun on INT1
    for _ in range(30):
        chip.read_block(0x32, 6, True)
    assert chip.read_register(0x30) & 0x83 == 0x80  # 2 entries: below the watermark of 3
    assert (int1.value, int2.value) == (0, 1)  # overrun cleared by the pops; DATA_READY left
    for _ in range(2):
        chip.read_block(0x32, 6, True)
    assert (int1.value, int2.value) == (0, 0)


def test_int_invert_makes_both_pins_active_low():
    clock, chip, int1, int2 = wired_chip(data_format=0x2B)
    assert (int1.value, int2.value) == (1, 1)  # idle high
    chip.write_register(0x2F, 0x80)
    chip.write_register(0x2E, 0x80)
    chip.write_register(0x2D, 0x08)
    clock.advance(TURN_ON + PERIOD)
    assert (int1.value, int2.value) == (1, 0)


def test_reading_int_source_clears_only_the_latched_events():
    clock, chip, int1, _ = wired_chip()
    chip.write_register(0x28, 6)  # free fall below 375 mg ...
    chip.write_register(0x29, 1)  # ... for 5 ms
    chip.write_register(0x2E, 0x84)  # FREE_FALL and DATA_READY
    chip.set_constant_input((0.0, 0.0, 0.0))  # falling
    chip.write_register(0x2D, 0x08)
    clock.advance(TURN_ON + PERIOD)
    first = chip.read_register(0x30)
    assert first & 0x84 == 0x84
    chip.set_constant_input((0.0, 0.0, G))  # caught
    clock.advance(1_000_000)
    again = chip.read_register(0x30)
    assert again & 0x04 == 0 and again & 0x80  # FREE_FALL cleared by the read, DATA_READY kept
    assert int1.value == 1


def test_edges_arrive_at_the_sample_instants_when_someone_listens():
    clock, chip, int1, _ = wired_chip()
    rising = []

    def irq(pin, level):
        rising.append(clock.now_ns)
        chip.read_block(0x32, 6, True)  # the handler reads the sample, releasing INT1

    int1.on_edge(irq, "rising")
    chip.write_register(0x2E, 0x80)
    start = clock.now_ns
    chip.write_register(0x2D, 0x08)
    clock.advance(TURN_ON + 5 * PERIOD + PERIOD // 2)
    assert rising == [start + TURN_ON + k * PERIOD for k in range(1, 6)]


def test_a_polled_pin_schedules_nothing():
    clock, chip, int1, _ = wired_chip()
    chip.write_register(0x2E, 0x80)
    chip.write_register(0x2D, 0x08)
    assert clock.pending == 0
    clock.advance(TURN_ON + PERIOD)
    assert int1.value == 1


def test_unknown_pin_name_is_a_config_error():
    clock = VirtualClock()
    chip = ADXL345(clock)
    with pytest.raises(ConfigError, match="'INT1', 'INT2'"):
        chip.connect_pin("DRDY", Pin("x", clock))
