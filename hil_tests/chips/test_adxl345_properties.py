"""ADXL345 invariants under arbitrary register traffic (hypothesis; adxl345.md 2, 5, 6)."""

from __future__ import annotations

from hypothesis import given
from hypothesis import strategies as st

from emulator.chips.adxl345_map import REGISTER_MAP
from emulator.gpio import Pin
from emulator.regmap import Access

from .test_adxl345_support import G, make_bench

RW = {r.addr: r.mask for r in REGISTER_MAP if r.access is Access.RW}
READ_ONLY = [r.addr for r in REGISTER_MAP if r.access is Access.RO]
RESERVED = [a for a in range(0x100) if REGISTER_MAP.by_addr[a] is None
            or REGISTER_MAP.by_addr[a].access is Access.RSVD]

addresses = st.one_of(st.integers(0x1D, 0x39), st.sampled_from([0x00, 0x05, 0x1C, 0x3A, 0xFF]))
operations = st.lists(st.one_of(
    st.tuples(st.just("write"), addresses, st.integers(0, 255)),
    st.tuples(st.just("write"), st.sampled_from([0x2D, 0x38, 0x2E, 0x2C, 0x31]),
              st.integers(0, 255)),
    st.tuples(st.just("read"), addresses, st.integers(1, 12)),
    st.tuples(st.just("data"), st.just(0x32), st.just(6)),
    st.tuples(st.just("advance"), st.integers(0, 40_000_000), st.just(0)),
    st.tuples(st.just("ro_write"), st.sampled_from(READ_ONLY), st.integers(0, 255)),
    st.tuples(st.just("input"), st.integers(-20, 20), st.integers(-3, 3)),
), max_size=30)


def check_invariants(bench, written: dict[int, int], int1: Pin, int2: Pin) -> None:
    chip = bench.chip
    chip.sync()
    v = chip.regs.values
    status = v[0x39]
    entries = status & 0x3F
    assert 0 <= entries <= 32 and not status & 0x40  # FIFO_STATUS D6 reads 0 (2.3)
    assert len(chip.fifo) == entries
    assert v[0x00] == 0xE5
    assert not v[0x2B] & 0x80
    for addr, mask in RW.items():
        assert v[addr] == written.get(addr, REGISTER_MAP.by_addr[addr].reset) & mask
    mode = v[0x38] >> 6
    samples = v[0x38] & 0x1F
    assert bool(v[0x30] & 0x02) == (entries >= samples)  # watermark is a level (5.4)
    if mode:
        assert bool(v[0x30] & 0x80) == (entries > 0)
    else:
        assert entries == 0
    active = v[0x30] & v[0x2E]
    invert = 1 if v[0x31] & 0x20 else 0
    assert int1.value == (1 if active & ~v[0x2F] else 0) ^ invert
    assert int2.value == (1 if active & v[0x2F] else 0) ^ invert


@given(ops=operations)
def test_arbitrary_traffic_keeps_the_invariants(ops):
    bench = make_bench(seed=3)
    int1, int2 = Pin("INT1", bench.clock), Pin("INT2", bench.clock)
    bench.chip.connect_pin("INT1", int1)
    bench.chip.connect_pin("INT2", int2)
    written: dict[int, int] = {}
    for op, a, b in ops:
        if op == "write":
            bench.wr(a, b)
            if a in RW:
                written[a] = b
        elif op in ("read", "data"):
            data = bench.rd(a, b)
            assert len(data) == b
            for i, value in enumerate(data):
                if a + i in RESERVED:
                    assert value == 0
        elif op == "advance":
            bench.clock.advance(a)
        elif op == "ro_write":
            bench.chip.sync()
            before = list(bench.chip.regs.values)
            bench.chip.write_register(a, b)  # no bus time: nothing else may change
            assert bench.chip.regs.values == before
        else:
            bench.chip.set_constant_input((a * G / 4, b * G, G))
        check_invariants(bench, written, int1, int2)


@given(writes=st.lists(st.tuples(st.sampled_from(sorted(RW)), st.integers(0, 255)), max_size=20))
def test_spi_and_iic_writes_land_in_the_same_register_file(writes):
    bench = make_bench()
    spi = bench.board.add_spi(0, hz=1_000_000, mode=3)
    spi.attach(0, bench.chip.spi_port(), mode=3)
    dev = spi.device(0)
    expect = {addr: REGISTER_MAP.by_addr[addr].reset for addr in RW}
    for i, (addr, value) in enumerate(writes):
        if i % 2:
            dev.transfer(bytes([addr, value]))
        else:
            bench.wr(addr, value)
        expect[addr] = value & RW[addr]
    for addr, value in expect.items():
        assert bench.rd1(addr) == value
        assert dev.transfer(bytes([0x80 | addr, 0]))[1] == value or bench.chip.three_wire()
