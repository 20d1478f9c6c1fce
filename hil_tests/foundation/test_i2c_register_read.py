"""The one-call register read of ``I2CBus.write_read`` is the general transaction's result.

With nothing logged, no fault installed and no clock event due before the transaction ends, a
register port takes a pointer read in one call (``I2CRegisterPort.i2c_read_register``); every
other case goes through ``I2CBus.transfer``. Logging sends every transaction through
``transfer``, so a rig with its bus log on is the general path's reference. Both must give the
same bytes and errors, the same chip state, the same virtual times and the same misuse reports,
also across clock events, chips that stop answering and the HMC5883L's power-up NACKs.
"""

from __future__ import annotations

from hypothesis import example, given, settings
from hypothesis import strategies as st

from emulator.chips.base import I2CRegisterPort
from emulator.clock import VirtualClock
from emulator.errors import NackError
from emulator.i2c import I2CBus, I2CTiming
from emulator.motion import turntable
from emulator.rigs import paper_rig

from .paper_rig_reads import CHIPS, TIMINGS, WRITES, run_operations
from .targets import InstantChip

operations = st.lists(st.one_of(
    st.tuples(st.just("read"), st.sampled_from(sorted(CHIPS)), st.integers(0, 0xFF),
              st.integers(1, 8)),
    st.tuples(st.just("write"), st.integers(0, len(WRITES) - 1)),
    st.tuples(st.just("wait"), st.one_of(st.integers(0, 400_000), st.integers(0, 20_000_000))),
    # a clock event after the given delay: it does nothing, or a chip stops / starts answering
    st.tuples(st.just("event"), st.integers(0, 2_000_000),
              st.sampled_from([None, *sorted(CHIPS)]))), min_size=1, max_size=30)


@settings(deadline=None, max_examples=60)
@given(operations, st.booleans())
# the HMC5883L answers from 200 us after power-on: the second example's first read has its
# address ACK before then and Sr's address after
@example([("read", 0x1E, 0x0A, 3), ("wait", 10_000), ("read", 0x1E, 0x0A, 1),
          ("wait", 150_000), ("read", 0x1E, 0x03, 6)], False)
@example([("wait", 120_000), ("read", 0x1E, 0x0A, 1), ("read", 0x1E, 0x0A, 1)], False)
@example([("event", 30_000, 0x69), ("read", 0x69, 0x0F, 1), ("read", 0x69, 0x0F, 1)], True)
@example([("write", 4), ("write", 6), ("wait", 20_000_000), ("read", 0x69, 0x28, 1),
          ("read", 0x69, 0x29, 1), ("read", 0x69, 0xA8, 6), ("read", 0x53, 0x32, 1)], True)
def test_the_one_call_read_gives_what_the_general_transaction_gives(ops, settled):
    assert run_operations(ops, general=False, settled=settled) == \
        run_operations(ops, general=True, settled=settled)


# -- the instants a chip sees -------------------------------------------------------------------
def _instant_bus(general: bool, timing: I2CTiming) -> tuple[I2CBus, InstantChip]:
    clock = VirtualClock()
    bus = I2CBus(clock, timing)
    chip = InstantChip(clock)
    bus.attach(0x40, I2CRegisterPort(chip, 0x40))
    if general:
        bus.enable_log()
    return bus, chip


@given(st.integers(0, 7), st.integers(1, 8), st.sampled_from(["hw-100k", "hw-400k", "bitbang"]),
       st.integers(1, 3), st.booleans())
def test_the_chip_is_asked_and_read_at_the_general_transactions_instants(
        pointer, length, timing_name, repeats, responding):
    timing = TIMINGS[timing_name]
    runs = []
    for general in (False, True):
        bus, chip = _instant_bus(general, timing)
        chip.responding = responding
        out, calls = [], []
        for _ in range(repeats):
            chip.calls = []
            try:
                out.append(bus.write_read(0x40, bytes((pointer,)), length))
            except NackError as error:
                out.append(str(error))
            out.append((bus.clock.now_ns, bus._carry_ps, bus.transactions))
            calls.append(chip.calls)
        runs.append((out, calls))
    (fast_out, fast_calls), (general_out, general_calls) = runs
    assert fast_out == general_out
    for fast, general in zip(fast_calls, general_calls, strict=True):
        # the general path asks for Sr's ACK too: with no event since the first, the chip's
        # answer cannot have changed, so the one-call read does not ask again
        if responding:
            assert [c[0] for c in general[:2]] == ["ack", "ack"]
            general = general[:1] + general[2:]
        # STOP comes with the read in the one-call path, after the data bytes in the general
        assert [c for c in fast if c[0] != "stop"] == [c for c in general if c[0] != "stop"]
        assert [c[0] for c in fast] == [c[0] for c in general]


@given(st.lists(st.tuples(st.sampled_from(sorted(TIMINGS)), st.integers(0, 7),
                          st.integers(1, 8)), min_size=1, max_size=12))
def test_the_one_call_reads_instants_follow_the_carry_and_a_new_timing(reads):
    """The one-call read keeps its instants per read length and remainder carried in; each
    read's instants, and those after the master's timing changes, are the general path's."""
    runs = []
    for general in (False, True):
        bus, chip = _instant_bus(general, TIMINGS["hw-100k"])
        seen = []
        for timing, pointer, length in reads:
            bus.timing = TIMINGS[timing]
            chip.calls = []
            seen.append((bus.write_read(0x40, bytes((pointer,)), length), bus.clock.now_ns,
                         bus._carry_ps, [c for c in chip.calls if c[0] == "read"]))
        runs.append(seen)
    assert runs[0] == runs[1]


def test_a_nacked_address_ends_the_one_call_read_as_the_general_transaction():
    results = []
    for general in (False, True):
        bus, chip = _instant_bus(general, I2CTiming.hardware(100_000))
        chip.responding = False
        try:
            bus.write_read(0x40, b"\x02", 2)
        except NackError as error:
            results.append((str(error), bus.clock.now_ns, bus.transactions, chip.calls))
    # START, the address byte and STOP at 100 kHz: 1 + 9 + 1 bit times of 10 us; no STOP call
    assert results[0] == results[1] == ("[Errno 121] no ACK from 0x40 (address)", 110_000, 1,
                                         [("ack", 100_000)])


def test_a_clock_event_inside_the_transaction_takes_the_general_path():
    bus, chip = _instant_bus(False, I2CTiming.hardware(100_000))
    fired = []
    bus.clock.schedule_at(250_000, lambda: fired.append(bus.clock.now_ns))
    assert bus.write_read(0x40, b"\x03", 1) == b"\x03"
    # general instants: the address ACKed at 100 us, Sr's address at 290 us (the event at 250 us
    # between them), the data byte and then STOP at 380 us
    assert chip.calls == [("ack", 100_000), ("ack", 290_000), ("read", 290_000),
                          ("stop", 380_000)]
    assert fired == [250_000] and bus.clock.now_ns == 390_000


# -- the L3G4200D's pins after its register accesses ---------------------------------------------
# CTRL_REG3 routes (I1_INT1, I1_BOOT, H_LACTIVE; I2_DRDY, I2_WTM, I2_ORUN, I2_EMPTY), CTRL_REG5
# (FIFO_EN, BOOT), FIFO_CTRL_REG (bypass, FIFO, stream; watermark 4), INT1_CFG (X high, Y high
# latched, none), INT1_THS_XL and CTRL_REG4 (BDU on and off)
GYRO_WRITES = [(0x22, 0x08), (0x22, 0x8F), (0x22, 0x6C), (0x22, 0x03), (0x22, 0x00),
               (0x24, 0x40), (0x24, 0x00), (0x24, 0x80), (0x2E, 0x24), (0x2E, 0x44),
               (0x2E, 0x00), (0x30, 0x02), (0x30, 0x48), (0x30, 0x00), (0x33, 0x10),
               (0x23, 0x80), (0x23, 0x00)]
gyro_operations = st.lists(st.one_of(
    st.tuples(st.just("read"), st.sampled_from([0x27, 0x28, 0x29, 0x2A, 0x2B, 0x2C, 0x2D, 0x2F,
                                                0x31, 0xA8]), st.sampled_from([1, 1, 2, 6])),
    st.tuples(st.just("write"), st.integers(0, len(GYRO_WRITES) - 1)),
    st.tuples(st.just("wait"), st.integers(0, 12_000_000))), min_size=1, max_size=40)
# each of these sequences shows a mistake a shortcut could make: a write that leaves the pins as
# they were (INT1_CFG releasing IA), a read clearing ZYXDA, a read popping the FIFO
PIN_EXAMPLES = [
    [("write", 1), ("write", 11), ("wait", 12_000_000), ("write", 13)],
    [("write", 0), ("wait", 12_000_000), ("read", 0x28, 1), ("read", 0x29, 1), ("read", 0x2A, 1),
     ("read", 0x2B, 1), ("read", 0x2C, 1), ("read", 0x2D, 1)],
    [("write", 3), ("write", 5), ("write", 8), ("wait", 30_000_000)]
    + [("read", register, 1) for register in range(0x28, 0x2E)] * 3,
]


@settings(deadline=None)
@given(gyro_operations)
@example(PIN_EXAMPLES[0])
@example(PIN_EXAMPLES[1])
@example(PIN_EXAMPLES[2])
def test_the_l3g4200d_pins_show_its_state_after_every_access(ops):
    """A read drives the pins only when it clears ZYXDA or pops the FIFO, a write after it
    has changed the settings: after every access the pins are what the state gives."""
    rig = paper_rig(5)
    rig.world.set_motion(turntable())
    bus = rig.uav.i2c(1)
    gyro = rig.chips["l3g4200d"]
    pins = (rig.uav.pin("L3G_INT1"), rig.uav.pin("L3G_DRDY"))
    bus.write(0x69, bytes((0x20, 0x0F)))  # 100 Hz, every axis
    rig.clock.advance(150_000_000)  # past the turn-on time: samples become ready
    for op in ops:
        if op[0] == "read":
            bus.write_read(0x69, bytes((op[1],)), op[2])
        elif op[0] == "write":
            bus.write(0x69, bytes(GYRO_WRITES[op[1]]))
        else:
            rig.clock.advance(op[1])
            gyro.sync()
        levels = [pin._level for pin in pins]
        gyro._pins_changed()
        assert [pin._level for pin in pins] == levels
