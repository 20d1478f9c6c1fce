"""The declared HMC5883L register map against the datasheet table, over the bus (§1.1, §2)."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from emulator.chips.hmc5883l import HMC5883L
from emulator.chips.hmc5883l_map import HMC5883L_MAP
from emulator.chips.hmc5883l_physics import HMC5883LErrors
from emulator.clock import VirtualClock
from emulator.errors import ConfigError, HardwareMisuseWarning, MisuseLog, NackError
from emulator.regmap import Access

from .test_hmc5883l_rig import ADDR, US, Bench

# datasheets/hmc5883l.md §2 (and §1.1 for the IDs), with the [model] writable masks of §2:
# addr: (name, access, reset, writable)
REFERENCE = {
    0x00: ("CRA", "R/W", 0x10, 0x7F),
    0x01: ("CRB", "R/W", 0x20, 0xE0),
    0x02: ("MR", "R/W", 0x01, 0x83),
    0x03: ("DXRA", "R", 0x00, 0x00),
    0x04: ("DXRB", "R", 0x00, 0x00),
    0x05: ("DZRA", "R", 0x00, 0x00),
    0x06: ("DZRB", "R", 0x00, 0x00),
    0x07: ("DYRA", "R", 0x00, 0x00),
    0x08: ("DYRB", "R", 0x00, 0x00),
    0x09: ("SR", "R", 0x00, 0x00),
    0x0A: ("IRA", "R", 0x48, 0x00),
    0x0B: ("IRB", "R", 0x34, 0x00),
    0x0C: ("IRC", "R", 0x33, 0x00),
}


def test_declared_map_matches_the_datasheet_table():
    declared = {r.addr: (r.name, r.access.value, r.reset, r.mask) for r in HMC5883L_MAP}
    assert declared == REFERENCE
    assert HMC5883L_MAP.size == 256 and HMC5883L_MAP.reserved_value == 0x00
    for reg in HMC5883L_MAP:
        assert reg.section.startswith("§"), reg.name
        assert reg.access in (Access.RW, Access.RO)


def test_identification_reads_H43():
    bench = Bench()
    assert bench.read(0x0A, 3) == b"H43"


@pytest.mark.parametrize("addr", sorted(REFERENCE))
def test_reset_value_over_the_bus(addr):
    # Read 1 ms after power-on, before the power-on measurement (56 ms, §3.4) changes anything.
    bench = Bench(settle=False)
    bench.wait_ms(1)
    assert bench.read1(addr) == REFERENCE[addr][2]


@pytest.mark.parametrize("addr", sorted(REFERENCE))
def test_writing_all_ones_changes_only_the_writable_bits(addr):
    bench = Bench(settle=False)
    bench.wait_ms(1)
    _, _, reset, writable = REFERENCE[addr]
    bench.write(addr, 0xFF)
    expected = (reset & ~writable) | (0xFF & writable)
    assert bench.read1(addr) == expected
    messages = " ".join(bench.messages())
    if writable == 0:
        assert "read-only" in messages
    else:
        assert ("undefined bits" in messages) == (writable != 0xFF)


def test_undefined_bits_are_dropped_and_reported():
    bench = Bench()
    bench.write(0x01, 0x3F)  # GN = 1 and b4:0 (must be 0)
    assert bench.read1(0x01) == 0x20
    assert any("CRB" in m and "0x1F" in m for m in bench.messages())


@pytest.mark.parametrize("addr", [0x0D, 0x10, 0x11, 0x12, 0x31, 0x32, 0x7F, 0xFF])
def test_invalid_addresses_read_zero_and_ignore_writes(addr):
    # §2: 0x0D-0xFF invalid; §6 items 9 and 15 (IDs at decimal 10 read as 0x10; 0x31/0x32).
    bench = Bench()
    bench.chip.sync()
    before = [bench.chip.regs.peek(a) for a in range(13)]
    bench.write(addr, 0x5A)
    assert bench.read1(addr) == 0x00
    assert [bench.chip.regs.peek(a) for a in range(13)] == before
    assert any(f"0x{addr:02X}" in m and "ignored" in m for m in bench.messages())
    assert any(f"0x{addr:02X}" in m and "returns 0x00" in m for m in bench.messages())


def test_only_0x1E_answers():
    # §0: fixed 7-bit address; §6 item 10 (8-bit 0x3C/0x3D) and item 20 (QMC5883L at 0x0D).
    bench = Bench()
    assert bench.bus.scan() == [ADDR]
    for wrong in (0x3C, 0x3D, 0x0D):
        with pytest.raises(NackError):
            bench.bus.write_read(wrong, b"\x0a", 3)
    assert HMC5883L.addresses() == (0x1E,)
    assert HMC5883L.ADDRESS == 0x1E


def test_no_acknowledge_until_200_us_after_power_on():
    # §3.3: power-on to ready for IIC, 200 us.
    bench = Bench(settle=False)
    with pytest.raises(NackError) as caught:
        bench.read(0x0A, 3)
    assert caught.value.errno == 121
    assert any("after power-on" in m for m in bench.messages())
    bench.until(200 * US)
    assert bench.read(0x0A, 3) == b"H43"


def test_markdown_table_lists_every_register():
    table = HMC5883L_MAP.markdown_table()
    for addr, (name, *_rest) in REFERENCE.items():
        assert f"| 0x{addr:02X} | {name} |" in table


@pytest.mark.parametrize(("option", "value"), [
    ("pointer_rule", "rev-e"), ("continuous_start", "6ms"), ("mr_after_single", 0x01),
    ("power_on_ns", 5), ("power_on_ns", 1.5), ("errors", "none"), ("rng", 42)])
def test_bad_options_name_the_argument(option, value):
    with pytest.raises(ConfigError) as caught:
        HMC5883L(VirtualClock(), **{option: value})
    assert option in str(caught.value) and repr(value) in str(caught.value)


def test_connect_pin_rejects_unknown_names():
    bench = Bench()
    with pytest.raises(ConfigError, match="name='INT1'"):
        bench.chip.connect_pin("INT1", object())


def test_explicit_errors_and_ideal_exclude_each_other():
    with pytest.raises(ConfigError, match="errors="):
        HMC5883L(VirtualClock(), ideal=True, errors=HMC5883LErrors())


def test_misuse_can_be_raised_as_warnings():
    # Hardware misuse behaves as the part would and is reported (BRIEF: nothing is lost).
    bench = Bench()
    bench.misuse.warn = True
    with pytest.warns(HardwareMisuseWarning, match="read-only IRA"):
        bench.write(0x0A, 0x00)
    assert bench.read(0x0A, 3) == b"H43"
    with pytest.warns(HardwareMisuseWarning, match="undefined bits 0x80"):
        bench.write(0x00, 0x90)
    assert bench.read1(0x00) == 0x10


def test_misuse_log_shared_with_the_rig():
    log = MisuseLog()
    chip = HMC5883L(VirtualClock(), misuse=log, name="mag")
    chip.clock.advance(1_000_000)
    chip.write_register(0x03, 0x12)
    assert log.messages() == ["mag: write 0x12 to read-only DXRA ignored"]


@given(writes=st.lists(st.tuples(st.integers(0, 255), st.binary(min_size=1, max_size=6)),
                       max_size=12))
def test_arbitrary_writes_keep_the_read_only_and_undefined_bits(writes):
    bench = Bench()
    for addr, data in writes:
        bench.write(addr, *data)
    assert bench.read(0x0A, 3) == b"H43"
    cra, crb, mr = bench.read(0x00, 3)
    assert cra & 0x80 == 0 and crb & 0x1F == 0 and mr & 0x7C == 0
    assert bench.sr() & 0xFC == 0
    for addr in (0x0D, 0x31, 0xFF):
        assert bench.read1(addr) == 0x00


def test_docs_table_is_the_generated_one():
    doc = Path(__file__).resolve().parents[2] / "docs" / "chips" / "hmc5883l.md"
    assert HMC5883L_MAP.markdown_table() in doc.read_text(encoding="utf-8")
