"""Line-level IIC: the firmware's bit-banged master on decoded SCL/SDA lines (UM10204 3.1)."""

import errno

import pytest
from hypothesis import given
from hypothesis import strategies as st

from emulator.clock import VirtualClock
from emulator.errors import ConfigError, NackError
from emulator.i2c_lines import I2CLines
from hil.profiles import BusConfig
from hil_tests.foundation.targets import ScriptedI2CTarget

from .helpers import (
    TEST_ADDRESS,
    BlockChip,
    bus_mcu,
    line_master,
    line_master_with,
    transaction_bus,
    transaction_bus_with,
)

STYLES = [BusConfig("alientek"), BusConfig("gy80", loop_count=6)]
IDS = ["alientek", "gy80"]


class NackingTarget(ScriptedI2CTarget):
    """A device that NACKs the data byte number ``nack_at`` of every write (as silicon counts)."""

    def i2c_start(self, read):
        self._written = 0
        return super().i2c_start(read)

    def i2c_write(self, data):
        self.events.append(("write", bytes(data)))
        accepted = 0
        for _ in data:
            if self._written == self.nack_at:
                return accepted
            self._written += 1
            accepted += 1
        return accepted


def coalesced(events):
    """Join consecutive byte events: the line bus delivers bytes one by one."""
    out = []
    for event in events:
        if out and event[0] in ("write", "read") and out[-1][0] == event[0]:
            out[-1] = (event[0], out[-1][1] + event[1])
        else:
            out.append(event)
    return out


def _both(bus_config, make_targets):
    """The same targets behind the transaction-level bus and behind decoded lines."""
    mcu_t, mcu_l = bus_mcu(bus_config), bus_mcu(bus_config)
    tx_targets, line_targets = make_targets(), make_targets()
    tx = transaction_bus_with(mcu_t, bus_config, tx_targets)
    _, master = line_master_with(mcu_l, bus_config, line_targets)
    return (tx, tx_targets, mcu_t), (master, line_targets, mcu_l)


@pytest.mark.parametrize("bus_config", STYLES, ids=IDS)
def test_decoded_calls_are_those_of_the_transaction_level_bus(bus_config):
    (tx, tx_dev, _), (master, line_dev, _) = _both(
        bus_config, lambda: {0x53: ScriptedI2CTarget(), 0x1E: ScriptedI2CTarget()})
    for bus in (tx, master):
        assert bus.write_read(0x53, b"\x32", 6) == bytes(range(0x32, 0x38))
        bus.write(0x1E, b"\x02\x01")
        assert bus.read(0x1E, 3) == bytes((0x03, 0x04, 0x05))
    for address in (0x53, 0x1E):
        assert coalesced(line_dev[address].events) == tx_dev[address].events


@pytest.mark.parametrize("bus_config", STYLES, ids=IDS)
def test_nacks_raise_the_linux_error_on_both_buses(bus_config):
    (tx, tx_dev, _), (master, line_dev, _) = _both(
        bus_config, lambda: {0x53: NackingTarget(nack_at=1)})
    for bus in (tx, master):
        with pytest.raises(OSError) as absent:
            bus.read(0x50, 2)
        assert absent.value.errno == errno.EREMOTEIO
        with pytest.raises(OSError) as data:
            bus.write(0x53, b"\x10\x20\x30")
        assert data.value.errno == errno.EREMOTEIO
    # the transaction-level bus offers the whole message at once; on the wires the master stops
    # after the NACKed byte, so the device never sees the third one
    offered = [("write", e[1][:2]) if e[0] == "write" else e for e in tx_dev[0x53].events]
    assert coalesced(line_dev[0x53].events) == offered


@pytest.mark.parametrize("bus_config", STYLES, ids=IDS)
def test_line_level_time_equals_the_transaction_model(bus_config):
    mcu_t, mcu_l = bus_mcu(bus_config), bus_mcu(bus_config)
    tx = transaction_bus(mcu_t, bus_config, {TEST_ADDRESS: BlockChip(mcu_t.clock)})
    lines, master = line_master(mcu_l, bus_config, {TEST_ADDRESS: BlockChip(mcu_l.clock)})
    tx.enable_log()
    lines.enable_log()
    spans = {}
    for bus, mcu in ((tx, mcu_t), (master, mcu_l)):
        spans[bus] = []
        for call, args in (("write_read", (b"\x20", 6)), ("write_read", (b"\x00", 1)),
                           ("write", (b"\x01\x5A\x6B",))):
            t0 = mcu.clock.now_ns
            getattr(bus, call)(TEST_ADDRESS, *args)
            spans[bus].append(mcu.clock.now_ns - t0)
    for a, b in zip(spans[tx], spans[master], strict=True):
        assert b == pytest.approx(a, rel=0.02)
    # the decoded log (START condition to STOP condition) holds what the bus logs
    for a, b in zip(tx.log, lines.log, strict=True):
        assert a.messages == b.messages and a.scl_clocks == b.scl_clocks


def test_clock_stretching_delays_a_master_that_waits_for_scl():
    bus_config = BusConfig("alientek")
    plain_mcu, mcu = bus_mcu(bus_config), bus_mcu(bus_config)
    _, plain = line_master(plain_mcu, bus_config, {TEST_ADDRESS: BlockChip(plain_mcu.clock)})
    lines, aware = line_master(mcu, bus_config, {TEST_ADDRESS: BlockChip(mcu.clock)},
                               clock_stretching=True)
    lines.stretch(TEST_ADDRESS, 20_000)
    assert aware.write_read(TEST_ADDRESS, b"\x20", 6) == \
        plain.write_read(TEST_ADDRESS, b"\x20", 6)
    # the device holds SCL after the ACK clock of both address bytes, of the register byte and
    # of the first five data bytes (none after the NACKed last one); each hold overlaps the
    # master's own delay before it releases SCL (delay_us(2) plus its call, about 2.5 us)
    extra = mcu.clock.now_ns - plain_mcu.clock.now_ns
    assert 8 * (20_000 - 2_500) <= extra <= 8 * 20_000


def test_a_master_that_ignores_stretching_misreads_a_stretching_device():
    bus_config = BusConfig("alientek")
    mcu = bus_mcu(bus_config)
    lines, master = line_master(mcu, bus_config, {TEST_ADDRESS: BlockChip(mcu.clock)})
    lines.stretch(TEST_ADDRESS, 20_000)
    expected = bytes(0x11 * (i + 1) for i in range(6))
    try:
        data = master.write_read(TEST_ADDRESS, b"\x20", 6)
    except OSError:
        return
    assert data != expected


def test_a_clock_held_too_long_times_out():
    bus_config = BusConfig("alientek")
    mcu = bus_mcu(bus_config)
    lines, master = line_master(mcu, bus_config, {TEST_ADDRESS: BlockChip(mcu.clock)},
                                clock_stretching=True, stretch_timeout_us=50)
    lines.stretch(TEST_ADDRESS, 200_000)
    with pytest.raises(OSError) as info:
        master.write_read(TEST_ADDRESS, b"\x20", 2)
    assert info.value.errno == errno.ETIMEDOUT


@pytest.mark.parametrize("bus_config", STYLES, ids=IDS)
def test_sda_shorted_low_is_reported_after_the_recovery_clocks(bus_config):
    mcu = bus_mcu(bus_config)
    lines, master = line_master(mcu, bus_config, {TEST_ADDRESS: BlockChip(mcu.clock)})
    lines.stuck_sda_low = True
    with pytest.raises(OSError) as info:
        master.read(TEST_ADDRESS, 1)
    assert info.value.errno == errno.EIO
    assert master.recoveries == 1


@pytest.mark.parametrize("bus_config", STYLES, ids=IDS)
def test_nine_clock_recovery_frees_a_device_stuck_in_a_read(bus_config):
    mcu = bus_mcu(bus_config)
    chip = BlockChip(mcu.clock)
    lines, master = line_master(mcu, bus_config, {TEST_ADDRESS: chip})
    master.write(TEST_ADDRESS, b"\x20")  # point at the data block, D0 = 0x11
    # an interrupted read (the MCU reset mid-byte): START, address+R, two data clocks
    master.start()
    master.send_byte((TEST_ADDRESS << 1) | 1)
    assert master.wait_ack()
    scl = lines.scl_line
    for _ in range(2):
        scl.value = 1
        scl.value = 0
    assert lines.sda == 0  # the device drives the third bit of 0x11 (a 0) and waits
    assert master.write_read(TEST_ADDRESS, b"\x00", 1) == b"\xa5"  # ID, after recovery
    assert master.recoveries == 1


@pytest.mark.parametrize("bus_config", STYLES, ids=IDS)
def test_a_read_must_take_at_least_one_byte(bus_config):
    mcu = bus_mcu(bus_config)
    lines, master = line_master(mcu, bus_config, {TEST_ADDRESS: BlockChip(mcu.clock)})
    edges = lines.scl_rising_edges
    with pytest.raises(ValueError, match="length"):
        master.read(TEST_ADDRESS, 0)
    assert lines.scl_rising_edges == edges  # refused before touching the bus
    assert master.write_read(TEST_ADDRESS, b"\x00", 1) == b"\xa5"


def test_line_bus_configuration_errors():
    lines = I2CLines(VirtualClock())
    lines.attach(0x53, ScriptedI2CTarget())
    with pytest.raises(ConfigError, match="address"):
        lines.attach(0x53, ScriptedI2CTarget())
    with pytest.raises(ConfigError, match="ns"):
        lines.stretch(0x53, -1)
    with pytest.raises(ConfigError, match="direction"):
        lines.sda_line.set_direction("sideways")


operations = st.lists(st.one_of(
    st.tuples(st.just("write"), st.integers(0, 0x2F), st.binary(min_size=1, max_size=4)),
    st.tuples(st.just("read_reg"), st.integers(0, 0x2F), st.integers(1, 8)),
    st.tuples(st.just("read"), st.integers(1, 8)),
), min_size=1, max_size=6)


@pytest.mark.parametrize("bus_config", STYLES, ids=IDS)
@given(ops=operations)
def test_any_access_sequence_gives_the_same_data_state_and_time(bus_config, ops):
    mcu_t, mcu_l = bus_mcu(bus_config), bus_mcu(bus_config)
    chip_t, chip_l = BlockChip(mcu_t.clock), BlockChip(mcu_l.clock)
    tx = transaction_bus(mcu_t, bus_config, {TEST_ADDRESS: chip_t})
    _, master = line_master(mcu_l, bus_config, {TEST_ADDRESS: chip_l})
    for bus, mcu in ((tx, mcu_t), (master, mcu_l)):
        results = []
        for op in ops:
            t0 = mcu.clock.now_ns
            if op[0] == "write":
                bus.write(TEST_ADDRESS, bytes((op[1],)) + op[2])
                results.append(None)
            elif op[0] == "read_reg":
                results.append(bus.write_read(TEST_ADDRESS, bytes((op[1],)), op[2]))
            else:
                results.append(bus.read(TEST_ADDRESS, op[1]))
            results.append(mcu.clock.now_ns - t0)
        if bus is tx:
            tx_results = results
    line_results = results
    for a, b in zip(tx_results, line_results, strict=True):
        if isinstance(a, int):
            assert b == pytest.approx(a, rel=0.02)
        else:
            assert a == b
    assert chip_t.regs.values == chip_l.regs.values
    assert chip_t.misuse.messages() == chip_l.misuse.messages()


def test_nack_error_is_an_oserror_like_the_bus_raises():
    assert issubclass(NackError, OSError)
