"""The IIC address pointer: auto-increment on reads and writes, both wrap rules (§1.2, §1.3)."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from .test_hmc5883l_rig import Bench, int16

RULES = ("wrap", "linear")


def oracle_next(rule: str, addr: int) -> int:
    """§1.3: 'wrap' is the HMC5843/5883 rule, 'linear' the literal Rev E +1."""
    if rule == "wrap":
        return 3 if addr == 9 else 0 if addr >= 12 else addr + 1
    return (addr + 1) % 256


def prepared(rule: str) -> Bench:
    """Idle part holding one known measurement and a non-default configuration."""
    bench = Bench(pointer_rule=rule, ideal=True, world_input=False)
    bench.chip.set_constant_input((0.5, 0.2, -0.3))
    bench.write(0x00, 0x74)  # 8 averages, 30 Hz, normal
    bench.single()  # MR -> 0x03 (idle) afterwards
    bench.write(0x01, 0x40)
    bench.write(0x02, 0x02)
    bench.chip.sync()
    return bench


def snapshot(bench: Bench) -> list[int]:
    return [bench.chip.regs.peek(a) for a in range(256)]


@pytest.mark.parametrize("rule", RULES)
def test_six_bytes_from_0x03_are_X_Z_Y_big_endian(rule):
    bench = prepared(rule)
    d = bench.read(0x03, 6)
    assert (int16(d[0], d[1]), int16(d[2], d[3]), int16(d[4], d[5])) == (545, -327, 218)
    assert d == bytes([0x02, 0x21, 0xFE, 0xB9, 0x00, 0xDA])


def test_wrap_rule_returns_to_0x03_after_the_status_register():
    bench = prepared("wrap")
    first = bench.read(0x03, 7)  # data + SR: the pointer goes back to 0x03 (§1.3)
    assert first[:6] == bytes([0x02, 0x21, 0xFE, 0xB9, 0x00, 0xDA])
    assert bench.read_here(6) == first[:6]  # no re-point needed


def test_wrap_rule_reads_ids_then_configuration():
    # The old Linux HMC5843 driver's 6-byte read from 0x0A (§1.3).
    bench = prepared("wrap")
    assert bench.read(0x0A, 6) == b"H43" + bytes([0x74, 0x40, 0x02])


def test_wrap_rule_never_reaches_the_ids_from_0x00():
    bench = prepared("wrap")
    burst = bench.read(0x00, 20)
    assert b"H43" not in burst
    assert burst[:3] == bytes([0x74, 0x40, 0x02])
    assert burst[10:16] == burst[3:9]  # 0x09 -> 0x03


def test_linear_rule_runs_through_the_ids_and_reads_zero_beyond():
    bench = prepared("linear")
    assert bench.read(0x0A, 6) == b"H43\x00\x00\x00"
    burst = bench.read(0x00, 13)
    assert burst[10:13] == b"H43"
    assert bench.read(0xFE, 4)[2:] == bytes([0x74, 0x40])  # 0xFF -> 0x00
    assert any("invalid address" in m for m in bench.messages())


@pytest.mark.parametrize("rule", RULES)
def test_pointer_only_write_then_plain_read(rule):
    # "0x3C 0x0A" to point at ID A, then "0x3D" and clock out 3 bytes (§1.2).
    bench = prepared(rule)
    bench.point(0x0A)
    assert bench.read_here(3) == b"H43"


@pytest.mark.parametrize("rule", RULES)
def test_burst_write_of_the_configuration_auto_increments(rule):
    # Zephyr writes "00 CRA CRB MR" in one transaction (§1.3, §6 item 16).
    bench = prepared(rule)
    bench.write(0x00, 0x18, 0xE0, 0x02)
    assert bench.read(0x00, 3) == bytes([0x18, 0xE0, 0x02])


@pytest.mark.parametrize("rule", RULES)
def test_after_writing_mr_the_pointer_is_at_the_data(rule):
    # The Seeed demo writes "02 01" and then reads 6 bytes with no re-point (§1.3).
    bench = prepared(rule)
    bench.write(0x02, 0x01)
    bench.wait_ms(7)
    d = bench.read_here(6)
    assert (int16(d[0], d[1]), int16(d[2], d[3]), int16(d[4], d[5])) == (545, -327, 218)


def test_wrap_rule_applies_to_writes_too():
    bench = prepared("wrap")
    bench.write(0x0C, 0x11, 0x22)  # IRC (read-only), then the pointer wraps to CRA
    assert bench.read1(0x00) == 0x22
    bench.write(0x08, 0x00, 0x00, 0x55)  # DYRB, SR, then 0x03: all read-only
    assert bench.read(0x00, 3) == bytes([0x22, 0x40, 0x02])
    assert sum("read-only" in m for m in bench.messages()) >= 4


operations = st.lists(
    st.one_of(
        st.tuples(st.just("point"), st.integers(0, 255)),
        st.tuples(st.just("here"), st.integers(1, 24)),
        st.tuples(st.just("random"), st.integers(0, 255), st.integers(1, 24)),
    ),
    min_size=1, max_size=12)


@pytest.mark.parametrize("rule", RULES)
@given(ops=operations)
def test_reads_follow_the_pointer_rule(rule, ops):
    bench = prepared(rule)
    values = snapshot(bench)
    pointer = bench.port.pointer
    for op in ops:
        if op[0] == "point":
            bench.point(op[1])
            pointer = op[1]
            continue
        if op[0] == "random":
            pointer = op[1]
            got = bench.read(op[1], op[2])
        else:
            got = bench.read_here(op[1])
        for byte in got:
            if pointer == 0x09:
                assert byte & 0xFC == 0  # SR: only LOCK and RDY can be set
            else:
                assert byte == values[pointer], f"0x{pointer:02X}"
            pointer = oracle_next(rule, pointer)
        assert bench.port.pointer == pointer
