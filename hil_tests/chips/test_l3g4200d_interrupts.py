"""L3G4200D INT1 generator and the INT1 / DRDY-INT2 pins (l3g4200d.md sections 3.3, 3.12-3.15, 7).

The INT1 generator is fed from LPF1 (INT1_Sel = 00) of an ideal chip unless a test says otherwise.
"""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from emulator.gpio import Pin

from .test_l3g4200d_rig import make_rig

PERIOD = 10_000_000
LSB_DPS = 8.75e-3


def rate(x: float = 0.0, y: float = 0.0, z: float = 0.0) -> tuple[float, float, float]:
    """Rates given in LSB at 250 dps, as rad/s."""
    return tuple(math.radians(v * LSB_DPS) for v in (x, y, z))


def int1_rig(cfg: int, thresholds=(1000, 1000, 1000), duration: int = 0, ctrl3: int = 0x80,
             **options):
    rig = make_rig(ideal=True, turn_on_ms=0.0, **options)
    rig.write(0x80 | 0x32, *[b for t in thresholds for b in (t >> 8, t & 0xFF)], duration)
    rig.write(0x30, cfg)
    rig.write(0x22, ctrl3)
    pin = Pin("INT1", rig.clock)
    rig.chip.connect_pin("INT1", pin)
    rig.write(0x20, 0x0F)
    rig.wait_samples(20.5)  # settled at zero rate, half a period off the sample instants
    return rig, pin


def ia(rig) -> bool:
    return bool(rig.chip.read_register(0x31) & 0x40)


def step_to(rig, **lsb) -> None:
    """Step the input; LPF1 (0.78 of a step per sample at 100 Hz) crosses 1000 LSB at once."""
    rig.chip.set_constant_input(rate(**lsb))


# -- events ---------------------------------------------------------------------------------------
@pytest.mark.parametrize(("axis", "cfg", "flag"), [("x", 0x02, 0x02), ("y", 0x08, 0x08),
                                                   ("z", 0x20, 0x20)])
def test_high_event_per_axis(axis: str, cfg: int, flag: int) -> None:
    """Section 3.12/3.13: xHIE raises IA and xH when |rate| > THS."""
    rig, pin = int1_rig(cfg)
    assert rig.read1(0x31) == 0x00
    assert pin.value == 0
    step_to(rig, **{axis: -3000})  # magnitude comparison [I]: negative rates count too
    rig.wait_samples(1)
    assert rig.read1(0x31) == 0x40 | flag
    assert pin.value == 1


def test_low_event_and_only_enabled_flags_show() -> None:
    """xLIE: |rate| < THS. INT1_SRC shows the enabled events only [I]."""
    rig, _ = int1_rig(0x01)  # XLIE
    assert rig.read1(0x31) == 0x41  # at rest X is below its threshold
    step_to(rig, x=3000, y=3000)
    rig.wait_samples(1)
    assert rig.read1(0x31) == 0x00


@pytest.mark.parametrize(("lsb", "expected_ia"), [((3000, 3000, 0), False),
                                                  ((3000, 3000, 3000), True)])
def test_and_combination(lsb: tuple[int, int, int], expected_ia: bool) -> None:
    """AND/OR = 1: every enabled event must hold."""
    rig, _ = int1_rig(0x80 | 0x2A)
    step_to(rig, x=lsb[0], y=lsb[1], z=lsb[2])
    rig.wait_samples(1)
    assert ia(rig) is expected_ia


@given(thresholds=st.tuples(*[st.integers(0, 0x7FFF)] * 3),
       rates=st.tuples(*[st.integers(-32000, 32000)] * 3))
def test_or_of_high_events_matches_the_output(thresholds, rates) -> None:
    """Invariant (LIR = 0, D = 0, OR of xHIE): IA == any(|out| > THS) for the sample just made."""
    rig, _ = int1_rig(0x2A, thresholds)
    rig.chip.set_constant_input(rate(*rates))
    rig.wait_samples(40)
    status = rig.chip.read_register(0x31)
    out = rig.raw()
    expected = [abs(v) > t for v, t in zip(out, thresholds, strict=True)]
    assert bool(status & 0x40) == any(expected)
    assert [bool(status & f) for f in (0x02, 0x08, 0x20)] == expected


def test_threshold_high_register_bit_7_is_ignored() -> None:
    """Section 3.14: THS is 15 bits; bit 7 of the H register is unused."""
    rig, _ = int1_rig(0x02, thresholds=(0x8000 | 2000, 0, 0))
    step_to(rig, x=3000)
    rig.wait_samples(1)
    assert ia(rig)


# -- duration, wait, latch -------------------------------------------------------------------------
@pytest.mark.parametrize("duration", [0, 1, 5, 20])
def test_duration_counts_samples_before_ia(duration: int) -> None:
    """Section 3.15: the condition must last D output periods (D + 1 samples) before IA."""
    rig, _ = int1_rig(0x02, duration=duration)
    step_to(rig, x=3000)
    for _ in range(duration):
        rig.wait_samples(1)
        assert not ia(rig)
    rig.wait_samples(1)
    assert ia(rig)


@pytest.mark.parametrize(("wait", "held"), [(0, 0), (1, 3)])
def test_wait_bit_delays_the_release(wait: int, held: int) -> None:
    """Section 3.15: WAIT = 0 drops at once; WAIT = 1 once the condition is gone D periods."""
    rig, _ = int1_rig(0x02, duration=wait << 7 | 3)
    step_to(rig, x=3000)
    rig.wait_samples(4)
    assert ia(rig)
    step_to(rig)
    for _ in range(held):
        rig.wait_samples(1)
        assert ia(rig)
    rig.wait_samples(1)
    assert not ia(rig)


def test_latched_request_holds_until_int1_src_is_read() -> None:
    """Sections 3.12, 7: LIR = 1 latches IA and the flags; reading INT1_SRC releases them."""
    rig, pin = int1_rig(0x40 | 0x02)
    step_to(rig, x=3000)
    rig.wait_samples(2)
    step_to(rig)
    rig.wait_samples(5)
    assert pin.value == 1
    assert rig.chip.read_register(0x31) == 0x42  # the read returns the latch...
    assert rig.chip.read_register(0x31) == 0x00  # ...and releases it
    assert pin.value == 1  # the pin releases at the next sample (RIOT's observation)
    rig.wait_samples(1)
    assert pin.value == 0


def test_latched_request_relatches_while_the_condition_lasts() -> None:
    rig, pin = int1_rig(0x40 | 0x02)
    step_to(rig, x=3000)
    rig.wait_samples(2)
    assert rig.chip.read_register(0x31) == 0x42
    assert rig.chip.read_register(0x31) == 0x00
    rig.wait_samples(1)
    assert rig.chip.read_register(0x31) == 0x42
    assert pin.value == 1


def test_without_latch_ia_follows_the_condition() -> None:
    """Section 7: LIR = 0, IA and the pin follow the condition."""
    rig, pin = int1_rig(0x02)
    step_to(rig, x=3000)
    rig.wait_samples(2)
    assert pin.value == 1
    step_to(rig)
    rig.wait_samples(2)
    assert pin.value == 0
    assert rig.read1(0x31) == 0x00


def test_no_pin_without_i1_int1_even_though_ia() -> None:
    """Section 9 item 12: with I1_Int1 = 0 nothing appears on the pin."""
    rig, pin = int1_rig(0x02, ctrl3=0x00)
    step_to(rig, x=3000)
    rig.wait_samples(2)
    assert ia(rig)
    assert pin.value == 0


def test_active_low_int1() -> None:
    """Section 3.3: H_Lactive = 1."""
    rig, pin = int1_rig(0x02, ctrl3=0x80 | 0x20)
    assert pin.value == 1
    step_to(rig, x=3000)
    rig.wait_samples(1)
    assert pin.value == 0


def test_int1_sel_feeds_the_generator_from_the_hpf() -> None:
    """Section 5.10: INT1_Sel = 01 high-passes what the generator sees; the output is LPF1."""
    rig, _ = int1_rig(0x02)
    rig.write(0x21, 0x20)  # HPF normal mode, 8 Hz
    rig.write(0x24, 0b01 << 2)
    step_to(rig, x=3000)
    rig.wait_samples(1)
    assert ia(rig)
    rig.wait_samples(100)
    assert not ia(rig)  # the step has been high-passed away...
    assert rig.raw()[0] == 3000  # ...but not on the output


def test_power_down_makes_no_events() -> None:
    """Section 7 [I]."""
    rig, pin = int1_rig(0x02)
    rig.write(0x20, 0x07)
    step_to(rig, x=3000)
    rig.wait_samples(10)
    assert not ia(rig)
    assert pin.value == 0


def test_boot_status_on_int1() -> None:
    """Section 3.3: I1_Boot routes the boot status to INT1."""
    rig, pin = int1_rig(0x00, ctrl3=0x40, boot_ms=5.0)
    rig.chip.write_register(0x24, 0x80)
    assert pin.value == 1
    rig.clock.advance(5_000_000 - 1)
    assert pin.value == 1
    rig.clock.advance(1)
    assert pin.value == 0


# -- DRDY / INT2 ----------------------------------------------------------------------------------
def drdy_rig(ctrl3: int, **options):
    rig = make_rig(ideal=True, turn_on_ms=0.0, **options)
    pin = Pin("DRDY", rig.clock)
    rig.chip.connect_pin("DRDY", pin)
    rig.write(0x22, ctrl3)
    return rig, pin


def test_drdy_follows_zyxda() -> None:
    """Section 7 [I]: DRDY high while ZYXDA, low once the data has been read."""
    rig, pin = drdy_rig(0x08)
    assert pin.value == 0
    rig.write(0x20, 0x0F)
    rig.wait_samples(1.5)
    assert pin.value == 1
    rig.raw()
    assert pin.value == 0
    rig.wait_samples(1)
    assert pin.value == 1


def test_drdy_edges_fall_on_the_sample_instants_when_listened() -> None:
    """A firmware ISR on the DRDY edge: one rising edge per sample, at its exact time."""
    rig, pin = drdy_rig(0x00)
    edges: list[int] = []

    def isr(_pin: Pin, _level: int) -> None:
        edges.append(rig.clock.now_ns)
        rig.chip.read_block(0x28, 6, True)  # the ISR reads the sample: DRDY falls

    pin.on_edge(isr, "rising")
    rig.write(0x22, 0x08)
    start = rig.clock.now_ns
    rig.chip.write_register(0x20, 0x4F)  # 200 Hz
    rig.clock.advance(100_000_000)
    assert len(edges) == 20
    assert edges == [start + 5_000_000 * (k + 1) for k in range(20)]


@pytest.mark.parametrize(("ctrl3", "fifo_ctrl", "samples", "level"), [
    (0x04, 0x20 | 5, 5, 0), (0x04, 0x20 | 5, 6, 1),   # I2_WTM, rule count > WTM
    (0x02, 0x20, 31, 0), (0x02, 0x20, 32, 1),         # I2_ORun
    (0x01, 0x20, 0, 1), (0x01, 0x20, 1, 0),           # I2_Empty
])
def test_fifo_flags_on_int2(ctrl3: int, fifo_ctrl: int, samples: int, level: int) -> None:
    """Sections 3.3, 6.4: WTM, OVRN and EMPTY routed to DRDY/INT2."""
    rig, pin = drdy_rig(ctrl3)
    rig.write(0x24, 0x40)
    rig.write(0x2E, fifo_ctrl)
    rig.chip.write_register(0x20, 0x0F)
    rig.wait_samples(samples + 0.5)
    assert pin.value == level


def test_empty_flag_rises_when_the_fifo_is_drained() -> None:
    rig, pin = drdy_rig(0x01)
    rig.write(0x24, 0x40)
    rig.write(0x2E, 0x40)
    rig.chip.write_register(0x20, 0x0F)
    rig.wait_samples(3.5)
    assert pin.value == 0
    rig.read(0xA8, 18)
    assert pin.value == 1


@pytest.mark.parametrize(("option", "level_idle"), [("fixed", 0), ("follows_h_lactive", 1)])
def test_int2_polarity_option(option: str, level_idle: int) -> None:
    """Section 12 item 6 [C]: H_Lactive applies to INT1 only by default."""
    _, pin = drdy_rig(0x20 | 0x08, int2_polarity=option)
    assert pin.value == level_idle


def test_listener_added_after_configuration_still_gets_timed_edges() -> None:
    """A lazy chip learns of a new edge listener (Pin listen hook) and schedules from then on."""
    rig, pin = drdy_rig(0x08)
    start = rig.clock.now_ns
    rig.chip.write_register(0x20, 0x4F)
    rig.clock.advance(12_000_000)  # two samples, nobody listening
    assert pin.value == 1  # reading the line brings it up to date
    edges: list[int] = []
    pin.on_edge(lambda _p, _l: edges.append(rig.clock.now_ns), "rising")
    rig.chip.read_block(0x28, 6, True)  # DRDY falls; the next sample raises it
    rig.clock.advance(10_000_000)
    assert edges == [start + 15_000_000]  # unread since: DRDY stays high, no second edge
