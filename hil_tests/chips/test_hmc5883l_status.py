"""The status register: RDY and LOCK by the reference's set and clear rules (§2.5, §6 items 2-3)."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from emulator.chips.hmc5883l import PERIODS_NS

from .test_hmc5883l_rig import MS, US, Bench

LOCK, RDY = 0x02, 0x01
PERIOD = PERIODS_NS[6]  # 75 Hz


def continuous(bench: Bench) -> None:
    """75 Hz continuous mode, waited until the first result is there and read."""
    bench.write(0x00, 0x18)
    bench.write(0x02, 0x00)
    bench.wait_ns(2 * PERIOD + MS)
    assert bench.sr() == RDY
    bench.data()


def test_sr_is_exactly_rdy_when_data_are_new():
    # RIOT requires SR == 0x01 exactly (§6 item 8).
    bench = Bench()
    continuous(bench)
    assert bench.sr() == 0x00
    bench.wait_ns(PERIOD)
    assert bench.sr() == RDY


def test_rdy_stays_until_the_data_are_read():
    bench = Bench()
    continuous(bench)
    bench.wait_ns(PERIOD)
    for _ in range(3):
        assert bench.sr() == RDY  # reading SR itself changes nothing
    bench.data()
    assert bench.sr() == 0x00


def test_partial_read_locks_and_freezes_the_data():
    # §2.5 LOCK set (1) and §6 item 2: reading only X makes the data look frozen.
    bench = Bench()
    continuous(bench)
    bench.wait_ns(PERIOD)
    x_only = bench.read(0x03, 2)
    assert bench.sr() == LOCK | RDY
    frozen = bench.chip.regs.values[3:9]
    bench.world.hold(yaw=90)
    bench.wait_ms(200)
    assert bench.sr() == LOCK | RDY
    assert bench.read(0x03, 2) == x_only
    assert bench.chip.regs.values[3:9] == frozen
    assert bench.chip.dropped >= 14


def test_three_two_byte_reads_in_any_order_release_the_lock():
    # ESPHome / jarzebski read X, Y, Z at 0x03, 0x07, 0x05 in separate transactions (§2.5).
    bench = Bench()
    continuous(bench)
    bench.wait_ns(PERIOD)
    bench.read(0x03, 2)
    assert bench.sr() & LOCK
    bench.read(0x07, 2)
    assert bench.sr() & LOCK
    bench.read(0x05, 2)
    assert bench.sr() == 0x00  # released, and RDY cleared by the complete read
    bench.world.hold(yaw=90)
    bench.wait_ns(PERIOD)
    assert bench.sr() == RDY
    x, y, _z = bench.data()
    assert x > 300 and abs(y) < 30  # the new heading came through


@pytest.mark.parametrize("first", [(0x07, 2), (0x04, 5), (0x05, 1), (0x08, 1)])
def test_a_six_byte_burst_after_a_partial_read_releases(first):
    bench = Bench()
    continuous(bench)
    bench.wait_ns(PERIOD)
    bench.read(*first)
    assert bench.sr() == LOCK | RDY
    bench.read(0x03, 6)
    assert bench.sr() == 0x00


def test_reading_a_byte_twice_does_not_complete_the_set():
    bench = Bench()
    continuous(bench)
    for reg in (0x03, 0x04, 0x05, 0x06, 0x07, 0x07, 0x03):
        bench.read(reg, 1)
        assert bench.sr() & LOCK
    bench.read(0x08, 1)
    assert not bench.sr() & LOCK


def test_reading_mr_locks():
    # §2.5 LOCK set (2), new in Rev E; §6 item 3.
    bench = Bench()
    continuous(bench)
    bench.read(0x02, 1)
    assert bench.sr() == LOCK
    before = bench.chip.regs.values[3:9]
    bench.world.hold(yaw=90)
    bench.wait_ms(100)
    assert bench.sr() == LOCK  # no RDY: the results were dropped
    assert bench.chip.regs.values[3:9] == before


@pytest.mark.parametrize(("reg", "value"), [(0x02, 0x00), (0x00, 0x18)])
def test_mr_or_cra_write_releases_the_lock(reg, value):
    bench = Bench()
    continuous(bench)
    bench.read(0x03, 3)
    assert bench.sr() & LOCK
    bench.write(reg, value)
    assert not bench.sr() & LOCK
    bench.world.hold(yaw=90)
    bench.wait_ns(2 * PERIOD + MS)
    assert bench.sr() == RDY
    assert bench.data()[0] > 300


def test_crb_write_does_not_release_the_lock():
    bench = Bench()
    continuous(bench)
    bench.read(0x03, 1)
    bench.write(0x01, 0x40)
    assert bench.sr() & LOCK


def test_rmw_of_mr_locks_then_releases():
    # jarzebski's read-modify-write of MR: the read locks, the write releases (§6 item 3).
    bench = Bench()
    continuous(bench)
    mr = bench.read1(0x02)
    assert bench.sr() & LOCK
    bench.write(0x02, mr & ~0x03)
    assert not bench.sr() & LOCK


def test_rdy_clears_while_new_data_are_written():
    # §2.5: RDY clears when the device begins writing new data, for 250 us (§1.4).
    bench = Bench()
    bench.chip.write_register(0x00, 0x18)
    bench.chip.write_register(0x02, 0x00)
    start = bench.clock.now_ns
    bench.until(start + 2 * PERIOD)
    assert bench.chip.read_register(0x09) == RDY
    bench.until(start + 3 * PERIOD - 250 * US)
    assert bench.chip.read_register(0x09) == 0
    bench.until(start + 3 * PERIOD)
    assert bench.chip.read_register(0x09) == RDY


def test_a_lock_taken_inside_the_update_window_drops_that_result():
    bench = Bench()
    bench.chip.write_register(0x00, 0x18)
    bench.chip.write_register(0x02, 0x00)
    start = bench.clock.now_ns
    bench.until(start + 2 * PERIOD)
    bench.chip.sync()
    old = bench.chip.regs.values[3:9]
    bench.until(start + 3 * PERIOD - 100 * US)  # inside the window of the second result
    bench.chip.read_register(0x03)
    bench.until(start + 3 * PERIOD)
    assert bench.chip.regs.values[3:9] == old
    assert bench.chip.read_register(0x09) == LOCK  # RDY stayed cleared from the window


def test_a_window_open_when_idle_is_written_still_completes():
    bench = Bench()
    bench.chip.write_register(0x00, 0x18)
    bench.chip.write_register(0x02, 0x00)
    start = bench.clock.now_ns
    bench.until(start + 2 * PERIOD - 100 * US)
    bench.chip.write_register(0x02, 0x02)
    bench.until(start + 2 * PERIOD)
    assert bench.chip.read_register(0x09) == RDY
    bench.until(start + 10 * PERIOD)
    assert bench.chip.measurements == 2  # the power-on one and this one


# -- property: LOCK follows the datasheet rule for any access sequence ---------------------------
accesses = st.lists(st.one_of(
    st.tuples(st.just("read"), st.integers(0x00, 0x0C), st.integers(1, 8)),
    st.tuples(st.just("write"), st.sampled_from([0x00, 0x01, 0x02]), st.integers(0, 255)),
    st.tuples(st.just("wait"), st.integers(0, 40 * MS)),
), min_size=1, max_size=25)


@given(ops=accesses)
def test_lock_and_status_invariants(ops):
    """An oracle written from §2.5 alone: the set of data bytes read since the last release,
    and an MR-read flag; released by a complete set, an MR write or a CRA write."""
    bench = Bench(ideal=True)
    bench.write(0x00, 0x18)
    bench.write(0x02, 0x00)
    read_set: set[int] = set()
    mr_read = False
    pointer = 0x03
    for op in ops:
        if op[0] == "read":
            _, pointer, n = op
            before = bench.chip.regs.values[3:9]
            bench.read(pointer, n)
            released = False
            for _ in range(n):
                if 0x03 <= pointer <= 0x08 and not released:
                    read_set.add(pointer)
                    if len(read_set) == 6:
                        read_set.clear()
                        mr_read = False
                        released = True
                elif pointer == 0x02:
                    mr_read = True
                pointer = 3 if pointer == 9 else 0 if pointer >= 12 else pointer + 1
            assert bench.chip.regs.values[3:9] == before  # reads never change the data
        elif op[0] == "write":
            _, reg, value = op
            bench.write(reg, value)
            if reg in (0x00, 0x02):
                read_set.clear()
                mr_read = False
        else:
            locked = bool(read_set) or mr_read
            before = bench.chip.regs.values[3:9]
            bench.wait_ns(op[1])
            if locked:
                assert bench.chip.regs.values[3:9] == before  # no new data while locked
        sr = bench.sr()
        assert sr & 0xFC == 0
        assert bool(sr & LOCK) == (bool(read_set) or mr_read)
