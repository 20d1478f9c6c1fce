"""ADXL345 register map: every register against the datasheet table (adxl345.md 2.1-2.3)."""

from __future__ import annotations

import pathlib
import warnings

import pytest

from emulator.chips.adxl345 import ADXL345
from emulator.chips.adxl345_map import REGISTER_MAP
from emulator.clock import VirtualClock
from emulator.errors import ConfigError, HardwareMisuseWarning, MisuseLog
from emulator.regmap import Access

from .test_adxl345_support import make_bench

# DS Table 19 as adxl345.md 2.1 gives it, with the writable bits of 2.3 (bits shown as 0 are
# not writable): address -> (name, access, reset, writable mask).
DATASHEET = {
    0x00: ("DEVID", "R", 0xE5, 0x00),
    0x1D: ("THRESH_TAP", "R/W", 0x00, 0xFF),
    0x1E: ("OFSX", "R/W", 0x00, 0xFF),
    0x1F: ("OFSY", "R/W", 0x00, 0xFF),
    0x20: ("OFSZ", "R/W", 0x00, 0xFF),
    0x21: ("DUR", "R/W", 0x00, 0xFF),
    0x22: ("LATENT", "R/W", 0x00, 0xFF),
    0x23: ("WINDOW", "R/W", 0x00, 0xFF),
    0x24: ("THRESH_ACT", "R/W", 0x00, 0xFF),
    0x25: ("THRESH_INACT", "R/W", 0x00, 0xFF),
    0x26: ("TIME_INACT", "R/W", 0x00, 0xFF),
    0x27: ("ACT_INACT_CTL", "R/W", 0x00, 0xFF),
    0x28: ("THRESH_FF", "R/W", 0x00, 0xFF),
    0x29: ("TIME_FF", "R/W", 0x00, 0xFF),
    0x2A: ("TAP_AXES", "R/W", 0x00, 0x0F),
    0x2B: ("ACT_TAP_STATUS", "R", 0x00, 0x00),
    0x2C: ("BW_RATE", "R/W", 0x0A, 0x1F),
    0x2D: ("POWER_CTL", "R/W", 0x00, 0x3F),
    0x2E: ("INT_ENABLE", "R/W", 0x00, 0xFF),
    0x2F: ("INT_MAP", "R/W", 0x00, 0xFF),
    0x30: ("INT_SOURCE", "R", 0x02, 0x00),
    0x31: ("DATA_FORMAT", "R/W", 0x00, 0xEF),
    0x32: ("DATAX0", "R", 0x00, 0x00),
    0x33: ("DATAX1", "R", 0x00, 0x00),
    0x34: ("DATAY0", "R", 0x00, 0x00),
    0x35: ("DATAY1", "R", 0x00, 0x00),
    0x36: ("DATAZ0", "R", 0x00, 0x00),
    0x37: ("DATAZ1", "R", 0x00, 0x00),
    0x38: ("FIFO_CTL", "R/W", 0x00, 0xFF),
    0x39: ("FIFO_STATUS", "R", 0x00, 0x00),
}
RESERVED = range(0x01, 0x1D)
# Bits shown as 0 in writable registers (adxl345.md 2.2).
SHOWN_AS_ZERO = {0x2C: 0xE0, 0x2D: 0xC0, 0x31: 0x10, 0x2A: 0xF0}
DECLARED = [r for r in REGISTER_MAP if r.access is not Access.RSVD]
WRITABLE = [r for r in DECLARED if r.access is Access.RW]
READ_ONLY = [r for r in DECLARED if r.access is Access.RO]


def test_declared_map_is_the_datasheet_table():
    assert {r.addr for r in DECLARED} == set(DATASHEET)
    for reg in DECLARED:
        name, access, reset, writable = DATASHEET[reg.addr]
        assert (reg.name, reg.access.value, reg.reset, reg.mask) == (name, access, reset,
                                                                    writable), reg
    reserved = [r.addr for r in REGISTER_MAP if r.access is Access.RSVD]
    assert reserved == list(RESERVED)
    assert REGISTER_MAP["INT_SOURCE"].clear_on_read == 0x7C  # D6:D2 clear on read (6.1)


@pytest.mark.parametrize("reg", DECLARED, ids=lambda r: r.name)
def test_reset_value_over_iic(reg):
    bench = make_bench()
    assert bench.rd1(reg.addr) == reg.reset


def test_burst_of_whole_map_after_power_up():
    bench = make_bench()
    data = bench.rd(0x00, 0x40)
    expected = [DATASHEET[a][2] if a in DATASHEET else 0x00 for a in range(0x40)]
    assert list(data) == expected  # reserved and 0x3A-0x3F read 0x00 (2.2)


@pytest.mark.parametrize("reg", WRITABLE, ids=lambda r: r.name)
def test_writable_bits(reg):
    bench = make_bench()
    bench.wr(reg.addr, 0xFF)
    assert bench.rd1(reg.addr) == DATASHEET[reg.addr][3]
    bench.wr(reg.addr, 0x00)
    assert bench.rd1(reg.addr) == 0x00


@pytest.mark.parametrize("reg", READ_ONLY, ids=lambda r: r.name)
def test_write_to_read_only_register_is_ignored_and_reported(reg):
    bench = make_bench()
    bench.measure()
    bench.advance_ms(30)
    bench.chip.sync()
    before = bench.chip.regs.peek(reg.addr)
    bench.wr(reg.addr, before ^ 0xFF)
    bench.chip.sync()
    assert bench.chip.regs.peek(reg.addr) == before
    assert any(reg.name in m and "ignored" in m for m in bench.chip.misuse.messages())


def test_devid_write_warns_and_changes_nothing():
    misuse = MisuseLog(warn=True)
    bench = make_bench(misuse=misuse)
    with pytest.warns(HardwareMisuseWarning, match="DEVID"):
        bench.wr(0x00, 0x00)
    assert bench.rd1(0x00) == 0xE5


def test_reserved_addresses_read_zero_and_ignore_writes():
    bench = make_bench()
    for addr in (*RESERVED, *range(0x3A, 0x100)):
        bench.wr(addr, 0x5A)
        assert bench.rd1(addr) == 0x00
    messages = bench.chip.misuse.messages()
    assert len([m for m in messages if "reserved address" in m]) == len(RESERVED) + 0x100 - 0x3A


@pytest.mark.parametrize("logged", [False, True])
def test_reserved_reads_are_reported_only_with_the_option(logged):
    bench = make_bench(log_reserved_reads=logged)
    assert bench.rd(0x05, 2) == b"\x00\x00"
    assert bench.rd1(0x3C) == 0x00
    reads = [m for m in bench.chip.misuse.messages() if m.startswith("ADXL345: read of reserved")]
    assert len(reads) == (3 if logged else 0)


@pytest.mark.parametrize("policy", ["mask", "store"])
def test_bits_shown_as_zero_follow_the_option_and_are_reported(policy):
    bench = make_bench(unused_bits=policy)
    for addr, zero_bits in SHOWN_AS_ZERO.items():
        bench.wr(addr, zero_bits)
        assert bench.rd1(addr) == (zero_bits if policy == "store" else 0)
    reports = [m for m in bench.chip.misuse.messages() if "the datasheet shows as 0" in m]
    assert len(reports) == len(SHOWN_AS_ZERO)


def test_stored_zero_bits_have_no_effect():
    bench = make_bench(unused_bits="store")
    bench.wr(0x2C, 0xE0 | 0x0F)  # rate 3200 Hz with D7:D5 set
    assert bench.chip.odr_hz == 3200.0


def test_iic_multi_byte_write_and_read_auto_increment():
    bench = make_bench()
    bench.wr(0x1E, 0x01, 0x02, 0x03)  # OFSX, OFSY, OFSZ in one transaction (1.4)
    assert bench.rd(0x1E, 3) == b"\x01\x02\x03"
    assert bench.bus.read(bench.address, 2) == bytes([0x00, 0x00])  # pointer went on to 0x21


def test_read_without_pointer_write_uses_the_last_pointer():
    bench = make_bench()
    assert bench.bus.read(bench.address, 1) == b"\xe5"  # pointer 0x00 after power-up
    bench.wr(0x2C)  # pointer only
    assert bench.bus.read(bench.address, 1) == b"\x0a"


def test_burst_past_0x39_reads_zero():
    bench = make_bench()
    bench.wr(0x38, 0x9F)
    assert bench.rd(0x38, 4) == bytes([0x9F, 0x00, 0x00, 0x00])


def test_unknown_option_is_a_clear_error():
    with pytest.raises(ConfigError, match="range_g=16 is not allowed: an ADXL345 option"):
        ADXL345(VirtualClock(), range_g=16)


@pytest.mark.parametrize("option, value", [("supply_v", 5.0), ("unused_bits", "keep"),
                                           ("alt_address", "high"), ("ideal", 2),
                                           ("log_reserved_reads", None)])
def test_bad_option_values_name_the_option(option, value):
    with pytest.raises(ConfigError) as info:
        ADXL345(VirtualClock(), **{option: value})
    assert info.value.argument == option


def test_no_misuse_from_a_clean_bring_up():
    bench = make_bench(misuse=MisuseLog(warn=True))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert bench.rd1(0x00) == 0xE5
        bench.measure(data_format=0x0B, bw_rate=0x0A, fifo_ctl=0x90)
        bench.advance_ms(100)
        bench.sample()


def test_docs_table_is_generated_from_the_map():
    doc = pathlib.Path(__file__).parents[2] / "docs" / "chips" / "adxl345.md"
    assert REGISTER_MAP.markdown_table(collapse_reserved=True) in doc.read_text()
