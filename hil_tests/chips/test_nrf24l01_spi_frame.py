"""The nRF24L01's one-call SPI frame (``NRF24L01Port.spi_frame``) is the three-call frame.

The same command streams, CE edges, waits and partner traffic run against two radios: one whose
bus hands it each frame in one call, and one behind a wrapper that only has ``spi_select``,
``spi_exchange`` and ``spi_deselect`` (so the bus takes the three-call frame). After every step
both show the same MISO bytes, registers, FIFOs, radio state, IRQ level, statistics, packets on
air, misuse reports with their times, and clock; an SCK above the part's maximum (§1.2) makes
the too-fast report part of the comparison. The radios run on the shared clock or on a
:class:`~emulator.clock.LocalClock` (the ground station's timeline).
"""

from __future__ import annotations

from dataclasses import asdict

from hypothesis import example, given, settings
from hypothesis import strategies as st

from emulator.chips import nrf24l01_regs as regs
from emulator.clock import LocalClock, VirtualClock
from emulator.errors import MisuseLog
from hil_tests.chips.test_nrf24l01_rig import (
    STATUS,
    US,
    ScriptedMedium,
    listen,
    make_radio,
    settle,
    setup,
)

# the commands of every packet first (register reads and writes, payload writes and reads),
# then the rest of the command set and any byte
PACKET_OPCODES = [0x07, 0x08, 0x17, 0x27, 0x20, 0x61, 0xA0, 0xB0, 0xA8]
OTHER_OPCODES = [0x50, 0x60, 0xE1, 0xE2, 0xE3, 0xFF, 0x0A, 0x2A, 0x31, 0x3D, 0x1D]
frames = st.tuples(st.just("spi"),
                   st.one_of(st.sampled_from(PACKET_OPCODES), st.sampled_from(OTHER_OPCODES),
                             st.integers(0, 255)),
                   st.binary(max_size=34))
operations = st.lists(st.one_of(
    frames, frames, frames,
    st.tuples(st.just("ce"), st.integers(0, 1)),
    st.tuples(st.just("wait"), st.integers(0, 3000)),
    st.tuples(st.just("partner"), st.sampled_from([4, 10, 32]), st.booleans()),
    st.tuples(st.just("listen"), st.sampled_from([4, 10, 32])),
    st.tuples(st.just("clear"), st.sampled_from([0x70, 0x40, 0x20, 0x10]))), max_size=50)


class ThreeCallFrames:
    """The port without its one-call frame: the bus selects, exchanges and deselects."""

    def __init__(self, port) -> None:
        self.port = port

    def spi_select(self) -> None:
        self.port.spi_select()

    def spi_exchange(self, data: bytes) -> bytes:
        return self.port.spi_exchange(data)

    def spi_deselect(self) -> None:
        self.port.spi_deselect()


class CountedFrames(ThreeCallFrames):
    """The port with its one-call frame, counting the frames it took."""

    def __init__(self, port) -> None:
        super().__init__(port)
        self.frames = 0

    def spi_frame(self, data: bytes, clock, start_ns: int, end_ns: int) -> bytes:
        self.frames += 1
        return self.port.spi_frame(data, clock, start_ns, end_ns)


def _bench(one_call: bool, local: bool, hz: int):
    clock = VirtualClock()
    medium = ScriptedMedium(clock)
    misuse = MisuseLog()
    dut = make_radio(LocalClock(clock) if local else clock, medium, "dut", misuse=misuse)
    partner = make_radio(clock, medium, "partner")
    for radio in (dut, partner):
        setup(radio, rate=2_000_000, ard_us=500, arc=1, width=None, dynamic=True,
              no_ack_cmd=True, ack_payloads=True)
    settle(clock)
    dut.bus.set_clock(hz)  # after set-up: the part reports a too-fast SCK once
    device = (CountedFrames if one_call else ThreeCallFrames)(dut.chip.port)
    dut.bus.replace_device(0, device)
    misuse.clear()
    return clock, medium, misuse, dut, partner, device


def _state(bench, reply: bytes | None) -> tuple:
    clock, medium, misuse, dut, _, _ = bench
    chip, port = dut.chip, dut.chip.port
    return (reply, list(chip.regs.values),
            [(e.payload, e.no_ack, e.pipe, e.pid) for e in chip._tx_fifo], list(chip._rx_fifo),
            chip.mode, chip.irq_level, dut.irq.value, asdict(chip.stats),
            [(r.time_ns, r.source, r.message) for r in misuse.records],
            clock.now_ns, dut.chip.clock.now_ns, dut.bus._carry_ps,
            [(p.sender.name, p.start_ns, p.bits, p.nbits) for p in medium.log],
            port._kind, port._x_start, port._pending, port._fast_reported)


def _step(bench, op) -> bytes | None:
    clock, _, _, dut, partner, _ = bench
    kind = op[0]
    if kind == "spi":
        return dut.bus.transfer(0, bytes((op[1],)) + op[2])
    if kind == "ce":
        dut.ce.value = op[1]
    elif kind == "wait":
        clock.advance(op[1] * US)
    elif kind == "partner":
        partner.load(bytes(op[1]), 0xB0 if op[2] else 0xA0)
        partner.wreg(STATUS, 0x70)
        partner.cmd(0xE1) if partner.chip.tx_fifo_level == 3 else partner.pulse()
    elif kind == "listen":
        dut.wreg(regs.RX_PW_P0, op[1])
        listen(dut)
    else:
        dut.wreg(STATUS, op[1])
    return None


RECEIVE_AND_SEND = [("listen", 10), ("wait", 200), ("partner", 10, True), ("wait", 1000),
                    ("spi", 0x27, b"\x40"), ("spi", 0x60, b"\xff"), ("spi", 0x61, b"\xff" * 10),
                    ("spi", 0x27, b"\x40"), ("spi", 0x61, b"\xff" * 3), ("ce", 0),
                    ("spi", 0x20, b"\x0e"), ("spi", 0xA0, b"0123456789"), ("ce", 1),
                    ("ce", 0), ("wait", 1000), ("spi", 0x08, b"\xff"), ("spi", 0x27, b"\x70")]


@settings(max_examples=max(150, settings.default.max_examples))
@example(RECEIVE_AND_SEND, False, 8_000_000)
@example(RECEIVE_AND_SEND, True, 8_000_000)
@example(RECEIVE_AND_SEND, True, 20_000_000)
@given(operations, st.booleans(), st.sampled_from([1_000_000, 8_000_000, 20_000_000]))
def test_one_call_frames_are_three_call_frames(ops, local, hz):
    one_call, three_calls = _bench(True, local, hz), _bench(False, local, hz)
    assert _state(one_call, None) == _state(three_calls, None)
    for op in ops:
        assert _state(one_call, _step(one_call, op)) == _state(three_calls, _step(three_calls, op))


def test_the_packet_commands_take_the_one_call_frame():
    bench = _bench(True, True, 8_000_000)
    for op in RECEIVE_AND_SEND:
        _step(bench, op)
    spi_ops = sum(1 for op in RECEIVE_AND_SEND if op[0] == "spi")
    # every frame of the script, and those of listen() and clear, goes through spi_frame
    assert bench[5].frames >= spi_ops
