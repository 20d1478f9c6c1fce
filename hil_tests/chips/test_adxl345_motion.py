"""ADXL345 activity, inactivity, free fall, tap, link and auto-sleep (adxl345.md 2.3, 4.6, 6)."""

from __future__ import annotations

import numpy as np
import pytest

from emulator.chips.adxl345 import ADXL345
from emulator.clock import VirtualClock

from .test_adxl345_support import G

MS = 1_000_000
PERIOD = 10 * MS  # 100 Hz
TURN_ON = 1_100_000
TICK = 312_500  # the undecimated evaluation: 3200 Hz
FIRST_SAMPLE = TURN_ON + PERIOD


class Profile:
    """Piecewise constant input in g: ``(start_ns, (x, y, z))`` segments."""

    def __init__(self, *segments: tuple[int, tuple[float, float, float]]) -> None:
        self.segments = sorted(segments)

    def __call__(self, t_ns: int) -> tuple[float, float, float]:
        value = (0.0, 0.0, 1.0)
        for start, g in self.segments:
            if t_ns >= start:
                value = g
        return (value[0] * G, value[1] * G, value[2] * G)


def motion_chip(profile: Profile, **registers: int):
    """Ideal chip with ``registers`` (name=value) written in standby, then measuring."""
    clock = VirtualClock()
    chip = ADXL345(clock, rng=np.random.default_rng(4), ideal=True)
    chip.connect_input(profile)
    chip.write_register(0x31, 0x0B)
    power = registers.pop("POWER_CTL", 0x08)
    for name, value in registers.items():
        chip.write_register(chip.register_map[name].addr, value)
    chip.write_register(0x2D, power)
    return clock, chip


def latched(chip, bit: int) -> bool:
    return bool(chip.read_register(0x30) & bit)


def peek_source(chip) -> int:
    chip.sync()
    return chip.regs.peek(0x30)


# -- activity ----------------------------------------------------------------------------------
ACT = {"THRESH_ACT": 8, "INT_ENABLE": 0x10}  # 0.5 g


def test_dc_activity_fires_within_a_tick_of_crossing():
    step = 200 * MS
    clock, chip = motion_chip(Profile((step, (0.6, 0, 1))), ACT_INACT_CTL=0x40, **ACT)
    clock.advance_to(step - 1)
    assert not peek_source(chip) & 0x10
    clock.advance_to(step + TICK)
    assert latched(chip, 0x10)
    assert chip.read_register(0x2B) == 0x40  # ACT_X is the source (2.3)


def test_activity_sees_a_spike_between_output_samples():
    spike = 150 * MS + 2 * MS
    clock, chip = motion_chip(Profile((spike, (1.0, 0, 1)), (spike + MS, (0, 0, 1))),
                              ACT_INACT_CTL=0x40, **ACT)
    clock.advance_to(300 * MS)
    assert latched(chip, 0x10)  # undecimated data: invisible at 100 Hz, seen anyway (6.2)


def test_below_threshold_is_no_activity():
    clock, chip = motion_chip(Profile((10 * MS, (0.45, 0, 1))), ACT_INACT_CTL=0x40, **ACT)
    clock.advance_to(500 * MS)
    assert not latched(chip, 0x10)


def test_ac_activity_compares_with_the_reference_at_the_start():
    clock, chip = motion_chip(Profile((300 * MS, (0, 0, 1.6))), ACT_INACT_CTL=0x90, **ACT)
    clock.advance_to(299 * MS)
    assert not latched(chip, 0x10)  # 1 g on Z is the reference, not activity
    clock.advance_to(301 * MS)
    assert latched(chip, 0x10)
    dc_clock, dc_chip = motion_chip(Profile(), ACT_INACT_CTL=0x10, **ACT)
    dc_clock.advance_to(FIRST_SAMPLE)
    assert latched(dc_chip, 0x10)  # dc: 1 g on Z is over 0.5 g


def test_activity_latches_again_while_it_lasts():
    clock, chip = motion_chip(Profile((0, (1.0, 0, 1))), ACT_INACT_CTL=0x40, **ACT)
    clock.advance_to(100 * MS)
    assert latched(chip, 0x10)
    clock.advance(TICK)
    assert latched(chip, 0x10)


# -- inactivity --------------------------------------------------------------------------------
INACT = {"THRESH_INACT": 4, "TIME_INACT": 2, "INT_ENABLE": 0x08}  # 0.25 g for 2 s


def test_dc_inactivity_after_time_inact_of_output_samples():
    clock, chip = motion_chip(Profile(), ACT_INACT_CTL=0x06, **INACT)  # X and Y
    clock.advance_to(FIRST_SAMPLE + 2_000 * MS - 1)
    assert not latched(chip, 0x08)
    clock.advance(1)
    assert latched(chip, 0x08)


def test_motion_restarts_the_inactivity_time():
    blip = 1_000 * MS + 5 * MS
    clock, chip = motion_chip(Profile((blip, (0.5, 0, 1)), (blip + 20 * MS, (0, 0, 1))),
                              ACT_INACT_CTL=0x06, **INACT)
    clock.advance_to(3_000 * MS)
    assert not latched(chip, 0x08)
    first_quiet = FIRST_SAMPLE + 102 * PERIOD  # first output sample after the blip
    clock.advance_to(first_quiet + 2_000 * MS)
    assert latched(chip, 0x08)


def test_inactivity_needs_all_enabled_axes_quiet():
    clock, chip = motion_chip(Profile(), ACT_INACT_CTL=0x07, **INACT)  # Z at 1 g, dc
    clock.advance_to(5_000 * MS)
    assert not latched(chip, 0x08)
    clock, chip = motion_chip(Profile(), ACT_INACT_CTL=0x0F, **INACT)  # ac: 1 g is reference
    clock.advance_to(FIRST_SAMPLE + 2_000 * MS)
    assert latched(chip, 0x08)


# -- free fall ---------------------------------------------------------------------------------
FF = {"THRESH_FF": 6, "TIME_FF": 20, "INT_ENABLE": 0x04}  # below 375 mg on all axes for 100 ms


def test_free_fall_after_time_ff():
    drop = 100 * MS
    clock, chip = motion_chip(Profile((drop, (0.1, -0.1, 0.2))), **FF)
    clock.advance_to(drop + 100 * MS - TICK)
    assert not peek_source(chip) & 0x04
    clock.advance(2 * TICK)
    assert latched(chip, 0x04)


def test_a_short_drop_is_no_free_fall():
    drop = 100 * MS
    clock, chip = motion_chip(Profile((drop, (0, 0, 0)), (drop + 60 * MS, (0, 0, 1))), **FF)
    clock.advance_to(1_000 * MS)
    assert not latched(chip, 0x04)


# -- taps --------------------------------------------------------------------------------------
TAP = {"THRESH_TAP": 48, "DUR": 16, "TAP_AXES": 0x01}  # 3 g on Z, at most 10 ms
DOUBLE = {**TAP, "LATENT": 16, "WINDOW": 64, "INT_ENABLE": 0x60}  # latency 20 ms, window 80 ms


def pulses(*spans_ms: tuple[float, float]) -> Profile:
    segments = []
    for start, length in spans_ms:
        segments.append((round(start * MS), (0.0, 0.0, 4.0)))
        segments.append((round((start + length) * MS), (0.0, 0.0, 1.0)))
    return Profile(*segments)


def test_single_tap():
    clock, chip = motion_chip(pulses((100, 5)), INT_ENABLE=0x40, **TAP)
    clock.advance_to(104 * MS)
    assert not peek_source(chip) & 0x40  # fires when the tap ends
    clock.advance_to(106 * MS)
    assert latched(chip, 0x40)
    assert chip.read_register(0x2B) & 0x07 == 0x01  # TAP_Z source


def test_a_burst_longer_than_dur_is_no_tap():
    clock, chip = motion_chip(pulses((100, 15)), INT_ENABLE=0x40, **TAP)
    clock.advance_to(300 * MS)
    assert not latched(chip, 0x40)


def test_dur_zero_disables_taps():
    clock, chip = motion_chip(pulses((100, 5)), INT_ENABLE=0x40, **{**TAP, "DUR": 0})
    clock.advance_to(300 * MS)
    assert not latched(chip, 0x40)


def test_double_tap():
    clock, chip = motion_chip(pulses((100, 5), (145, 5)), **DOUBLE)
    clock.advance_to(300 * MS)
    assert peek_source(chip) & 0x60 == 0x60  # double, and the single once decided (6.3)


@pytest.mark.parametrize("case, second, extra, expected", [
    ("in latency, no suppress", (112, 3), {}, 0x40),
    ("in latency, suppress", (112, 3), {"TAP_AXES": 0x09}, 0x40),
    ("after the window", (250, 5), {}, 0x40),
    ("second too long", (145, 15), {}, 0x40),
    ("latent zero: single only", (145, 5), {"LATENT": 0}, 0x40),
])
def test_double_tap_rejections(case, second, extra, expected):
    clock, chip = motion_chip(pulses((100, 5), second), **{**DOUBLE, **extra})
    clock.advance_to(215 * MS)
    assert peek_source(chip) & 0x60 == expected, case


def test_suppress_cancels_a_double_tap_that_would_otherwise_count():
    spike_and_tap = pulses((100, 5), (112, 2), (145, 5))
    clock, chip = motion_chip(spike_and_tap, **DOUBLE)
    clock.advance_to(300 * MS)
    assert peek_source(chip) & 0x60 == 0x60  # without suppress the spike is ignored
    clock, chip = motion_chip(spike_and_tap, **{**DOUBLE, "TAP_AXES": 0x09})
    clock.advance_to(200 * MS)
    assert peek_source(chip) & 0x60 == 0x40


# -- link and auto-sleep (4.6) -----------------------------------------------------------------
LINKED = {"THRESH_ACT": 8, "THRESH_INACT": 4, "TIME_INACT": 1, "ACT_INACT_CTL": 0x44,
          "INT_ENABLE": 0x18}


def test_link_looks_for_activity_only_after_inactivity():
    moving_x = Profile((0, (1.0, 0, 1)))  # activity on X from the start, Y quiet
    clock, chip = motion_chip(moving_x, POWER_CTL=0x28, **{**LINKED, "ACT_INACT_CTL": 0x42})
    clock.advance_to(FIRST_SAMPLE + 1_000 * MS - 1)
    assert peek_source(chip) & 0x18 == 0x00  # linked: inactivity is looked for first
    clock.advance(1)
    assert peek_source(chip) & 0x18 == 0x08
    clock.advance(TICK)
    assert peek_source(chip) & 0x18 == 0x18  # and only then activity


def test_without_link_both_run_at_once():
    clock, chip = motion_chip(Profile((0, (1.0, 0, 1))), **{**LINKED, "ACT_INACT_CTL": 0x42})
    clock.advance_to(FIRST_SAMPLE)
    assert latched(chip, 0x10)


def test_auto_sleep_drops_to_the_wakeup_rate_and_wakes_on_activity():
    move = 3_000 * MS
    clock, chip = motion_chip(Profile((move, (1.0, 0, 1))), POWER_CTL=0x38, **LINKED)
    clock.advance_to(FIRST_SAMPLE + 1_000 * MS)
    assert chip.read_register(0x2B) & 0x08  # Asleep
    assert chip.read_register(0x30) & 0x08
    chip.read_block(0x32, 6, True)
    clock.advance(500 * MS)
    assert not chip.read_register(0x30) & 0x80  # asleep: no DATA_READY
    clock.advance_to(move + 125 * MS)  # the next 8 Hz sample sees the motion
    assert not chip.read_register(0x2B) & 0x08
    assert chip.read_register(0x30) & 0x10
    t = clock.now_ns
    chip.write_register(0x38, 0x80)
    clock.advance_to(t + TURN_ON + 10 * PERIOD)
    assert chip.read_register(0x39) & 0x3F >= 9  # back at 100 Hz


def test_an_uncleared_activity_interrupt_keeps_the_part_awake():
    clock, chip = motion_chip(Profile((2_500 * MS, (1.0, 0, 1)), (2_700 * MS, (0, 0, 1))),
                              POWER_CTL=0x38, **LINKED)
    clock.advance_to(2_800 * MS)
    assert not chip.asleep  # woke on activity; its interrupt is left latched
    clock.advance_to(6_000 * MS)  # quiet for far longer than TIME_INACT
    assert peek_source(chip) & 0x10
    assert not chip.asleep


def test_auto_sleep_without_link_does_nothing_and_is_reported():
    clock, chip = motion_chip(Profile(), POWER_CTL=0x18, **{**LINKED, "INT_ENABLE": 0x08})
    clock.advance_to(5_000 * MS)
    assert not chip.asleep
    assert any("AUTO_SLEEP without Link" in m for m in chip.misuse.messages())


def test_only_activity_works_in_sleep():
    clock, chip = motion_chip(Profile((500 * MS, (0, 0, 0))), POWER_CTL=0x0C, **FF)
    clock.advance_to(2_000 * MS)
    assert not latched(chip, 0x04)


def test_enabling_a_function_with_a_zero_threshold_is_reported():
    _, chip = motion_chip(Profile(), INT_ENABLE=0x14, ACT_INACT_CTL=0x40)
    messages = chip.misuse.messages()
    assert any("THRESH_ACT = 0" in m for m in messages)
    assert any("THRESH_FF = 0" in m for m in messages)
    assert any("TIME_FF = 0" in m for m in messages)
