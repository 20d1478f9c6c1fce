"""IIC bus: addressing, ACK/NACK, combined transactions, exact timing, the transaction log."""

import errno

import pytest
from hypothesis import given
from hypothesis import strategies as st

from emulator.clock import VirtualClock
from emulator.errors import ConfigError, NackError
from emulator.i2c import I2CBus, I2CTiming

from .targets import ScriptedI2CTarget


def make_bus(hz=400_000, **devices):
    clock = VirtualClock()
    bus = I2CBus(clock, I2CTiming.hardware(hz))
    for address, device in devices.items():
        bus.attach(int(address, 16), device)
    return clock, bus


def test_write_then_read_with_repeated_start():
    dev = ScriptedI2CTarget()
    _, bus = make_bus(**{"0x53": dev})
    assert bus.write_read(0x53, b"\x32", 6) == bytes(range(0x32, 0x38))
    assert dev.events == [("start", False), ("write", b"\x32"), ("start", True),
                          ("read", bytes(range(0x32, 0x38))), ("stop",)]


def test_absent_address_is_nacked_like_linux():
    clock, bus = make_bus()
    with pytest.raises(NackError) as info:
        bus.read(0x50, 2)
    assert isinstance(info.value, OSError)
    assert info.value.errno == errno.EREMOTEIO == 121
    # START + address byte + STOP at 400 kHz: 1 + 9 + 1 bit times of 2.5 us
    assert clock.now_ns == 11 * 2500


def test_data_nack_ends_the_transaction_with_stop():
    dev = ScriptedI2CTarget(nack_at=2)
    clock, bus = make_bus(**{"0x1e": dev})
    with pytest.raises(NackError, match="data byte 2"):
        bus.write(0x1E, b"\x00\x11\x22\x33")
    assert dev.events[-1] == ("stop",)
    # address + 3 bytes driven (the third NACKed), START and STOP
    assert clock.now_ns == (1 + 9 * 4 + 1) * 2500


def test_quick_write_probes_and_scan_finds_devices():
    _, bus = make_bus(**{"0x53": ScriptedI2CTarget(), "0x69": ScriptedI2CTarget()})
    assert bus.quick(0x53) and not bus.quick(0x54)
    assert bus.scan() == [0x53, 0x69]


def test_address_clash_and_bad_addresses_are_refused():
    _, bus = make_bus(**{"0x53": ScriptedI2CTarget()})
    with pytest.raises(ConfigError, match="already has"):
        bus.attach(0x53, ScriptedI2CTarget())
    for bad in (0x07, 0x78, -1, 300, "0x53"):
        with pytest.raises(ConfigError, match="0x08 to 0x77"):
            bus.attach(bad, ScriptedI2CTarget())


@pytest.mark.parametrize("bad", [0, 999, 2_000_000, 100_000.5, True])
def test_impossible_bus_rates_are_refused(bad):
    with pytest.raises(ConfigError, match="hz="):
        I2CTiming.hardware(bad)


def test_transaction_log_is_off_by_default_and_records_when_on():
    dev = ScriptedI2CTarget()
    clock, bus = make_bus(**{"0x53": dev})
    bus.write_read(0x53, b"\x00", 1)
    assert bus.log is None
    bus.enable_log()
    t0 = clock.now_ns
    bus.write_read(0x53, b"\x32", 6)
    (entry,) = bus.log
    assert (entry.start_ns, entry.end_ns) == (t0, clock.now_ns)
    assert entry.scl_clocks == 9 * (1 + 1 + 1 + 6)
    assert [m.read for m in entry.messages] == [False, True]
    assert entry.messages[1].data == bytes(range(0x32, 0x38))


def test_bitbang_timing_from_half_bit_cycles():
    timing = I2CTiming.bitbang(half_bit_cycles=180, cpu_hz=72_000_000)
    # 2 x 180 cycles at 72 MHz = 5 us per SCL clock
    assert timing.bit_period_ps == 5_000_000
    assert timing.transaction_ps(2, 3, 6) == (3 + 9 * 9) * 5_000_000


messages = st.lists(
    st.tuples(st.sampled_from([0x1E, 0x53, 0x69, 0x70]),
              st.one_of(st.binary(min_size=0, max_size=8), st.integers(0, 8))),
    min_size=1, max_size=4)


@given(st.lists(messages, min_size=1, max_size=6), st.sampled_from([100_000, 400_000]),
       st.sampled_from([None, 0, 1, 3]))
def test_any_transaction_sequence_keeps_the_bus_sound(transactions, hz, nack_at):
    devices = {"0x1e": ScriptedI2CTarget(), "0x53": ScriptedI2CTarget(nack_at=nack_at),
               "0x69": ScriptedI2CTarget(ack_address=False)}
    clock, bus = make_bus(hz, **devices)
    period_ps = 10**12 // hz
    for transaction in transactions:
        before_ps = clock.now_ns * 1000 + bus._carry_ps
        try:
            bus.transfer(transaction)
            completed = True
        except NackError:
            completed = False
        spent_ps = clock.now_ns * 1000 + bus._carry_ps - before_ps
        # the duration is an exact number of bit periods: 9 per byte plus S/Sr/P
        assert spent_ps % period_ps == 0
        bit_times = spent_ps // period_ps
        assert (bit_times - 1) % 9 in range(0, 9)
        if completed:
            segments = len(transaction)
            nbytes = sum(1 + (p if isinstance(p, int) else len(p)) for _, p in transaction)
            assert bit_times == segments + 1 + 9 * nbytes
        # every device that was started is stopped by the end of the transaction
        for dev in devices.values():
            assert not dev.open


@given(st.binary(min_size=1, max_size=4), st.integers(1, 16))
def test_write_read_fast_path_equals_general_transfer(data, length):
    a, b = ScriptedI2CTarget(), ScriptedI2CTarget()
    clock_a, bus_a = make_bus(100_000, **{"0x53": a})
    clock_b, bus_b = make_bus(100_000, **{"0x53": b})
    assert bus_a.write_read(0x53, data, length) == bus_b.transfer([(0x53, data),
                                                                   (0x53, length)])[0]
    assert clock_a.now_ns == clock_b.now_ns
    assert a.events == b.events
