"""IIC and SPI front ends of the L3G4200D (l3g4200d.md section 2), and hardware-like misuse."""

from __future__ import annotations

import errno
import math
import struct

import pytest
from hypothesis import given
from hypothesis import strategies as st

from emulator.errors import NackError
from emulator.spi import SPIBus

from .test_l3g4200d_rig import SPI_CS, make_rig


def spinning_rig(**options):
    """A powered chip reading 11428, -11428, 22856 LSB (about +100, -100, +200 dps)."""
    rig = make_rig(ideal=True, turn_on_ms=0.0, **options)
    rig.chip.set_constant_input(tuple(math.radians(v * 8.75e-3) for v in (11428, -11428, 22856)))
    rig.power_on()
    return rig


# -- IIC ------------------------------------------------------------------------------------------
@pytest.mark.parametrize(("sdo", "address", "other"), [(0, 0x68, 0x69), (1, 0x69, 0x68)])
def test_address_follows_sdo_and_the_other_address_nacks(sdo: int, address: int,
                                                         other: int) -> None:
    rig = make_rig(sdo=sdo)
    assert rig.bus.write_read(address, b"\x0f", 1) == b"\xd3"
    with pytest.raises(NackError) as info:
        rig.bus.write_read(other, b"\x0f", 1)
    assert info.value.errno == errno.EREMOTEIO
    assert rig.bus.scan() == [address]


def test_auto_increment_bit_walks_the_output_registers() -> None:
    """Section 2.1 and 3.9: +100 dps = 0x2CA4, -100 dps = 0xD35C, +200 dps = 0x5948 at 250 dps."""
    rig = spinning_rig()
    assert rig.read(0xA8, 6) == bytes([0xA4, 0x2C, 0x5C, 0xD3, 0x48, 0x59])


def test_without_the_increment_bit_a_burst_repeats_one_register() -> None:
    """Section 2.1 and 9 item 1: reading 2 bytes at 0x28 gives OUT_X_L twice."""
    rig = spinning_rig()
    assert rig.read(0x28, 2) == bytes([0xA4, 0xA4])
    assert rig.read(0x29, 6) == bytes([0x2C] * 6)


def test_stop_between_pointer_write_and_read_keeps_the_pointer() -> None:
    """Section 2.1: Arduino drivers send STOP, START; the pointer and increment flag persist."""
    rig = spinning_rig()
    rig.bus.write(rig.address, b"\xa8")
    assert rig.bus.read(rig.address, 6) == bytes([0xA4, 0x2C, 0x5C, 0xD3, 0x48, 0x59])
    # the pointer went on to FIFO_CTRL_REG (0x00) and FIFO_SRC_REG (0x20 in bypass)
    assert rig.bus.read(rig.address, 2) == bytes([0x00, 0x20])
    rig.bus.write(rig.address, b"\x2f")  # no increment: FIFO_SRC_REG again and again
    assert rig.bus.read(rig.address, 2) == bytes([0x20, 0x20])


def test_pointer_wraps_at_the_end_of_the_7_bit_space() -> None:
    """Section 2.1 [I]: the pointer increments through reserved space and wraps 0x7F -> 0x00."""
    rig = make_rig()
    data = rig.read(0x80 | 0x7E, 0x13)
    assert data[:2] == b"\x00\x00"  # 0x7E, 0x7F reserved
    assert data[2 + 0x0F] == 0xD3  # 0x00.. then WHO_AM_I at 0x0F


def test_scan_finds_only_the_gyro() -> None:
    rig = make_rig()
    assert rig.bus.scan() == [0x69]


# -- SPI ------------------------------------------------------------------------------------------
def test_spi_read_commands_of_real_drivers() -> None:
    """Section 2.2: 0x8F reads WHO_AM_I, 0xE8 the output block, 0xE6 temp+status+XYZ (PX4)."""
    rig = spinning_rig()
    assert rig.spi.transfer(SPI_CS, b"\x8f\x00")[1:] == b"\xd3"
    assert rig.spi.transfer(SPI_CS, b"\xe8" + bytes(6))[1:] == bytes(
        [0xA4, 0x2C, 0x5C, 0xD3, 0x48, 0x59])
    block = rig.spi.transfer(SPI_CS, b"\xe6" + bytes(8))[1:]
    assert block[2:] == bytes([0xA4, 0x2C, 0x5C, 0xD3, 0x48, 0x59])


def test_spi_without_ms_bit_repeats_the_address() -> None:
    """Section 2.2: MS = 0 keeps the address fixed. Gotcha 9.1: IIC's 0x80 means read on SPI."""
    rig = spinning_rig()
    assert rig.spi.transfer(SPI_CS, b"\xa8" + bytes(4))[1:] == bytes([0xA4] * 4)


def test_spi_write_and_multi_byte_write() -> None:
    rig = make_rig()
    rig.spi_write(0x32, 0x01)
    rig.spi_write(0x33, 0x02, 0x03, 0x04, multi=True)
    assert rig.spi_read(0x32, 4) == bytes([0x01, 0x02, 0x03, 0x04])


def test_three_wire_spi_follows_sim() -> None:
    """Section 2.2: SIM = 1 makes SDI bidirectional; a 3-wire board reads only then."""
    rig = make_rig()
    bus = SPIBus(rig.clock, hz=8_000_000, mode=3)
    bus.attach(1, rig.chip.spi_port("3-wire"), mode=3)
    assert bus.transfer(1, b"\x8f\x00")[1:] == b"\xff"  # SIM = 0: the chip drives SDO only
    bus.transfer(1, b"\x23\x01")  # the write reaches the chip on SDI either way
    assert bus.transfer(1, b"\x8f\x00")[1:] == b"\xd3"
    assert rig.spi_read(0x0F) == b"\xff"  # and now the 4-wire wiring hears nothing on SDO


def test_spi_mode_0_master_garbles_and_is_reported() -> None:
    """Section 2.2: the chip is mode 3; a mode-0 master samples on the other edge."""
    rig = make_rig()
    rig.spi.set_mode(0)
    rig.spi.transfer(SPI_CS, b"\x8f\x00")
    assert any("mode 0" in m and "mode 3" in m for m in rig.spi.misuse.messages())


@given(reg=st.sampled_from([0x21, 0x22, 0x23, 0x25, 0x2E, 0x30, 0x32, 0x35, 0x38]),
       value=st.integers(0, 255), spi_first=st.booleans())
def test_both_front_ends_see_one_register_file(reg: int, value: int, spi_first: bool) -> None:
    if reg == 0x23:
        value &= ~0x01  # SIM = 1 would switch the chip to 3-wire (tested below)
    rig = make_rig()
    if spi_first:
        rig.spi_write(reg, value)
        assert rig.read1(reg) == value
    else:
        rig.write(reg, value)
        assert rig.spi_read(reg) == bytes([value])


@given(start=st.integers(0x20, 0x38), length=st.integers(1, 12), inc=st.booleans())
def test_iic_and_spi_bursts_agree(start: int, length: int, inc: bool) -> None:
    """Whatever the burst, both front ends return the same bytes at the same instant."""
    rigs = [spinning_rig(), spinning_rig()]
    for rig in rigs:
        rig.write(0x20, 0x07)  # power-down: the registers hold still
    iic = rigs[0].read(start | (0x80 if inc else 0), length)
    spi = rigs[1].spi_read(start, length, multi=inc)
    assert spi == iic


@given(reg=st.integers(0, 0x7F))
def test_single_reads_never_fail(reg: int) -> None:
    """The chip ACKs every sub-address (no NACK for reserved addresses, section 2.1 [I])."""
    rig = spinning_rig()
    assert len(rig.read(reg)) == 1


def test_bus_time_of_a_six_byte_read() -> None:
    """Section 8: START + 9 bytes + Sr + STOP at 400 kHz is about 0.21 ms."""
    rig = make_rig(hz=400_000)
    t0 = rig.clock.now_ns
    rig.raw()
    assert rig.clock.now_ns - t0 == pytest.approx(210_000, rel=0.03)


def test_ble_swaps_each_pair() -> None:
    """Section 5.3: BLE = 1 puts the high byte at the lower address."""
    rig = spinning_rig()
    rig.write(0x23, 0x40)
    assert struct.unpack(">hhh", rig.read(0xA8, 6)) == (11428, -11428, 22856)
    assert rig.read1(0x28) == 0x2C
