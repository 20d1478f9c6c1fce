"""A run of single-register reads in one call (``I2CBus.read_registers_singly``) is the run of
general transactions.

With nothing logged, no fault installed and no clock event due before the run's last transaction
ends, the register port takes the whole run in one call (``I2CRegisterPort.
i2c_read_registers_singly``); a bus with its log on sends every transaction through
``I2CBus.transfer``, the general path's reference. Both must give the same bytes and errors, the
same chip state, the same virtual times and transaction counts and the same misuse reports, also
across clock events, a read that schedules one, chips that stop answering inside a run and the
HMC5883L's power-up NACKs.
"""

from __future__ import annotations

import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from drivers.hal import SIX_POINTERS, I2CSingleRegisterReads, read_samples_singly
from drivers.linux import LinuxI2C
from emulator.chips.base import I2CRegisterPort
from emulator.clock import VirtualClock
from emulator.errors import NackError
from emulator.i2c import I2CBus, I2CTiming
from emulator.motion import turntable
from emulator.rigs import paper_rig
from hil.chain import build_chain

from .paper_rig_reads import CHIPS, TIMINGS, run_operations
from .paper_rig_reads import WRITES as REGISTER_READ_WRITES
from .targets import InstantChip

# those writes, and the ADXL345's FIFO_CTL in stream and FIFO mode (adxl345.md 5.2; a data read
# pops an entry, 5.3) and back in bypass
WRITES = [*REGISTER_READ_WRITES, (0x53, 0x38, 0x80), (0x53, 0x38, 0x40), (0x53, 0x38, 0x00)]

# the data registers the firmware reads one by one (ADXL345 DATAX0.., L3G4200D OUT_X_L.. with
# and without the auto-increment bit, HMC5883L DXRA..), and runs that cross into other registers
FIRSTS = {0x53: (0x32, 0x30, 0x2D), 0x69: (0x28, 0xA8, 0x26), 0x1E: (0x03, 0x00, 0x07)}

operations = st.lists(st.one_of(
    st.tuples(st.just("run"), st.sampled_from(sorted(CHIPS)), st.integers(0, 2),
              st.integers(1, 6)),
    st.tuples(st.just("write"), st.integers(0, len(WRITES) - 1)),
    st.tuples(st.just("wait"), st.one_of(st.integers(0, 400_000), st.integers(0, 20_000_000))),
    # a clock event after the given delay: it does nothing, or a chip stops / starts answering
    st.tuples(st.just("event"), st.integers(0, 2_000_000),
              st.sampled_from([None, *sorted(CHIPS)])),
    # a time filter on a chip (as a sensor fault installs: it gets every synced span), or
    # someone listening to the DRDY and INT pins' edges (the chips keep events armed for them)
    st.tuples(st.just("filter"), st.sampled_from(sorted(CHIPS))),
    st.tuples(st.just("listen"), st.sampled_from(["HMC_DRDY", "L3G_DRDY", "ADXL_INT1"]))),
    min_size=1, max_size=30)


def _run(ops, general: bool, settled: bool):
    """The operations played on the paper rig, a run's (first, count) as its pointers."""
    ops = [("run", op[1], SIX_POINTERS[FIRSTS[op[1]][op[2]]][:op[3]]) if op[0] == "run" else op
           for op in ops]
    return run_operations(ops, general=general, settled=settled, writes=WRITES)


@settings(deadline=None, max_examples=60)
@given(operations, st.booleans())
# the HMC5883L answers from 200 us after power-on: the run's first transactions NACK
@example([("wait", 120_000), ("run", 0x1E, 0, 6), ("run", 0x1E, 0, 6)], False)
# a chip stops answering between two runs, and one starts answering again inside a wait
@example([("filter", 0x53), ("filter", 0x69), ("filter", 0x1E), ("listen", "HMC_DRDY"),
          ("write", 0), ("write", 1), ("write", 4), ("write", 9), ("wait", 20_000_000),
          ("run", 0x53, 0, 6), ("run", 0x69, 0, 6), ("run", 0x1E, 0, 6)], True)
@example([("write", 0), ("write", 1), ("write", 12), ("wait", 20_000_000), ("run", 0x53, 0, 6),
          ("run", 0x53, 0, 6), ("write", 13), ("wait", 20_000_000), ("run", 0x53, 0, 6)], True)
# someone starts listening to DRDY after the HMC5883L's last access: its next read arms the edge
@example([("write", 10), ("wait", 20_000_000), ("run", 0x1E, 0, 6), ("listen", "HMC_DRDY"),
          ("run", 0x1E, 0, 6), ("wait", 200_000_000)], True)
@example([("event", 30_000, 0x69), ("run", 0x69, 0, 6), ("run", 0x69, 1, 6)], True)
# measuring chips: every data register read in runs, ADXL345's DATA_READY, L3G4200D's BDU
@example([("write", 0), ("write", 1), ("write", 4), ("write", 6), ("write", 9),
          ("wait", 20_000_000), ("run", 0x53, 0, 6), ("run", 0x69, 0, 6), ("run", 0x1E, 0, 6),
          ("wait", 3_000_000), ("run", 0x69, 0, 3), ("run", 0x69, 0, 6)], True)
def test_a_run_in_one_call_gives_what_the_general_transactions_give(ops, settled):
    assert _run(ops, general=False, settled=settled) == _run(ops, general=True, settled=settled)


# -- the instants a chip sees -------------------------------------------------------------------
def _instant_run(general: bool, timing: I2CTiming, pointers: bytes, answers: int,
                 event_after_ns: int, repeats: int):
    """The run ``repeats`` times, the chip answering until its ``answers``-th read."""
    clock = VirtualClock()
    bus = I2CBus(clock, timing)
    chip = InstantChip(clock, answers, event_after_ns)
    port = I2CRegisterPort(chip, 0x40)
    bus.attach(0x40, port)
    if general:
        bus.enable_log()
    out = []
    for _ in range(repeats):
        try:
            out.append(bus.read_registers_singly(0x40, pointers))
        except NackError as error:
            out.append(str(error))
        out.append((clock.now_ns, bus._carry_ps, bus.transactions, port.pointer))
    return out, chip.calls


def _without_sr_acks(calls):
    """The general path's calls without the ACK of Sr's address (asked at the read's instant,
    with no event since the first ACK, so answered the same), which the one-call path does
    not ask."""
    return [call for call, following in zip(calls, [*calls[1:], None], strict=True)
            if not (call[0] == "ack" and following == ("read", call[1]))]


@settings(deadline=None)
@given(st.lists(st.integers(0, 7), min_size=1, max_size=8), st.sampled_from(sorted(TIMINGS)),
       st.integers(0, 12), st.integers(0, 3_000_000), st.integers(1, 3))
@example([5, 6, 7], "hw-100k", 12, 100_000, 1)  # the event falls due in the run's last read
@example([5, 6, 7], "hw-400k", 12, 10_000, 1)  # ... in the run's second transaction
@example([1, 2, 3], "hw-400k", 2, 0, 1)  # the third address NACKs
def test_the_chip_is_asked_and_read_at_the_general_transactions_instants(
        pointers, timing, answers, event_after_ns, repeats):
    """Each transaction of a run reaches the chip at the general path's instants, also when
    a read schedules an event inside the run and when an address NACKs in the middle."""
    fast_out, fast_calls = _instant_run(False, TIMINGS[timing], bytes(pointers), answers,
                                        event_after_ns, repeats)
    general_out, general_calls = _instant_run(True, TIMINGS[timing], bytes(pointers), answers,
                                              event_after_ns, repeats)
    assert fast_out == general_out
    # (transactions with an event due inside go through the general path in both)
    fast_calls, general_calls = _without_sr_acks(fast_calls), _without_sr_acks(general_calls)
    # STOP reaches the chip with the read in the one-call path, after the data byte (and any
    # event due meanwhile) in the general one
    assert [c for c in fast_calls if c[0] != "stop"] == \
        [c for c in general_calls if c[0] != "stop"]
    assert [c[0] for c in fast_calls].count("stop") == \
        [c[0] for c in general_calls].count("stop")


@given(st.lists(st.tuples(st.sampled_from(sorted(TIMINGS)), st.lists(st.integers(0, 7),
                                                                      min_size=1, max_size=6)),
                min_size=1, max_size=10))
def test_the_runs_instants_follow_the_carry_and_a_new_timing(runs):
    """The instants of a run are kept per run length and remainder carried in; setting the
    master's timing drops them: each run's instants, also after a change, are the general
    path's."""
    seen = []
    for general in (False, True):
        clock = VirtualClock()
        bus = I2CBus(clock, TIMINGS["hw-100k"])
        chip = InstantChip(clock, 1000, 0)
        bus.attach(0x40, I2CRegisterPort(chip, 0x40))
        if general:
            bus.enable_log()
        out = []
        for timing, pointers in runs:
            bus.timing = TIMINGS[timing]
            chip.calls = []
            out.append((bus.read_registers_singly(0x40, bytes(pointers)), clock.now_ns,
                        bus._carry_ps, [c for c in chip.calls if c[0] == "read"]))
        seen.append(out)
    assert seen[0] == seen[1]


def test_a_run_with_an_event_due_inside_goes_transaction_by_transaction():
    clock = VirtualClock()
    bus = I2CBus(clock, I2CTiming.hardware(100_000))
    chip = InstantChip(clock, 10, 0)
    bus.attach(0x40, I2CRegisterPort(chip, 0x40))
    fired = []
    clock.schedule_at(500_000, lambda: fired.append(clock.now_ns))
    assert bus.read_registers_singly(0x40, b"\x01\x02") == b"\x01\x02"
    # each transaction 39 bit times of 10 us: the first ends at 390 us (in one call), the
    # second's Sr address at 680 us, after the event, so it goes through transfer
    assert fired == [500_000]
    assert chip.calls == [("ack", 100_000), ("read", 290_000), ("stop", 290_000),
                          ("ack", 490_000), ("ack", 680_000), ("read", 680_000),
                          ("stop", 770_000)]
    assert clock.now_ns == 780_000 and bus.transactions == 2


# -- the HAL ------------------------------------------------------------------------------------
class _WriteReadOnly:
    """A master with ``write_read`` only: the HAL reads the six registers one call each."""

    def __init__(self, bus: I2CBus) -> None:
        self.bus = bus

    def write(self, address: int, data: bytes) -> None:
        self.bus.write(address, data)

    def read(self, address: int, length: int) -> bytes:
        return self.bus.read(address, length)

    def write_read(self, address: int, data: bytes, length: int) -> bytes:
        return self.bus.write_read(address, data, length)


@given(st.integers(0, 2), st.integers(1, 3), st.integers(0, 30_000_000))
def test_the_hal_gives_the_samples_reads_in_one_call_what_write_reads_give(first, samples,
                                                                            wait_ns):
    runs = []
    for one_call in (True, False):
        rig = paper_rig(4)
        rig.world.set_motion(turntable())
        bus = rig.uav.i2c(1)
        bus.write(0x69, bytes((0x20, 0x0F)))
        bus.write(0x53, bytes((0x2D, 0x08)))
        rig.clock.advance(wait_ns)
        master = bus if one_call else _WriteReadOnly(bus)
        seen = [read_samples_singly(master, address, FIRSTS[address][first], samples)
                for address in sorted(CHIPS)]
        runs.append((seen, rig.clock.now_ns, bus.transactions,
                     [(r.time_ns, r.message) for r in rig.misuse.records]))
    assert runs[0] == runs[1]
    assert isinstance(paper_rig(4).uav.i2c(1), I2CSingleRegisterReads)


class _FakeSMBus:
    """smbus2's ``i2c_rdwr`` on a table of register values (one pointer write, one read)."""

    def __init__(self) -> None:
        self.transactions = []

    def i2c_rdwr(self, *messages) -> None:
        pointer = bytes(messages[0])[0]
        self.transactions.append(pointer)
        messages[1].buf[0] = pointer ^ 0x5A


def test_the_linux_master_reads_a_run_one_transaction_per_register():
    smbus2 = __import__("smbus2")
    bus = _FakeSMBus()
    master = LinuxI2C(1, smbus=bus)
    messages_read = smbus2.i2c_msg.read
    assert messages_read  # the real i2c_msg is used
    assert isinstance(master, I2CSingleRegisterReads)
    assert read_samples_singly(master, 0x53, 0x32, 2) == bytes(r ^ 0x5A for r in range(0x32,
                                                                                      0x38)) * 2
    assert bus.transactions == list(range(0x32, 0x38)) * 2


# -- the drivers --------------------------------------------------------------------------------
# the chain's formats, and the others the drivers decode: ADXL345 left-justified (section 4.5),
# L3G4200D big-endian (BLE, section 3.4)
FORMATS = {"accel": [None, {"range_g": 4, "full_resolution": False, "justify_left": True}],
           "gyro": [None, {"odr_hz": 400, "big_endian": True}], "mag": [None]}


@pytest.mark.parametrize(("sensor", "setting"), [(sensor, setting) for sensor in FORMATS
                                                 for setting in FORMATS[sensor]])
@pytest.mark.parametrize("per_register", [True, False])
def test_a_drivers_samples_in_one_call_are_its_samples_one_by_one(sensor, setting,
                                                                  per_register):
    """``read_raw_samples(n)`` reads what ``n`` calls of ``read_raw`` read, at the same
    instants, leaving the chip and bus in the same state (the per-register samples go down as
    one run), and decodes them the same way in every data format."""
    runs = []
    for one_call in (True, False):
        chain = build_chain(7)
        driver = getattr(chain.uav, sensor)
        if setting is not None:
            driver.configure(**setting)
        bus = chain.rig.uav.i2c(1)
        seen = []
        for count in (1, 2, 3, 2):
            chain.rig.clock.advance(2_345_678)
            if one_call:
                seen.append(driver.read_raw_samples(count, per_register))
            else:
                seen.append([driver.read_raw(per_register) for _ in range(count)])
            seen.append((chain.rig.clock.now_ns, bus._carry_ps, bus.transactions))
        seen.append([(r.time_ns, r.message) for r in chain.rig.misuse.records])
        runs.append(seen)
    assert runs[0] == runs[1]
