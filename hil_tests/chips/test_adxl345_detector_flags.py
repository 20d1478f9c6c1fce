"""The motion detector's looks_for_* and wants_ticks, kept as attributes, are what its settings
and phase say at every moment (adxl345.md 2.3: activity, inactivity and the Link bit)."""

from __future__ import annotations

from hypothesis import given
from hypothesis import strategies as st

from emulator.chips.adxl345_map import ACT_INACT_CTL, INT_ENABLE, POWER_CTL, TAP_AXES
from emulator.chips.adxl345_motion import (
    LOOK_FOR_ACTIVITY,
    LOOK_FOR_INACTIVITY,
    DetectionConfig,
    MotionDetector,
)

settings_bytes = st.tuples(st.integers(0, 255), st.integers(0, 255), st.integers(0, 255),
                           st.integers(0, 255))


def _config(values: tuple[int, int, int, int]) -> DetectionConfig:
    registers = [0] * 0x40
    registers[INT_ENABLE], registers[ACT_INACT_CTL], registers[TAP_AXES], \
        registers[POWER_CTL] = values
    return DetectionConfig.from_registers(registers)


def _as_the_settings_say(detector: MotionDetector) -> tuple[bool, bool, bool]:
    c, phase = detector.config, detector.phase
    activity = c.act_on and phase != LOOK_FOR_INACTIVITY
    return (activity, c.inact_on and phase != LOOK_FOR_ACTIVITY,
            c.ff_on or c.taps_on or activity)


@given(settings_bytes, st.lists(st.one_of(
    st.tuples(st.just("configure"), settings_bytes),
    st.tuples(st.just("phase"), st.integers(0, 2)),
    st.tuples(st.just("restart"), st.none())), max_size=12))
def test_the_flags_follow_every_change_of_settings_and_phase(first, changes):
    detector = MotionDetector(_config(first))
    for kind, value in changes:
        if kind == "configure":
            detector.configure(_config(value))
        elif kind == "phase":
            detector.phase = value
        else:
            detector.restart()
        flags = (detector.looks_for_activity, detector.looks_for_inactivity,
                 detector.wants_ticks)
        assert flags == _as_the_settings_say(detector)
