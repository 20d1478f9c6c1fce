"""The L3G4200D FIFO over virtual time, in every mode (l3g4200d.md sections 3.10, 3.11, 6).

X follows a ramp of 4 LSB per sample (ideal chip), so every stored entry tells which sample it
is: consecutive entries differ by 4 (3..5 after rounding), a lost sample shows as 8, a repeated
one as 0.
"""

from __future__ import annotations

import itertools
import math
import struct

import pytest
from hypothesis import given
from hypothesis import strategies as st

from .test_l3g4200d_rig import make_rig

PERIOD = 10_000_000  # 100 Hz
STEP_LSB = 4
FM = {"bypass": 0, "fifo": 1, "stream": 2, "stream-to-fifo": 3, "bypass-to-stream": 4}


def _ramp(t: int) -> tuple[float, float, float]:
    return (math.radians(STEP_LSB * 8.75e-3 * 100 * t * 1e-9), 0.0, 0.0)


def fifo_rig(mode: str, watermark: int = 0, **options):
    rig = make_rig(ideal=True, turn_on_ms=0.0, **options)
    rig.chip.connect_input(_ramp)
    rig.write(0x20, 0x0F)
    rig.wait_samples(30.5)  # the LPF1 lag has settled; half a period away from sample instants
    rig.write(0x24, 0x40)
    rig.write(0x2E, FM[mode] << 5 | watermark)
    return rig


def src(rig) -> tuple[int, int, int, int]:
    """(WTM, OVRN, EMPTY, FSS) of FIFO_SRC_REG."""
    v = rig.read1(0x2F)
    return v >> 7, v >> 6 & 1, v >> 5 & 1, v & 0x1F


def drain(rig, count: int) -> list[int]:
    return [rig.raw()[0] for _ in range(count)]


def consecutive(xs: list[int]) -> bool:
    return all(3 <= b - a <= 5 for a, b in itertools.pairwise(xs))


def drain_burst(rig, count: int) -> list[int]:
    """All ``count`` entries in one burst: no new sample can arrive in between."""
    return [v[0] for v in struct.iter_unpack("<hhh", rig.read(0xA8, 6 * count))]


def newest_x(rig) -> int:
    """The sample the chip would produce now, from a twin in bypass mode at the same instant."""
    twin = make_rig(ideal=True, turn_on_ms=0.0)
    twin.chip.connect_input(_ramp)
    twin.write(0x20, 0x0F)  # at the same instant as the rig's own power-on write
    twin.clock.advance_to(rig.clock.now_ns)
    return struct.unpack("<hhh", twin.chip.read_block(0x28, 6, True)[0])[0]


# -- bypass ---------------------------------------------------------------------------------------
def test_bypass_keeps_the_fifo_empty() -> None:
    rig = fifo_rig("bypass")
    rig.wait_samples(50)
    assert rig.read1(0x2F) == 0x20
    a, b = rig.raw()[0], (rig.wait_samples(1), rig.raw()[0])[1]
    assert 3 <= b - a <= 5  # the OUT registers show the newest sample


def test_fifo_en_zero_means_bypass_whatever_fm_says() -> None:
    """Section 6.1 [R/I]."""
    rig = fifo_rig("stream")
    rig.write(0x24, 0x00)
    rig.wait_samples(40)
    assert rig.read1(0x2F) == 0x20


def test_undefined_mode_acts_as_bypass_and_is_reported() -> None:
    """Section 6.1 [I]: FM 101-111."""
    rig = fifo_rig("bypass")
    rig.write(0x2E, 0xA0)
    rig.wait_samples(40)
    assert rig.read1(0x2F) == 0x20
    assert any("FM=0b101 is undefined" in m for m in rig.misuse.messages())


# -- FIFO mode ------------------------------------------------------------------------------------
def test_fifo_mode_fills_stops_when_full_and_keeps_the_first_32() -> None:
    """Section 6.1: fills, OVRN at 32 (FSS saturates at 31), then stops collecting."""
    rig = fifo_rig("fifo")
    first = newest_x(rig)
    rig.wait_samples(10)
    assert src(rig)[1:] == (0, 0, 10)
    rig.wait_samples(30)
    assert src(rig)[1:] == (1, 0, 31)
    xs = drain(rig, 32)
    assert consecutive(xs)
    assert 3 <= xs[0] - first <= 5  # the first sample after the mode was written
    assert src(rig)[1:] == (0, 1, 0)


def test_fifo_mode_does_not_restart_by_reading() -> None:
    """Section 6.1, 9 item 10: after a full FIFO, only bypass then FIFO restarts it."""
    rig = fifo_rig("fifo")
    rig.wait_samples(40)
    drain(rig, 32)
    rig.wait_samples(10)
    assert src(rig)[1:] == (0, 1, 0)
    rig.write(0x2E, 0x00)
    rig.write(0x2E, 0x20)
    rig.wait_samples(5)
    assert src(rig)[3] == 5


def test_reading_an_empty_fifo_returns_the_last_data_again() -> None:
    """Section 6.2 [I]."""
    rig = fifo_rig("fifo")
    rig.wait_samples(3)
    xs = [rig.raw() for _ in range(5)]
    assert xs[3] == xs[4] == xs[2]
    assert src(rig)[2] == 1


# -- stream mode ----------------------------------------------------------------------------------
def test_stream_mode_keeps_the_newest_32() -> None:
    """Section 6.1: when full the oldest entry is discarded; OVRN stays 1 (section 6.3 [I])."""
    rig = fifo_rig("stream")
    rig.wait_samples(100)
    assert src(rig)[1:] == (1, 0, 31)
    rig.wait_samples(7)
    assert src(rig)[1:] == (1, 0, 31)
    newest = newest_x(rig)
    xs = drain_burst(rig, 32)
    assert consecutive(xs)
    assert xs[-1] == newest


def test_long_unobserved_stream_is_exact() -> None:
    """Skipping minutes of unobserved samples keeps exactly the last 32 (section 6.1)."""
    rig = fifo_rig("stream")
    rig.clock.advance(60_000_000_000)
    newest = newest_x(rig)
    xs = drain_burst(rig, 32)
    assert consecutive(xs)
    assert xs[-1] == newest


# -- triggered modes ------------------------------------------------------------------------------
def _arm_int1_on_x(rig, threshold_lsb: int) -> None:
    rig.write(0x80 | 0x32, threshold_lsb >> 8, threshold_lsb & 0xFF)
    rig.write(0x30, 0x02)  # XHIE


def test_stream_to_fifo_switches_on_the_int1_event() -> None:
    """Section 6.1: stream until an INT1 event, then FIFO (the history up to the event)."""
    rig = fifo_rig("stream-to-fifo")
    now = newest_x(rig)
    _arm_int1_on_x(rig, now + 4 * 60)  # the ramp crosses it about 60 samples from now
    rig.wait_samples(40)
    assert src(rig)[1:] == (1, 0, 31)  # still streaming
    rig.wait_samples(60)
    assert rig.read1(0x31) & 0x42 == 0x42
    rig.wait_samples(50)
    xs = drain(rig, 32)
    assert consecutive(xs)
    assert xs[-1] > now + 4 * 60 >= xs[-2]  # stored up to the sample that raised the event
    assert rig.read1(0x2E) >> 5 == 0b011  # FM reads back as written (section 3.16 [I])


def test_bypass_to_stream_starts_collecting_after_the_event() -> None:
    """Section 6.1: bypass until an INT1 event, then stream."""
    rig = fifo_rig("bypass-to-stream")
    now = newest_x(rig)
    _arm_int1_on_x(rig, now + 4 * 20)
    rig.wait_samples(15)
    assert rig.read1(0x2F) == 0x20
    rig.wait_samples(10)
    assert src(rig)[3] in (4, 5, 6)
    xs = drain(rig, src(rig)[3])
    assert consecutive(xs)
    assert xs[0] > now + 4 * 20  # the event sample itself went to the OUT registers only


def test_rewriting_the_mode_rearms_the_trigger() -> None:
    rig = fifo_rig("bypass-to-stream")
    _arm_int1_on_x(rig, 1)
    rig.wait_samples(5)
    assert src(rig)[2] == 0
    rig.write(0x2E, 0x00)
    rig.write(0x30, 0x00)
    rig.write(0x2E, FM["bypass-to-stream"] << 5)
    rig.wait_samples(5)
    assert rig.read1(0x2F) == 0x20


# -- watermark, bursts, pop rule ------------------------------------------------------------------
@pytest.mark.parametrize(("rule", "flag_at"), [("greater", 11), ("at_least", 10)])
def test_watermark_rule(rule: str, flag_at: int) -> None:
    """Section 6.3 [C]: count > WTM by default (ST Linux, RIOT); count >= WTM as an option."""
    rig = fifo_rig("fifo", watermark=10, watermark_rule=rule)
    for count in range(1, 14):
        rig.wait_samples(1)
        wtm, _, _, fss = src(rig)
        assert fss == count
        assert wtm == (count >= flag_at)


def test_burst_rolls_over_from_z_to_x() -> None:
    """Sections 2.1, 6.2 [R]: a 6 x N burst from 0xA8 reads N entries."""
    rig = fifo_rig("fifo")
    rig.wait_samples(12)
    data = rig.read(0xA8, 6 * 10)
    xs = [v[0] for v in struct.iter_unpack("<hhh", data)]
    assert consecutive(xs)
    assert src(rig)[3] == 2


def test_burst_without_rollover_option_walks_on() -> None:
    rig = fifo_rig("fifo", fifo_burst_rollover=False)
    rig.wait_samples(12)
    data = rig.read(0xA8, 12)
    assert data[6:8] == bytes([0x20, 0x8B])  # FIFO_CTRL_REG, FIFO_SRC_REG: WTM, 11 after a pop
    assert src(rig)[3] == 11


def test_single_byte_reads_pop_after_out_z_h() -> None:
    """Section 6.2 [I]: the pop trigger is the read of 0x2D."""
    rig = fifo_rig("fifo")
    rig.wait_samples(5)
    for addr in range(0x28, 0x2D):
        rig.read1(addr)
    assert src(rig)[3] == 5
    rig.read1(0x2D)
    assert src(rig)[3] == 4
    rig.read1(0x2D)
    rig.read1(0x2D)
    assert src(rig)[3] == 2


def test_fifo_stores_the_out_sel_path() -> None:
    """Section 6.1: the FIFO holds Out_Sel-selected data (here LPF1 + HPF: the ramp's slope)."""
    rig = fifo_rig("bypass")
    rig.write(0x21, 0x23)  # HPF normal mode, 1 Hz at 100 Hz
    rig.write(0x24, 0x41)
    rig.wait_samples(200)
    rig.write(0x2E, 0x20)
    rig.wait_samples(32)
    xs = drain(rig, 32)
    # a ramp through a first-order HPF settles at slope x time constant: 400 LSB/s x 1/(2 pi 1 Hz)
    assert min(xs) == pytest.approx(400 / (2 * math.pi), rel=0.05)
    assert max(xs) - min(xs) <= 1


@given(ops=st.lists(st.one_of(
    st.tuples(st.just("wait"), st.integers(0, 50)),
    st.tuples(st.just("read"), st.integers(1, 40)),
    st.tuples(st.just("mode"), st.sampled_from(["fifo", "stream"]))), max_size=25))
def test_fifo_invariants(ops: list[tuple[str, object]]) -> None:
    """Any waits, reads and mode changes: FIFO_SRC stays consistent, entries stay consecutive."""
    rig = fifo_rig("stream")
    for op, arg in ops:
        if op == "wait":
            rig.wait_samples(arg)
        elif op == "mode":
            rig.write(0x2E, 0x00)
            rig.write(0x2E, FM[arg] << 5)
        else:
            wtm, ovrn, empty, fss = src(rig)
            count = fss + ovrn
            assert fss <= 31
            assert empty == (count == 0)
            assert wtm == (count > 0)  # WTM = 0, rule 'greater'
            xs = drain(rig, min(count, arg))
            assert consecutive(xs)
            _, ovrn, _, fss = src(rig)
            assert 0 <= fss + ovrn - (count - len(xs)) <= 1  # a sample may land during the reads
