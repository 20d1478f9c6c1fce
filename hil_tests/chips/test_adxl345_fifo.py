"""ADXL345 FIFO in bypass, FIFO, stream and trigger modes (adxl345.md 5.1-5.4)."""

from __future__ import annotations

import struct

import numpy as np
import pytest

from emulator.chips.adxl345 import ADXL345
from emulator.clock import VirtualClock

from .test_adxl345_support import G

PERIOD = 10_000_000  # 100 Hz
TURN_ON = 1_100_000


class Ramp:
    """Input whose Y axis counts samples: sample n reads Y = n (256 LSB/g, full resolution)."""

    def __init__(self, start_ns: int) -> None:
        self.start = start_ns + TURN_ON
        self.step_ns: int | None = None  # X jumps to 2 g from this time on

    def __call__(self, t_ns: int) -> tuple[float, float, float]:
        n = (t_ns - self.start) / PERIOD - 1
        x = 2.0 if self.step_ns is not None and t_ns >= self.step_ns else 0.0
        return (x * G, n / 256 * G, G)


def fifo_chip(fifo_ctl: int):
    clock = VirtualClock()
    chip = ADXL345(clock, rng=np.random.default_rng(0), ideal=True)
    ramp = Ramp(clock.now_ns)
    chip.connect_input(ramp)
    chip.write_register(0x31, 0x0B)
    chip.write_register(0x38, fifo_ctl)
    chip.write_register(0x2D, 0x08)
    return clock, chip, ramp


def after_samples(clock, n: int) -> None:
    clock.advance_to(TURN_ON + n * PERIOD)


def pop_y(chip) -> int:
    return struct.unpack("<hhh", chip.read_block(0x32, 6, True)[0])[1]


def entries(chip) -> int:
    return chip.read_register(0x39) & 0x3F


def source(chip) -> int:
    return chip.read_register(0x30)


def test_bypass_keeps_the_fifo_empty_and_shows_the_newest_sample():
    clock, chip, _ = fifo_chip(0x00)
    after_samples(clock, 5)
    assert entries(chip) == 0
    assert source(chip) & 0x01  # overrun: unread samples were overwritten (5.4)
    assert pop_y(chip) == 4
    assert not source(chip) & 0x81  # reading the data cleared DATA_READY and overrun
    assert pop_y(chip) == 4


def test_bypass_overrun_needs_an_unread_sample_overwritten():
    clock, chip, _ = fifo_chip(0x00)
    after_samples(clock, 1)
    assert source(chip) & 0x81 == 0x80
    pop_y(chip)
    after_samples(clock, 2)
    assert source(chip) & 0x81 == 0x80


def test_fifo_mode_stops_when_full_and_33_samples_can_be_read():
    clock, chip, _ = fifo_chip(0x40 | 20)
    after_samples(clock, 40)
    assert entries(chip) == 32
    assert source(chip) & 0x83 == 0x83  # DATA_READY, watermark, overrun
    ys = [pop_y(chip) for _ in range(33)]
    assert ys == list(range(33))  # the first 32 plus the one in the output stage (5.3)
    assert entries(chip) == 0
    assert source(chip) & 0x83 == 0x00
    assert pop_y(chip) == 32  # empty: the last value again, no pop
    after_samples(clock, 41)
    assert entries(chip) == 1 and pop_y(chip) == 40  # collecting resumed with new samples


def test_stream_mode_keeps_the_newest_32():
    clock, chip, _ = fifo_chip(0x80 | 31)
    after_samples(clock, 40)
    assert entries(chip) == 32
    assert source(chip) & 0x01
    assert pop_y(chip) == 8
    assert not source(chip) & 0x01  # a pop clears overrun (5.4)
    assert [pop_y(chip) for _ in range(31)] == list(range(9, 40))


def test_watermark_is_a_level_of_entries():
    clock, chip, _ = fifo_chip(0x80 | 10)
    after_samples(clock, 9)
    assert not source(chip) & 0x02
    after_samples(clock, 10)
    assert source(chip) & 0x02
    after_samples(clock, 14)
    assert source(chip) & 0x02 and entries(chip) == 14
    for _ in range(4):
        pop_y(chip)
    assert source(chip) & 0x02  # 10 entries left: still at the watermark
    pop_y(chip)
    assert not source(chip) & 0x02


@pytest.mark.parametrize("mode", [0x00, 0x40, 0x80, 0xC0])
def test_samples_zero_sets_watermark_in_every_mode(mode):
    clock, chip, _ = fifo_chip(mode)
    assert source(chip) & 0x02
    after_samples(clock, 3)
    assert source(chip) & 0x02


def test_six_byte_read_pops_one_and_per_axis_reads_pop_three():
    clock, chip, _ = fifo_chip(0x80)
    after_samples(clock, 10)
    pop_y(chip)
    assert entries(chip) == 9
    x = chip.read_block(0x32, 2, True)[0]
    chip.end_access()
    y = chip.read_block(0x34, 2, True)[0]
    chip.end_access()
    chip.read_block(0x36, 2, True)
    chip.end_access()
    assert entries(chip) == 6  # three 2-byte reads = three pops, mixing samples (8.1.5)
    assert struct.unpack("<h", y)[0] == 2 and struct.unpack("<h", x)[0] == 0
    chip.read_register(0x32)  # a single byte pops a whole entry (5.3)
    assert entries(chip) == 5


def test_data_ready_in_fifo_modes_means_data_waiting():
    clock, chip, _ = fifo_chip(0x80)
    after_samples(clock, 3)
    for _ in range(2):
        pop_y(chip)
        assert source(chip) & 0x80
    pop_y(chip)
    assert not source(chip) & 0x80


def test_standby_keeps_the_fifo_and_bypass_empties_it():
    clock, chip, _ = fifo_chip(0x40)
    after_samples(clock, 6)
    chip.write_register(0x2D, 0x00)
    clock.advance(1_000_000_000)
    assert entries(chip) == 6
    chip.write_register(0x38, 0x00)
    assert entries(chip) == 0


def trigger_chip(samples: int = 5):
    clock, chip, ramp = fifo_chip(0x00)
    chip.write_register(0x24, 16)  # THRESH_ACT 1 g
    chip.write_register(0x27, 0x40)  # activity on X, dc
    chip.write_register(0x2F, 0x00)  # all sources to INT1
    chip.write_register(0x2E, 0x10)  # activity interrupt
    chip.write_register(0x38, 0xC0 | samples)  # trigger mode, INT1
    return clock, chip, ramp


def test_trigger_mode_keeps_samples_before_the_trigger_then_fills():
    clock, chip, ramp = trigger_chip(samples=5)
    after_samples(clock, 20)
    assert entries(chip) == 20 and not chip.read_register(0x39) & 0x80
    ramp.step_ns = clock.now_ns  # an activity event from now on
    clock.advance(PERIOD // 2)
    status = chip.read_register(0x39)
    assert status & 0x80  # FIFO_TRIG (2.3)
    assert status & 0x3F == 5  # the last 5 entries from before the trigger (5.2)
    clock.advance(60 * PERIOD)
    assert entries(chip) == 32  # then FIFO mode: collect until full and stop
    ys = [pop_y(chip) for _ in range(33)]
    assert ys == list(range(15, 48))


def test_trigger_fires_once_until_rearmed_through_bypass():
    clock, chip, ramp = trigger_chip(samples=3)
    after_samples(clock, 10)
    ramp.step_ns = clock.now_ns
    clock.advance(PERIOD)
    assert chip.read_register(0x39) == 0x80 | 3 + 1
    chip.read_register(0x30)  # clear the activity interrupt: it latches again at once
    clock.advance(5 * PERIOD)
    assert entries(chip) == 3 + 1 + 5  # no second trigger discarding entries
    chip.write_register(0x38, 0x00)  # bypass: empties the FIFO, clears FIFO_TRIG
    assert chip.read_register(0x39) == 0x00
    chip.write_register(0x38, 0xC3)  # re-armed: the pending activity triggers again
    assert chip.read_register(0x39) == 0x80
