"""The HAL's Linux backend (drivers/linux.py) against fakes of smbus2, spidev and gpiod."""

import errno
import sys

import pytest
import smbus2
from hypothesis import given
from hypothesis import strategies as st

from drivers.hal import GPIOLine, I2CMaster, SPIDevice, is_nack
from drivers.linux import LinuxGPIO, LinuxI2C, LinuxSPI, LinuxTime

from .linux_fakes import (
    Direction,
    FakeSMBus,
    FakeSpiDev,
    Value,
    fake_gpiod_module,
    fake_spidev_module,
)

I2C_M_RD = smbus2.smbus2.I2C_M_RD


@pytest.fixture
def smbus():
    bus = FakeSMBus(1)
    bus.registers[0x53] = bytearray(range(256))
    return bus


def test_write_read_is_one_combined_transfer_with_a_repeated_start(smbus):
    i2c = LinuxI2C(1, smbus=smbus)
    assert isinstance(i2c, I2CMaster)
    assert i2c.write_read(0x53, b"\x32", 6) == bytes(range(0x32, 0x38))
    assert smbus.calls == [[(0x53, 0, b"\x32"), (0x53, I2C_M_RD, 6)]]


def test_write_and_read_are_one_message_each(smbus):
    i2c = LinuxI2C(1, smbus=smbus)
    i2c.write(0x53, bytes([0x2D, 0x08]))
    assert smbus.registers[0x53][0x2D] == 0x08
    assert i2c.read(0x53, 2) == bytes([0x00, 0x01])
    assert smbus.calls == [[(0x53, 0, b"\x2d\x08")], [(0x53, I2C_M_RD, 2)]]


@given(st.integers(0x08, 0x77), st.binary(min_size=1, max_size=32), st.integers(1, 32))
def test_every_register_read_maps_to_exactly_one_i2c_rdwr(address, data, length):
    bus = FakeSMBus(1)
    bus.registers[address] = bytearray(range(256))
    got = LinuxI2C(1, smbus=bus).write_read(address, data, length)
    assert bus.calls == [[(address, 0, data), (address, I2C_M_RD, length)]]
    start = data[0] + len(data) - 1
    assert got == bytes((start + i) % 256 for i in range(length))


def test_nack_propagates_as_oserror_121(smbus):
    i2c = LinuxI2C(1, smbus=smbus)
    with pytest.raises(OSError) as info:
        i2c.write_read(0x1E, b"\x0a", 3)
    assert info.value.errno == errno.EREMOTEIO and is_nack(info.value)


def test_opens_the_numbered_adapter_and_closes_it(monkeypatch):
    opened = []

    def make(bus):
        opened.append(FakeSMBus(bus))
        return opened[-1]

    monkeypatch.setattr(smbus2, "SMBus", make)
    i2c = LinuxI2C(1)
    assert opened[0].opened == 1
    i2c.close()
    assert opened[0].closed


def test_spi_opens_the_device_then_sets_mode_and_speed(monkeypatch):
    devices = []
    monkeypatch.setitem(sys.modules, "spidev", fake_spidev_module(devices))
    spi = LinuxSPI(0, 1, mode=0, hz=8_000_000)
    assert isinstance(spi, SPIDevice)
    dev = devices[0]
    assert dev.opened == (0, 1)
    assert dev.settings == [("mode", 0), ("max_speed_hz", 8_000_000)]
    assert spi.transfer(b"\x07\xff") == bytes([0xF8, 0x00])
    assert dev.transfers == [[0x07, 0xFF]]  # one xfer2: chip select held for the whole frame
    spi.close()
    assert dev.closed


def test_spi_injected_device_gets_mode_and_speed_too():
    dev = FakeSpiDev()
    dev.open(0, 0)
    LinuxSPI(0, 0, mode=3, hz=5_000_000, spi=dev)
    assert dev.settings == [("mode", 3), ("max_speed_hz", 5_000_000)]


def test_gpio_output_request_and_levels(monkeypatch):
    requests = []
    gpiod, line = fake_gpiod_module(requests)
    monkeypatch.setitem(sys.modules, "gpiod", gpiod)
    monkeypatch.setitem(sys.modules, "gpiod.line", line)
    ce = LinuxGPIO("/dev/gpiochip0", 25, "out", consumer="nrf-ce")
    assert isinstance(ce, GPIOLine)
    request = requests[0]
    assert (request.chip, request.consumer) == ("/dev/gpiochip0", "nrf-ce")
    assert request.config[25].direction is Direction.OUTPUT
    assert request.config[25].output_value is Value.INACTIVE  # CE starts low
    ce.value = 1
    assert ce.value == 1
    ce.value = 0
    assert ce.value == 0
    assert request.writes == [(25, Value.ACTIVE), (25, Value.INACTIVE)]
    ce.close()
    assert request.released


def test_gpio_input_reads_libgpiod_value_members_as_0_and_1(monkeypatch):
    requests = []
    gpiod, line = fake_gpiod_module(requests)
    monkeypatch.setitem(sys.modules, "gpiod", gpiod)
    monkeypatch.setitem(sys.modules, "gpiod.line", line)
    irq = LinuxGPIO("/dev/gpiochip0", 24)
    assert requests[0].config[24].direction is Direction.INPUT
    requests[0].levels[24] = Value.ACTIVE
    assert irq.value == 1
    requests[0].levels[24] = Value.INACTIVE  # a plain Enum member is truthy: must read 0
    assert irq.value == 0


def test_gpio_refuses_an_unknown_direction():
    with pytest.raises(ValueError, match="direction='output'"):
        LinuxGPIO("/dev/gpiochip0", 25, "output")


@pytest.mark.parametrize(("module", "make"), [
    ("smbus2", lambda: LinuxI2C(1)),
    ("spidev", lambda: LinuxSPI(0, 0)),
    ("gpiod", lambda: LinuxGPIO("/dev/gpiochip0", 25)),
])
def test_a_missing_library_names_the_package_to_install(monkeypatch, module, make):
    monkeypatch.setitem(sys.modules, module, None)
    with pytest.raises(ImportError, match=rf"needs '{module}': pip install {module}"):
        make()


def test_host_time_is_monotonic_and_delays_at_least_as_long_as_asked():
    host = LinuxTime()
    t0 = host.monotonic_ns()
    host.delay_us(200)
    assert host.monotonic_ns() - t0 >= 200_000
