"""ADXL345 front ends: IIC addressing, SPI command byte and wiring (adxl345.md 1.4, 1.5, 5.3)."""

from __future__ import annotations

import errno

import pytest

from emulator.chips.adxl345 import ADXL345
from emulator.errors import NackError

from .test_adxl345_support import make_bench


def spi_bench(hz: int = 2_000_000, wiring: str = "4-wire", bus_mode: int = 3, **options):
    bench = make_bench(**options)
    bus = bench.board.add_spi(0, hz=hz, mode=bus_mode)
    bus.attach(0, bench.chip.spi_port(wiring), mode=ADXL345.SPI_MODE)
    return bench, bus, bus.device(0)


def test_iic_address_follows_alt_address_pin():
    low = make_bench(alt_address=False)
    high = make_bench(alt_address=True)
    assert (low.address, high.address) == (0x53, 0x1D) == ADXL345.i2c_addresses()
    assert low.bus.write_read(0x53, b"\x00", 1) == b"\xe5"
    assert high.bus.write_read(0x1D, b"\x00", 1) == b"\xe5"


@pytest.mark.parametrize("alt, wrong", [(False, 0x1D), (True, 0x53)])
def test_wrong_address_is_nacked(alt, wrong):
    bench = make_bench(alt_address=alt)
    with pytest.raises(NackError) as info:
        bench.bus.write_read(wrong, b"\x00", 1)
    assert info.value.errno == errno.EREMOTEIO
    assert info.value.phase == "address"


def test_spi_single_and_multi_byte_reads():
    _, _, dev = spi_bench()
    assert dev.transfer(bytes([0x80, 0x00]))[1] == 0xE5  # R/W = 1, MB = 0 (1.5)
    assert dev.transfer(bytes([0xC0 | 0x2C, 0, 0]))[1:] == bytes([0x0A, 0x00])  # BW_RATE, POWER_CTL


def test_spi_write_without_read_flag_writes():
    bench, _, dev = spi_bench()
    dev.transfer(bytes([0x40 | 0x1E, 0x11, 0x22, 0x33]))  # MB write of OFSX..OFSZ
    assert bench.rd(0x1E, 3) == bytes([0x11, 0x22, 0x33])
    dev.transfer(bytes([0x1E, 0x00]))  # a "read" missing bit 7 is a write (8.2)
    assert bench.rd1(0x1E) == 0x00


def test_spi_without_mb_keeps_returning_the_addressed_register():
    bench, _, dev = spi_bench()
    bench.wr(0x1E, 0x11, 0x22, 0x33)
    assert dev.transfer(bytes([0x80 | 0x1E, 0, 0, 0]))[1:] == bytes([0x11, 0x11, 0x11])


def test_both_front_ends_share_one_register_file():
    bench, _, dev = spi_bench()
    bench.wr(0x24, 0x42)
    assert dev.transfer(bytes([0x80 | 0x24, 0]))[1] == 0x42
    dev.transfer(bytes([0x25, 0x17]))
    assert bench.rd1(0x25) == 0x17
    bench.measure()
    bench.advance_ms(50)
    spi_data = dev.transfer(bytes([0xC0 | 0x32]) + bytes(6))[1:]
    assert bench.rd(0x32, 6) == spi_data  # bypass: the same newest sample on both


def test_three_wire_needs_the_spi_bit():
    bench, _, dev = spi_bench(wiring="3-wire")
    assert dev.transfer(bytes([0x80, 0]))[1] == 0xFF  # part still drives SDO, not SDIO
    dev.transfer(bytes([0x31, 0x40]))  # DATA_FORMAT.SPI = 1: 3-wire
    assert dev.transfer(bytes([0x80, 0]))[1] == 0xE5
    assert bench.rd1(0x00) == 0xE5  # IIC unaffected by the SPI bit


def test_three_wire_bit_on_a_four_wire_board_hides_the_data():
    _, _, dev = spi_bench(wiring="4-wire")
    dev.transfer(bytes([0x31, 0x40]))
    assert dev.transfer(bytes([0x80, 0]))[1] == 0xFF  # gotcha 8.1.14


def test_wrong_spi_mode_garbles_devid_and_is_reported():
    _, bus, dev = spi_bench(bus_mode=1)  # samples on the other clock edge
    devid = dev.transfer(bytes([0x80, 0]))[1]
    assert devid != 0xE5
    assert any("expecting mode 3" in m for m in bus.misuse.messages())


def fifo_spi_bench(hz: int):
    bench, _, dev = spi_bench(hz=hz)
    bench.measure(data_format=0x0B, bw_rate=0x0A, fifo_ctl=0x80)  # stream
    bench.advance_ms(200)
    bench.chip.misuse.clear()
    return bench, dev


def spacing_reports(bench) -> list[str]:
    return [m for m in bench.chip.misuse.messages() if "5 us" in m]


def test_fast_spi_back_to_back_fifo_reads_break_the_5us_rule():
    bench, dev = fifo_spi_bench(5_000_000)
    dev.transfer(bytes([0xF2]) + bytes(6))
    dev.transfer(bytes([0xF2]) + bytes(6))  # next frame at once: 1.6 us of command byte
    assert len(spacing_reports(bench)) == 1


def test_fast_spi_with_a_5us_gap_keeps_the_rule():
    bench, dev = fifo_spi_bench(5_000_000)
    dev.transfer(bytes([0xF2]) + bytes(6))
    bench.board.delay_us(5)
    dev.transfer(bytes([0xF2]) + bytes(6))
    assert spacing_reports(bench) == []


def test_slow_spi_command_byte_is_gap_enough():
    bench, dev = fifo_spi_bench(1_600_000)  # one byte = 5 us (5.3)
    for _ in range(3):
        dev.transfer(bytes([0xF2]) + bytes(6))
    assert spacing_reports(bench) == []


@pytest.mark.parametrize("hz, reported", [(5_000_000, True), (1_000_000, False)])
def test_burst_through_fifo_status_at_pop_time(hz, reported):
    bench, dev = fifo_spi_bench(hz)
    before = bench.entries()
    status = dev.transfer(bytes([0xF2]) + bytes(8))[8]  # 0x32..0x39 in one frame
    assert status & 0x3F == before - 1  # the pop took effect at 0x37 -> 0x38
    assert bool(spacing_reports(bench)) is reported


def test_spi_data_read_pops_one_entry_at_cs_high():
    bench, dev = fifo_spi_bench(2_000_000)
    before = bench.entries()
    dev.transfer(bytes([0x80 | 0x32, 0]))  # one byte of X, MB = 0: still pops a whole entry
    assert bench.entries() == before - 1
