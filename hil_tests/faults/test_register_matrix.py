"""Register faults, and the fault matrix over the HMC5883L driver: every register x {NACK,
stuck, garbage, delayed} ends in a value or an exception the driver documents, never a hang."""

import errno

import pytest

from drivers.hmc5883l import (
    ChipNotFoundError,
    HMC5883LDriver,
    HMC5883LError,
    MeasurementTimeout,
    WrongChipError,
)
from emulator.chips.base import I2CRegisterPort
from emulator.chips.hmc5883l import HMC5883L
from emulator.clock import VirtualClock
from emulator.errors import ConfigError
from emulator.faults import (
    RegisterDelay,
    RegisterGarbage,
    RegisterNack,
    RegisterStuck,
    fault_matrix,
)
from emulator.i2c import BusTimeoutError, I2CBus, I2CTiming

from .support import ADDRESS, bus_with_chip

VIRTUAL_LIMIT_NS = 60 * 10**9
DOCUMENTED_ERRNOS = {errno.EREMOTEIO, errno.ETIMEDOUT}


class Hang(Exception):
    """Raised from the clock when a driver call runs for a virtual minute."""


def _mag_bus(timeout_us=1000.0):
    clock = VirtualClock()
    bus = I2CBus(clock, I2CTiming.hardware(400_000), name="uav.i2c1")
    bus.set_timeout(timeout_us)
    chip = HMC5883L(clock, ideal=True, power_on_ns=-10**9)
    chip.set_constant_input((0.2, -0.1, 0.4))
    bus.attach(HMC5883L.ADDRESS, I2CRegisterPort(chip, HMC5883L.ADDRESS))
    return clock, bus, chip


class _Delay:
    def __init__(self, clock):
        self.clock = clock

    def delay_us(self, us):
        self.clock.advance(round(us * 1000))


def _run_driver(clock, bus):
    """What a firmware does with the part: probe, configure, read, measure once."""
    def hang():
        raise Hang(f"still running at {clock.now_ns} ns")

    guard = clock.schedule_after(VIRTUAL_LIMIT_NS, hang)
    try:
        driver = HMC5883LDriver(bus, delay=_Delay(clock), clock=_Clock(clock))
        driver.probe()
        driver.configure(rate_hz=75.0, mode="continuous")
        samples = [driver.read_fresh() for _ in range(3)]
        single = driver.measure_single()
        return [*samples, single]
    finally:
        guard.cancel()


class _Clock:
    def __init__(self, clock):
        self.clock = clock

    def monotonic_ns(self):
        return self.clock.now_ns


MATRIX = fault_matrix(HMC5883L)


def test_the_matrix_covers_every_declared_register_four_ways():
    names = {f.name for f in MATRIX}
    assert len(MATRIX) == 4 * len(HMC5883L.register_map)
    assert {"nack@IRA", "stuck@SR", "garbage@DXRA", "delayed@MR"} <= names
    assert {type(f) for f in MATRIX} == {RegisterNack, RegisterStuck, RegisterGarbage,
                                         RegisterDelay}
    assert all(f.address == HMC5883L.ADDRESS for f in MATRIX)


@pytest.mark.parametrize("fault", MATRIX, ids=lambda f: f.name)
def test_every_matrix_case_ends_in_a_defined_outcome(fault):
    clock, bus, _ = _mag_bus()
    fault.install(bus)
    try:
        samples = _run_driver(clock, bus)
    except HMC5883LError:
        pass
    except OSError as error:
        assert error.errno in DOCUMENTED_ERRNOS, error
    else:
        assert len(samples) == 4
        assert all(-32768 <= v <= 32767 for s in samples for v in s.raw)
    finally:
        fault.remove()


@pytest.mark.parametrize("name, expected", [
    ("nack@IRA", ChipNotFoundError),
    ("garbage@IRB", WrongChipError),
    ("stuck@SR", MeasurementTimeout),
    ("delayed@DXRA", BusTimeoutError),
])
def test_chosen_cases_end_as_the_driver_documents(name, expected):
    fault = next(f for f in fault_matrix(HMC5883L, seed=1) if f.name == name)
    clock, bus, _ = _mag_bus()
    fault.install(bus)
    with pytest.raises(expected):
        _run_driver(clock, bus)
    assert fault.injected >= 1


def test_without_faults_the_driver_reads_the_field():
    clock, bus, _ = _mag_bus()
    samples = _run_driver(clock, bus)
    assert samples[-1].gauss == pytest.approx((0.2, -0.1, 0.4), abs=2 / 1090)


def test_matrix_arguments_are_checked():
    with pytest.raises(ConfigError):
        fault_matrix(HMC5883L, kinds=("nack", "melted"))
    with pytest.raises(ConfigError):
        fault_matrix(HMC5883L, registers=[0x40])
    with pytest.raises(ConfigError):
        fault_matrix(object())
    assert [f.register for f in fault_matrix(HMC5883L, registers=["SR", 0x0A],
                                             kinds=("nack",))] == [0x09, 0x0A]
    assert len(fault_matrix(lambda clock: HMC5883L(clock), kinds=("stuck",))) == 13
    from emulator.chips.adxl345 import ADXL345
    accel = fault_matrix(lambda clock: ADXL345(clock, alt_address=True), kinds=("nack",))
    assert {f.address for f in accel} == {0x1D}


def test_register_nack_on_a_burst_read_lets_sda_go_from_that_register_on():
    _, bus, _ = bus_with_chip()
    fault = RegisterNack(ADDRESS, 0x04).install(bus)
    assert bus.write_read(ADDRESS, b"\x02", 4) == b"\x02\x03\xff\xff"
    with pytest.raises(OSError):
        bus.write_read(ADDRESS, b"\x04", 1)
    with pytest.raises(OSError):
        bus.write(ADDRESS, b"\x03\x10\x11")  # the second data byte goes to 0x04
    assert fault.injected == 3


def test_register_stuck_at_a_value_and_frozen():
    _, bus, chip = bus_with_chip()
    RegisterStuck(ADDRESS, 0x03, value=0x5A).install(bus)
    frozen = RegisterStuck(ADDRESS, 0x05).install(bus)
    assert bus.write_read(ADDRESS, b"\x03", 3) == b"\x5a\x04\x05"
    bus.write(ADDRESS, b"\x05\x66")
    assert chip.regs.peek(0x05) == 0x66  # the write reached the chip ...
    assert bus.write_read(ADDRESS, b"\x05", 1) == b"\x05"  # ... the reads do not show it
    assert frozen.injected == 1


def test_register_garbage_is_random_and_seeded():
    def reads(seed):
        _, bus, _ = bus_with_chip()
        RegisterGarbage(ADDRESS, 0x01, seed=seed).install(bus)
        return [bus.write_read(ADDRESS, b"\x00", 3) for _ in range(50)]

    first = reads(1)
    assert reads(1) == first and reads(2) != first
    assert all(r[0] == 0xA5 and r[2] == 0x02 for r in first)
    assert len({r[1] for r in first}) > 20


def test_register_faults_need_a_register_chip():
    _, bus, _ = bus_with_chip()

    class Bare:
        def i2c_start(self, read):
            return True

    bus.attach(0x31, Bare())
    with pytest.raises(ConfigError):
        RegisterNack(0x31, 0).install(bus)
    assert bus.devices[0x31].__class__ is Bare and bus.faults is None
