"""The declared L3G4200D map against the reference table (l3g4200d.md section 3), over the bus.

The table below is transcribed from the reference, independently of the model's declarations.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from emulator.chips.l3g4200d import L3G4200D
from emulator.chips.l3g4200d_regs import REGISTER_MAP
from emulator.clock import VirtualClock
from emulator.errors import HardwareMisuseWarning, MisuseLog
from emulator.i2c import I2CBus

from .test_l3g4200d_rig import make_rig

# section 3: (address, name, access, reset after power-up as read over the bus)
REFERENCE_TABLE = [
    (0x0F, "WHO_AM_I", "R", 0xD3),
    (0x20, "CTRL_REG1", "RW", 0x07),
    (0x21, "CTRL_REG2", "RW", 0x00),
    (0x22, "CTRL_REG3", "RW", 0x00),
    (0x23, "CTRL_REG4", "RW", 0x00),
    (0x24, "CTRL_REG5", "RW", 0x00),
    (0x25, "REFERENCE", "RW", 0x00),
    (0x26, "OUT_TEMP", "R", None),       # "-": no value until the first conversion
    (0x27, "STATUS_REG", "R", 0x00),     # "0x00 after boot [I]"
    (0x28, "OUT_X_L", "R", None),
    (0x29, "OUT_X_H", "R", None),
    (0x2A, "OUT_Y_L", "R", None),
    (0x2B, "OUT_Y_H", "R", None),
    (0x2C, "OUT_Z_L", "R", None),
    (0x2D, "OUT_Z_H", "R", None),
    (0x2E, "FIFO_CTRL_REG", "RW", 0x00),
    (0x2F, "FIFO_SRC_REG", "R", 0x20),   # "0x20 (EMPTY) while in bypass [I]"
    (0x30, "INT1_CFG", "RW", 0x00),
    (0x31, "INT1_SRC", "R", 0x00),
    (0x32, "INT1_TSH_XH", "RW", 0x00),
    (0x33, "INT1_TSH_XL", "RW", 0x00),
    (0x34, "INT1_TSH_YH", "RW", 0x00),
    (0x35, "INT1_TSH_YL", "RW", 0x00),
    (0x36, "INT1_TSH_ZH", "RW", 0x00),
    (0x37, "INT1_TSH_ZL", "RW", 0x00),
    (0x38, "INT1_DURATION", "RW", 0x00),
]
DECLARED = {addr for addr, *_ in REFERENCE_TABLE}
RESERVED = [a for a in range(0x80) if a not in DECLARED]
RW_ADDRS = [a for a, _, access, _ in REFERENCE_TABLE if access == "RW"]
RO_ADDRS = [a for a, _, access, _ in REFERENCE_TABLE if access == "R"]
# registers whose write has effects a free write test must not trigger (power, boot, FIFO)
SIDE_EFFECT_FREE_RW = [a for a in RW_ADDRS if a not in (0x20, 0x24)]


def test_declared_map_is_the_reference_table() -> None:
    declared = [(r.addr, r.name) for r in REGISTER_MAP]
    assert declared == [(a, n) for a, n, _, _ in REFERENCE_TABLE]
    for addr, name, access, reset in REFERENCE_TABLE:
        reg = REGISTER_MAP[name]
        assert reg.addr == addr
        if access == "RW":
            assert reg.mask == 0xFF, f"{name}: every bit of an RW register reads back (section 3)"
        else:
            assert reg.read_only, name
        if reset is not None:
            assert reg.reset == reset, name
        assert reg.section.startswith("l3g4200d.md §"), name


@pytest.mark.parametrize(("addr", "name", "access", "reset"), REFERENCE_TABLE)
def test_reset_values_over_the_bus(addr: int, name: str, access: str, reset: int | None) -> None:
    rig = make_rig()
    value = rig.read1(addr)
    if reset is not None:
        assert value == reset, f"{name} reads 0x{value:02X}"
    else:
        assert value == 0x00, f"{name}: power-down outputs read 0 (section 9 item 4)"


def test_reserved_addresses_read_zero_and_ignore_writes() -> None:
    rig = make_rig()
    for addr in RESERVED:
        assert rig.read1(addr) == 0x00
        rig.write(addr, 0xA5)
        assert rig.read1(addr) == 0x00
    assert len(rig.misuse.records) == len(RESERVED)
    assert all("reserved" in r.message for r in rig.misuse.records)


def test_who_am_i_write_is_ignored_and_reported() -> None:
    rig = make_rig()
    rig.write(0x0F, 0xD4)
    assert rig.read1(0x0F) == 0xD3
    assert rig.misuse.messages() == ["L3G4200D: write 0xD4 to read-only WHO_AM_I ignored"]


@pytest.mark.parametrize("addr", RO_ADDRS)
def test_read_only_registers_ignore_writes(addr: int) -> None:
    rig = make_rig()
    before = rig.read1(addr)
    rig.write(addr, before ^ 0xFF)
    assert rig.read1(addr) == before
    assert len(rig.misuse.records) == 1


@given(addr=st.sampled_from(SIDE_EFFECT_FREE_RW), value=st.integers(0, 255))
def test_rw_registers_read_back_every_bit(addr: int, value: int) -> None:
    rig = make_rig()
    rig.write(addr, value)
    assert rig.read1(addr) == value


@pytest.mark.parametrize(("addr", "value", "bits"),
                         [(0x21, 0xC0, "0xC0"), (0x23, 0x08, "0x08"), (0x24, 0x20, "0x20")])
def test_must_be_zero_bits_are_kept_and_reported(addr: int, value: int, bits: str) -> None:
    """Section 3.2/3.4/3.5: bits to be written 0; e.g. sAPI's 0x08 'BDU' (section 9 item 6)."""
    rig = make_rig()
    rig.write(addr, value)
    assert rig.read1(addr) == value
    assert any(f"bits {bits} must be written 0" in m for m in rig.misuse.messages())


def test_boot_bit_self_clears_and_keeps_the_other_bits() -> None:
    rig = make_rig(boot_ms=5.0)
    rig.write(0x24, 0x80 | 0x13)
    assert rig.read1(0x24) == 0x93
    rig.clock.advance(5_000_000)
    assert rig.read1(0x24) == 0x13


def test_writes_with_auto_increment_fill_consecutive_registers() -> None:
    """Section 2.1: auto-increment applies to writes (ST's Linux driver writes CTRL_REG1..5)."""
    rig = make_rig()
    rig.write(0x80 | 0x32, 0x12, 0x34, 0x05, 0x06, 0x7F, 0x08, 0x09)
    assert rig.read(0x80 | 0x32, 7) == bytes([0x12, 0x34, 0x05, 0x06, 0x7F, 0x08, 0x09])
    rig.write(0x33, 0x55, 0x66)  # no increment: both bytes land in INT1_TSH_XL
    assert rig.read(0x80 | 0x32, 3) == bytes([0x12, 0x66, 0x05])


def test_docs_table_is_generated_from_the_map() -> None:
    doc = Path(__file__).resolve().parents[2] / "docs" / "chips" / "l3g4200d.md"
    assert REGISTER_MAP.markdown_table() in doc.read_text()


def test_ids_and_addresses() -> None:
    assert L3G4200D.i2c_addresses() == (0x68, 0x69)
    rig = make_rig(sdo=0)
    assert rig.chip.i2c_address == 0x68
    assert rig.read1(0x0F) == 0xD3


def test_misuse_becomes_a_warning_when_asked() -> None:
    """A driver developer's view: MisuseLog(warn=True) turns each record into a warning."""
    clock = VirtualClock()
    chip = L3G4200D(clock, misuse=MisuseLog(warn=True), power_on_ns=0)
    bus = I2CBus(clock)
    bus.attach(chip.i2c_address, chip.i2c_port())
    with pytest.warns(HardwareMisuseWarning, match="reserved address 0x05"):
        bus.write(0x69, b"\x05\x01")  # PX4's L3GD20H I2C-disable write (section 9 item 14)
    with pytest.warns(HardwareMisuseWarning, match="ST=10 is not allowed"):
        bus.write(0x69, b"\x23\x04")
