"""smbus2- and spidev-compatible front ends on an emulated board."""

import errno

import pytest
import smbus2

from emulator.board import Board
from emulator.clock import VirtualClock
from emulator.errors import ConfigError
from emulator.linux import i2c_msg

from .targets import EchoSPITarget, ScriptedI2CTarget


@pytest.fixture
def board():
    b = Board("pi", VirtualClock())
    b.add_i2c(1).attach(0x53, ScriptedI2CTarget())
    b.add_spi(0).attach(0, EchoSPITarget())
    return b


def test_smbus_register_calls(board):
    bus = board.smbus(1)
    assert bus.read_byte_data(0x53, 0x10) == 0x10
    bus.write_byte_data(0x53, 0x10, 0xAB)
    assert bus.read_byte_data(0x53, 0x10) == 0xAB
    assert bus.read_word_data(0x53, 0x20) == 0x2120  # little endian, as SMBus words are
    bus.write_word_data(0x53, 0x20, 0x1234)
    assert bus.read_i2c_block_data(0x53, 0x20, 2) == [0x34, 0x12]
    bus.write_i2c_block_data(0x53, 0x30, [1, 2, 3])
    assert bus.read_i2c_block_data(0x53, 0x30, 3) == [1, 2, 3]
    bus.write_quick(0x53)
    bus.write_byte(0x53, 0x40)
    assert bus.read_byte(0x53) == 0x40


def test_smbus_nack_raises_eremoteio(board):
    with board.smbus(1) as bus, pytest.raises(OSError) as info:
        bus.read_byte_data(0x1D, 0x00)
    assert info.value.errno == errno.EREMOTEIO


def test_smbus_block_limits_match_smbus2(board):
    bus = board.smbus(1)
    with pytest.raises(ValueError, match="32"):
        bus.read_i2c_block_data(0x53, 0, 33)
    with pytest.raises(ValueError, match="255"):
        bus.write_byte_data(0x53, 0, 256)


def test_i2c_rdwr_with_real_smbus2_messages(board):
    bus = board.smbus(1)
    write = smbus2.i2c_msg.write(0x53, [0x05])
    read = smbus2.i2c_msg.read(0x53, 4)
    bus.i2c_rdwr(write, read)
    assert list(read) == [5, 6, 7, 8]


def test_i2c_rdwr_with_own_messages(board):
    bus = board.smbus(1)
    read = i2c_msg.read(0x53, 3)
    bus.i2c_rdwr(i2c_msg.write(0x53, [0x61]), read)
    assert bytes(read) == b"abc" and len(read) == 3


def test_unknown_bus_is_like_a_missing_device_file(board):
    with pytest.raises(FileNotFoundError, match="/dev/i2c-7"):
        board.smbus(7)
    spi = board.spidev()
    with pytest.raises(FileNotFoundError, match=r"spidev0\.3"):
        spi.open(0, 3)


def test_spidev_api(board):
    spi = board.spidev()
    spi.open(0, 0)
    spi.mode = 0
    spi.max_speed_hz = 1_000_000
    assert spi.xfer2([1, 2, 3]) == [0, 1, 2]
    assert spi.xfer([4]) == [3]
    spi.writebytes([9])
    assert spi.readbytes(2) == [9, 0]
    with pytest.raises(TypeError):
        spi.mode = 5
    spi.close()
    with pytest.raises(OSError):
        spi.xfer2([0])


def test_spidev_speed_sets_the_bus_time(board):
    spi = board.spidev()
    spi.open(0, 0)
    t0 = board.clock.now_ns
    spi.xfer2([0] * 10, 1_000_000)
    assert board.clock.now_ns - t0 == 10 * 8 * 1000


def test_board_misuse_errors_list_what_exists(board):
    with pytest.raises(ConfigError, match="'NRF_CE'"):
        board.add_pin("NRF_CE")
        board.pin("NRF_C")
    with pytest.raises(ConfigError, match=r"bus=3 is not allowed: one of this board's IIC"):
        board.i2c(3)
