"""Property tests: arbitrary SPI command streams, CE edges and time never break the chip's
invariants (nrf24l01.md §2.9, §2.13, §4.11), and ESB over any loss pattern delivers each payload
at most once, in order, and always when the sender saw TX_DS (§4.5)."""

from __future__ import annotations

from hypothesis import example, given, settings
from hypothesis import strategies as st

from emulator.chips import nrf24l01_regs as regs
from emulator.clock import VirtualClock
from hil_tests.chips.test_nrf24l01_rig import (
    MAX_RT,
    RX_DR,
    STATUS,
    T_STBY2A_NS,
    TX_DS,
    US,
    ScriptedMedium,
    listen,
    make_radio,
    settle,
    setup,
)

MODES = {"power_down", "startup", "standby_i", "standby_ii", "tx_settling", "tx",
         "rx_settling", "rx"}
KNOWN_OPCODES = [*range(0x00, 0x20), *range(0x20, 0x40), 0x50, 0x60, 0x61, 0xA0, 0xB0,
                 *range(0xA8, 0xB0), 0xE1, 0xE2, 0xE3, 0xFF]

frames = st.tuples(st.just("spi"), st.one_of(st.sampled_from(KNOWN_OPCODES), st.integers(0, 255)),
                   st.binary(max_size=34))
ce_edges = st.tuples(st.just("ce"), st.integers(0, 1))
waits = st.tuples(st.just("wait"), st.integers(0, 3000))
widths = st.sampled_from([4, 8, 32])
partner_sends = st.tuples(st.just("partner"), widths, st.booleans())
make_receiver = st.tuples(st.just("listen"), widths, st.sampled_from([True, True, False]))
power_up = st.tuples(st.just("power"), st.integers(0, 0x7F))
payloads = st.tuples(st.just("load"), st.binary(min_size=1, max_size=32),
                     st.sampled_from([0xA0, 0xB0, 0xA8, 0xA9]))
clears = st.tuples(st.just("clear"), st.sampled_from([0x70, 0x40, 0x20, 0x10]))
operations = st.lists(st.one_of(frames, frames, ce_edges, ce_edges, waits, waits, waits,
                                partner_sends, partner_sends, partner_sends, make_receiver,
                                power_up, payloads, payloads, clears), max_size=60)


def _check_invariants(radio) -> None:
    chip = radio.chip
    tx_level, rx_level = chip.tx_fifo_level, chip.rx_fifo_level
    assert 0 <= tx_level <= regs.FIFO_DEPTH and 0 <= rx_level <= regs.FIFO_DEPTH
    values = chip.regs.values
    status = values[regs.STATUS]
    fifo = values[regs.FIFO_STATUS]
    assert status & 0x80 == 0 and fifo & 0x8C == 0
    pipe = status >> 1 & 7
    assert (pipe == 7) == (rx_level == 0)
    assert pipe in (0, 1, 2, 3, 4, 5, 7)
    if rx_level:
        assert pipe == chip._rx_fifo[0][0]
    assert status & 1 == (tx_level == 3) == bool(fifo & 0x20)
    assert bool(fifo & 0x10) == (tx_level == 0)
    assert bool(fifo & 0x02) == (rx_level == 3) and bool(fifo & 0x01) == (rx_level == 0)
    assert not (fifo & 0x20 and fifo & 0x10) and not (fifo & 0x02 and fifo & 0x01)
    asserted = status & 0x70 & ~values[regs.CONFIG]
    assert radio.irq.value == (0 if asserted else 1)
    assert chip.mode in MODES
    for reg in chip.register_map:
        if reg.access.value == "R/W":
            assert values[reg.addr] & ~reg.mask == reg.reset & ~reg.mask, reg.name
    assert all(len(entry.payload) <= 32 and entry.payload for entry in chip._tx_fifo)
    assert all(len(payload) <= 32 for _, payload in chip._rx_fifo)


# at least this many examples; more under the suite's long profile
STREAMS = max(200, settings.default.max_examples)
LOSS_PATTERNS = max(80, settings.default.max_examples)

FILL_RX = [("wait", 2000), ("partner", 4, False), ("wait", 1000), ("partner", 8, False),
           ("wait", 1000), ("partner", 32, False), ("wait", 2000), ("partner", 4, False),
           ("wait", 3000)]
TX_PATHS = [("ce", 0), ("power", 0x08), ("load", b"abc", 0xB0), ("load", b"def", 0xA0),
            ("load", b"ghi", 0xA0), ("load", b"jkl", 0xA0), ("ce", 1), ("wait", 3000),
            ("wait", 3000), ("clear", 0x70), ("ce", 0), ("ce", 1), ("wait", 3000),
            ("spi", 0xE3, b""), ("ce", 0), ("ce", 1), ("wait", 3000)]


@settings(max_examples=STREAMS)
@example(("listen", 4, True), FILL_RX, "nrf24l01+")
@example(("listen", 4, True), FILL_RX, "nrf24l01")
@example(("listen", 4, True), TX_PATHS, "nrf24l01+")
@example(("listen", 4, True), TX_PATHS, "nrf24l01")
@given(st.one_of(make_receiver, power_up), operations, st.sampled_from(["nrf24l01+", "nrf24l01"]))
def test_arbitrary_command_streams_keep_the_invariants(first, ops, variant):
    clock = VirtualClock()
    medium = ScriptedMedium(clock)
    dut = make_radio(clock, medium, "dut", variant=variant, hz=8_000_000)
    partner = make_radio(clock, medium, "partner")
    setup(partner, rate=2_000_000, channel=2, crc=1, address=b"\xe7" * 5, ard_us=500, arc=1,
          dynamic=True, no_ack_cmd=True)
    settle(clock)
    _check_invariants(dut)
    for op in [first, *ops]:
        kind = op[0]
        if kind == "spi":
            dut.bus.transfer(0, bytes((op[1],)) + op[2])
        elif kind == "ce":
            dut.ce.value = op[1]
        elif kind == "wait":
            clock.advance(op[1] * US)
        elif kind == "partner":
            partner.load(bytes(op[1]), 0xB0 if op[2] else 0xA0)
            partner.wreg(STATUS, 0x70)
            partner.cmd(0xE1) if partner.chip.tx_fifo_level == 3 else partner.pulse()
        elif kind == "listen":
            dut.wreg(regs.RX_PW_P0, op[1])
            if variant == "nrf24l01" and not dut.chip._activated:
                dut.cmd(0x50, 0x73)
            dut.wreg(regs.DYNPD, 0x01 if op[2] else 0x00)
            dut.wreg(regs.FEATURE, 0x07 if op[2] else 0x03)
            listen(dut)
        elif kind == "power":
            dut.wreg(regs.CONFIG, op[1] | regs.PWR_UP)
            clock.advance(2000 * US)
        elif kind == "load":
            dut.load(op[1], op[2])
        else:
            dut.wreg(STATUS, op[1])
        _check_invariants(dut)


@settings(max_examples=LOSS_PATTERNS)
@given(st.sets(st.integers(0, 60)), st.integers(1, 6), st.integers(0, 4))
def test_esb_delivers_at_most_once_in_order_and_whenever_tx_ds(drops, count, arc):
    clock = VirtualClock()
    medium = ScriptedMedium(clock, drop=lambda packet, rx, index: index in drops)
    tx = make_radio(clock, medium, "ptx")
    rx = make_radio(clock, medium, "prx")
    for radio in (tx, rx):
        setup(radio, rate=2_000_000, ard_us=500, arc=arc, width=2)
    settle(clock)
    listen(rx)
    clock.advance(T_STBY2A_NS)
    sent, acked, delivered = [], [], []
    for i in range(count):
        payload = bytes((i, 0xA5))
        tx.load(payload)
        tx.pulse()
        clock.advance(10_000 * US)
        status = tx.status()
        tx.wreg(STATUS, TX_DS | MAX_RT)
        assert bool(status & TX_DS) != bool(status & MAX_RT)
        if status & MAX_RT:
            tx.cmd(0xE1)
        sent.append(payload)
        if status & TX_DS:
            acked.append(payload)
        while rx.status() >> 1 & 7 != 7:
            delivered.append(rx.read_payload(2))
            rx.wreg(STATUS, RX_DR)
    assert len(set(delivered)) == len(delivered)                   # at most once
    assert delivered == [p for p in sent if p in delivered]        # in order
    assert set(acked) <= set(delivered)                            # TX_DS => delivered
    stats = rx.chip.stats
    assert stats.acks_sent == stats.received + stats.duplicates    # every heard copy ACKed
