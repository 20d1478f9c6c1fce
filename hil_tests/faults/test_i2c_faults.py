"""IIC faults: NACKs, read bit errors, clock stretching against the master's timeout, a stuck SDA
and the nine-clock recovery."""

import errno

import pytest

from emulator.errors import ConfigError, NackError
from emulator.faults import (
    AddressNack,
    ByteNack,
    ClockStretch,
    FaultTiming,
    ReadBitErrors,
    StuckSDA,
)
from emulator.i2c import ArbitrationLostError, BusTimeoutError, I2CTiming

from .support import ADDRESS, bus_with_chip

BIT_NS = 10_000  # 100 kHz


def test_address_nack_in_its_window_only():
    clock, bus, _ = bus_with_chip()
    fault = AddressNack(ADDRESS, FaultTiming(at_s=0.001, for_s=0.001)).install(bus)
    assert bus.write_read(ADDRESS, b"\x00", 1) == b"\xa5"
    clock.advance_to(1_000_000)
    with pytest.raises(NackError) as error:
        bus.write_read(ADDRESS, b"\x00", 1)
    assert error.value.errno == errno.EREMOTEIO and error.value.phase == "address"
    clock.advance_to(2_000_000)
    assert bus.write_read(ADDRESS, b"\x00", 1) == b"\xa5"
    assert fault.injected == 1


def test_address_nack_spends_the_address_and_stop_only():
    clock, bus, _ = bus_with_chip()
    AddressNack(ADDRESS).install(bus)
    with pytest.raises(NackError):
        bus.write_read(ADDRESS, b"\x00", 1)
    # START + address byte (9 clocks) + STOP, one bit time each at 100 kHz
    assert clock.now_ns == 11 * BIT_NS


def test_byte_nack_stops_the_write_and_the_register_keeps_its_value():
    _, bus, chip = bus_with_chip()
    fault = ByteNack(ADDRESS, byte=1).install(bus)
    with pytest.raises(NackError) as error:
        bus.write(ADDRESS, bytes((0x05, 0x77)))
    assert error.value.phase == "data byte 1"
    assert chip.regs.peek(0x05) == 0x05
    assert bus.write_read(ADDRESS, b"\x05", 1) == b"\x05"  # one-byte writes pass
    assert fault.injected == 1


def test_pointer_nack_makes_a_register_read_fail():
    _, bus, _ = bus_with_chip()
    ByteNack(ADDRESS, byte=0).install(bus)
    with pytest.raises(NackError) as error:
        bus.write_read(ADDRESS, b"\x03", 2)
    assert error.value.phase == "data byte 0"


def test_read_bit_errors_flip_exactly_the_bits_asked():
    _, bus, _ = bus_with_chip()
    fault = ReadBitErrors(ADDRESS, bits=3, seed=5).install(bus)
    for _ in range(20):
        data = bus.write_read(ADDRESS, b"\x01", 6)
        flipped = sum(bin(a ^ b).count("1") for a, b in zip(data, range(1, 7), strict=True))
        assert flipped == 3
    assert fault.injected == 20


def test_stretch_within_the_timeout_only_costs_time():
    clock, bus, _ = bus_with_chip()
    plain = clock.now_ns
    bus.write_read(ADDRESS, b"\x01", 2)
    plain = clock.now_ns - plain
    ClockStretch(ADDRESS, stretch_us=500).install(bus)
    bus.set_timeout(1000)
    start = clock.now_ns
    assert bus.write_read(ADDRESS, b"\x01", 2) == b"\x01\x02"
    assert clock.now_ns - start == plain + 500_000


def test_stretch_beyond_the_timeout_abandons_the_transaction():
    clock, bus, _ = bus_with_chip()
    fault = ClockStretch(ADDRESS, stretch_us=5000).install(bus)
    bus.set_timeout(1000)
    bus.enable_log()
    with pytest.raises(BusTimeoutError) as error:
        bus.write_read(ADDRESS, b"\x01", 2)
    assert error.value.errno == errno.ETIMEDOUT
    assert isinstance(error.value, OSError) and error.value.address == ADDRESS
    # START+addr, pointer, Sr+addr (3 bytes + 2 bit times), the 1 ms timeout, STOP
    assert clock.now_ns == 3 * 9 * BIT_NS + 2 * BIT_NS + 1_000_000 + BIT_NS
    assert bus.log[-1].error == "timeout" and bus.log[-1].nack
    assert fault.injected == 1 and bus.transactions == 1


def test_without_a_timeout_the_master_waits_the_whole_stretch():
    clock, bus, _ = bus_with_chip()
    ClockStretch(ADDRESS, stretch_us=50_000).install(bus)
    assert bus.timeout_us is None
    assert bus.write_read(ADDRESS, b"\x01", 1) == b"\x01"
    assert clock.now_ns > 50_000_000


def test_bad_timeout_is_refused():
    _, bus, _ = bus_with_chip()
    for bad in (0, -1, "1", True):
        with pytest.raises(ConfigError):
            bus.set_timeout(bad)


def test_stuck_sda_fails_every_transaction_until_recovery():
    clock, bus, _ = bus_with_chip()
    fault = StuckSDA(FaultTiming(at_s=0.001)).install(bus)
    assert bus.write_read(ADDRESS, b"\x00", 1) == b"\xa5"
    clock.advance_to(1_000_000)
    for _ in range(3):
        with pytest.raises(ArbitrationLostError) as error:
            bus.write_read(ADDRESS, b"\x00", 1)
        assert error.value.errno == errno.EAGAIN
    with pytest.raises(ArbitrationLostError):
        bus.quick(ADDRESS)
    before = clock.now_ns
    assert bus.recover() is True
    assert clock.now_ns - before == 10 * BIT_NS  # nine SCL clocks and a STOP
    assert bus.write_read(ADDRESS, b"\x00", 1) == b"\xa5"
    assert fault.injected == 1 and fault.blocked == 4 and bus.recoveries == 1


def test_arbitration_is_lost_at_the_first_one_bit_of_the_address():
    clock, bus, _ = bus_with_chip()
    StuckSDA().install(bus)
    clock.advance(0)
    start = clock.now_ns
    with pytest.raises(ArbitrationLostError):
        bus.write(ADDRESS, b"\x00")  # 0x2A << 1 = 0b0101_0100: first 1 at bit 1
    assert clock.now_ns - start == BIT_NS + 2 * BIT_NS


def test_a_held_cause_survives_recovery_until_its_window_ends():
    clock, bus, _ = bus_with_chip()
    StuckSDA(FaultTiming(at_s=0.001, for_s=0.002), hold=True).install(bus)
    clock.advance_to(1_500_000)
    assert bus.recover() is False
    with pytest.raises(ArbitrationLostError):
        bus.read(ADDRESS, 1)
    clock.advance_to(3_000_000)
    with pytest.raises(ArbitrationLostError):
        bus.read(ADDRESS, 1)  # the cause ended, but nobody clocked the slave free yet
    assert bus.recover() is True
    assert bus.read(ADDRESS, 1) == b"\xa5"


def test_repeated_windows_stick_again():
    clock, bus, _ = bus_with_chip()
    fault = StuckSDA(FaultTiming(at_s=0.001, for_s=0.001, every_s=0.010)).install(bus)
    for k in range(3):
        clock.advance_to(1_000_000 + k * 10_000_000)
        assert bus.sda_stuck
        bus.recover()
    assert fault.injected == 3


def test_bitbang_recovery_spends_nine_of_its_clocks():
    clock, bus, _ = bus_with_chip()
    bus.set_timing(I2CTiming.bitbang(90))
    period_ps = bus.timing.bit_period_ps
    start = clock.now_ns
    bus.recover()
    assert clock.now_ns - start == (10 * period_ps) // 1000


def test_removing_the_faults_restores_the_device_and_the_fast_path():
    _, bus, _ = bus_with_chip()
    port = bus.devices[ADDRESS]
    faults = [AddressNack(ADDRESS, FaultTiming(at_s=1.0)).install(bus),
              ReadBitErrors(ADDRESS, timing=FaultTiming(at_s=1.0)).install(bus),
              StuckSDA(FaultTiming(at_s=1.0)).install(bus)]
    assert bus.devices[ADDRESS] is not port and bus.faults is not None
    for fault in faults:
        fault.remove()
    assert bus.devices[ADDRESS] is port and bus.faults is None


def test_a_fault_needs_a_device_and_installs_once():
    _, bus, _ = bus_with_chip()
    with pytest.raises(ConfigError) as error:
        AddressNack(0x50).install(bus)
    assert error.value.argument == "address"
    fault = AddressNack(ADDRESS).install(bus)
    with pytest.raises(ConfigError):
        fault.install(bus)
    with pytest.raises(ConfigError):
        AddressNack(ADDRESS).install("bus")
