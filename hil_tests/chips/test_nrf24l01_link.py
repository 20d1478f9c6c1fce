"""Two or more nRF24L01(+) over a medium: Enhanced ShockBurst end to end (nrf24l01.md §4)."""

from __future__ import annotations

import pytest

from emulator.clock import VirtualClock
from emulator.radio import esb
from emulator.radio.air import PerfectMedium
from hil_tests.chips.test_nrf24l01_rig import (
    CONFIG,
    EN_RXADDR,
    MAX_RT,
    OBSERVE_TX,
    RF_SETUP,
    RPD,
    RX_ADDR_P0,
    RX_ADDR_P1,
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

LINK = {"rate": 1_000_000, "ard_us": 500, "arc": 3, "width": 4}


@pytest.fixture
def clock():
    return VirtualClock()


def _link(clock, medium, tx_options=None, rx_options=None, **common):
    tx = make_radio(clock, medium, "ptx")
    rx = make_radio(clock, medium, "prx")
    setup(tx, **{**LINK, **common, **(tx_options or {})})
    setup(rx, **{**LINK, **common, **(rx_options or {})})
    settle(clock)
    listen(rx)
    clock.advance(T_STBY2A_NS)
    return tx, rx


def _send(tx, payload: bytes, opcode: int = 0xA0, wait_us: int = 20_000) -> int:
    """Upload, pulse CE, wait; returns STATUS and clears TX_DS/MAX_RT like firmware."""
    tx.load(payload, opcode)
    tx.pulse()
    tx.chip.clock.advance(wait_us * US)
    status = tx.status()
    tx.wreg(STATUS, TX_DS | MAX_RT)
    if status & MAX_RT:
        tx.cmd(0xE1)
    return status


def _drain(rx, dynamic: bool = False) -> list[tuple[int, bytes]]:
    got = []
    while (pipe := rx.status() >> 1 & 7) != 7:
        width = rx.cmd(0x60, 0xFF)[1] if dynamic else rx.r8(0x11 + pipe)
        got.append((pipe, rx.read_payload(width)))
        rx.wreg(STATUS, RX_DR)
    return got


# -- delivery --------------------------------------------------------------------------------
@pytest.mark.parametrize("rate", [250_000, 1_000_000, 2_000_000])
def test_acknowledged_delivery_in_order(clock, rate):
    medium = ScriptedMedium(clock)
    tx, rx = _link(clock, medium, rate=rate, ard_us=1500)
    payloads = [bytes([i, i + 1, i + 2, i + 3]) for i in range(0, 40, 4)]
    got = []
    for payload in payloads:
        assert _send(tx, payload) & TX_DS
        assert tx.r8(OBSERVE_TX) == 0x00
        got += _drain(rx)
    assert got == [(0, p) for p in payloads]
    assert all(p.nbits == esb.frame_bits(5, 4, 2) for p in medium.sent_by(tx))
    assert rx.chip.stats.acks_sent == len(payloads)


@pytest.mark.parametrize("crc", [0, 1, 2])
def test_delivery_without_auto_ack_uses_shockburst_frames(clock, crc):
    medium = ScriptedMedium(clock)
    tx, rx = _link(clock, medium, auto_ack=False, crc=crc)
    assert _send(tx, b"sbfm") & TX_DS          # TX_DS at the end of the packet
    assert _drain(rx) == [(0, b"sbfm")]
    (packet,) = medium.log                    # no ACK on air
    assert packet.nbits == esb.frame_bits(5, 4, crc, esb=False)


def test_dynamic_payloads(clock):
    medium = ScriptedMedium(clock)
    tx, rx = _link(clock, medium, dynamic=True)
    for length in (1, 7, 32):
        assert _send(tx, bytes(range(length))) & TX_DS
    assert _drain(rx, dynamic=True) == [(0, bytes(range(n))) for n in (1, 7, 32)]
    assert [esb.read_bits(p.bits, 40, 6) for p in medium.sent_by(tx)] == [1, 7, 32]


def test_static_payloads_carry_the_observed_length_field(clock):
    medium = ScriptedMedium(clock)
    tx, _rx = _link(clock, medium)
    _send(tx, b"stat")
    assert esb.read_bits(medium.log[0].bits, 40, 6) == 0x33   # §9 #4


def test_no_ack_packet(clock):
    medium = ScriptedMedium(clock)
    tx, rx = _link(clock, medium, no_ack_cmd=True)
    irq = []
    tx.irq.on_edge(lambda _p, level: irq.append(clock.now_ns), "falling")
    status = _send(tx, b"noak", opcode=0xB0)
    (packet,) = medium.log
    assert status & TX_DS and irq == [packet.end_ns]      # right after the packet (§4.5)
    assert esb.read_bits(packet.bits, 48, 1) == 1         # NO_ACK bit, spec polarity (§9 #1)
    assert _drain(rx) == [(0, b"noak")] and rx.chip.stats.acks_sent == 0


def test_ack_payload_round_trip(clock):
    medium = ScriptedMedium(clock)
    tx, rx = _link(clock, medium, dynamic=True, ack_payloads=True, ard_us=1500)
    rx.load(b"reply", opcode=0xA8)                        # W_ACK_PAYLOAD pipe 0
    status = _send(tx, b"query")
    assert status & TX_DS and status & RX_DR              # set together on the PTX (§2.9)
    assert tx.cmd(0x60, 0xFF)[1] == 5 and tx.read_payload(5) == b"reply"
    assert not rx.status() & TX_DS                        # not until a new packet arrives
    assert rx.chip.tx_fifo_level == 1
    _send(tx, b"next!")
    assert rx.status() & TX_DS and rx.chip.tx_fifo_level == 0
    assert _drain(rx, dynamic=True) == [(0, b"query"), (0, b"next!")]


# -- lost packets and lost ACKs (§4.5) -------------------------------------------------------
def _dropping(clock, predicate):
    return ScriptedMedium(clock, drop=predicate)


def test_lost_packet_is_retransmitted_and_delivered_once(clock):
    medium = _dropping(clock, lambda packet, rx, i: i == 0)     # the first data packet
    tx, rx = _link(clock, medium)
    assert _send(tx, b"lost") & TX_DS
    assert tx.r8(OBSERVE_TX) & 0x0F == 1
    assert _drain(rx) == [(0, b"lost")]
    assert (rx.chip.stats.duplicates, rx.chip.stats.acks_sent) == (0, 1)


def test_lost_ack_makes_a_duplicate_that_is_acked_but_not_delivered(clock):
    medium = _dropping(clock, lambda packet, rx, i: i == 1)     # the first ACK
    tx, rx = _link(clock, medium)
    assert _send(tx, b"dupl") & TX_DS
    assert tx.r8(OBSERVE_TX) & 0x0F == 1
    assert _drain(rx) == [(0, b"dupl")]
    assert (rx.chip.stats.duplicates, rx.chip.stats.acks_sent) == (1, 2)
    first, _ack, again, _ack_again = medium.log
    assert again.bits == first.bits                            # same PID, same CRC


def test_lost_ack_with_payload_is_resent_with_the_same_payload(clock):
    medium = _dropping(clock, lambda packet, rx, i: i == 1)
    tx, rx = _link(clock, medium, dynamic=True, ack_payloads=True, ard_us=1500)
    rx.load(b"ackpl", opcode=0xA8)
    status = _send(tx, b"data")
    assert status & TX_DS and status & RX_DR
    assert tx.read_payload(5) == b"ackpl"
    assert medium.log[1].bits == medium.log[3].bits            # the ACK went out twice
    assert rx.chip.tx_fifo_level == 1 and not rx.status() & TX_DS


def test_everything_lost_ends_in_max_rt(clock):
    medium = _dropping(clock, lambda packet, rx, i: True)
    tx, rx = _link(clock, medium, arc=5)
    assert _send(tx, b"gone") & MAX_RT
    assert tx.r8(OBSERVE_TX) == 0x15
    assert rx.chip.stats.received == 0


def test_same_pid_and_crc_after_a_transmitter_restart_is_dropped_as_duplicate(clock):
    """§4.5: a restarted PTX whose first packet repeats the PRX's last PID and CRC is ACKed but
    not delivered."""
    medium = ScriptedMedium(clock)
    tx, rx = _link(clock, medium)
    assert _send(tx, b"same") & TX_DS          # PID 0
    assert _drain(rx) == [(0, b"same")]
    fresh = make_radio(clock, medium, "restarted")
    setup(fresh, **LINK)
    settle(clock)
    assert _send(fresh, b"same") & TX_DS       # PID 0 again, same CRC: ACKed ...
    assert _drain(rx) == []                    # ... and dropped
    assert _send(fresh, b"same") & TX_DS       # PID 1: new
    assert _drain(rx) == [(0, b"same")]
    assert rx.chip.stats.duplicates == 1


def test_power_down_clears_duplicate_detection(clock):
    """[EMU-REC] §4.5: the records are cleared on power down, so a retry that comes after the
    PRX was power cycled is delivered a second time."""
    medium = _dropping(clock, lambda packet, rx, i: i == 1)     # the first ACK
    tx = make_radio(clock, medium, "ptx")
    rx = make_radio(clock, medium, "prx", oscillator="external")
    setup(tx, **{**LINK, "ard_us": 4000})
    setup(rx, **LINK)
    settle(clock)
    listen(rx)
    clock.advance(T_STBY2A_NS)
    tx.load(b"twic")
    tx.pulse()
    clock.advance(1000 * US)
    assert rx.chip.stats.received == 1
    rx.wreg(CONFIG, rx.r8(CONFIG) & ~0x02)
    rx.wreg(CONFIG, rx.r8(CONFIG) | 0x02)      # 150 us start-up, CE still high: RX again
    clock.advance(10_000 * US)
    assert tx.status() & TX_DS
    assert _drain(rx) == [(0, b"twic"), (0, b"twic")]


def test_duplicate_detection_is_per_pipe(clock):
    """Pipe 0's ACK is lost; pipe 1 gets a packet before pipe 0's retry: the retry is still
    recognised as pipe 0's duplicate ([EMU-REC] per pipe, §4.5)."""
    medium = _dropping(clock, lambda packet, rx, i: i == 1)
    tx0, rx = _link(clock, medium, tx_options={"ard_us": 4000})
    tx1 = make_radio(clock, medium, "ptx1")
    setup(tx1, **{**LINK, "address": b"\x09\x09\x09\x09\x09"})
    rx.wreg(RX_ADDR_P1, 9, 9, 9, 9, 9)
    rx.wreg(EN_RXADDR, 0x03)
    settle(clock)
    tx0.load(b"zero")
    tx0.pulse()
    clock.advance(1000 * US)                  # pipe 0 delivered, its ACK lost, ARD running
    assert _send(tx1, b"one!", wait_us=1000) & TX_DS
    clock.advance(10_000 * US)
    assert tx0.status() & TX_DS and tx0.r8(OBSERVE_TX) & 0x0F == 1
    assert _drain(rx) == [(0, b"zero"), (1, b"one!")]
    assert rx.chip.stats.duplicates == 1


# -- what must not be heard (§4.2, §4.10, §5) ------------------------------------------------
@pytest.mark.parametrize(("tx_options", "rx_options", "crc_failure"), [
    ({"channel": 10}, {"channel": 11}, False),
    ({"rate": 1_000_000}, {"rate": 2_000_000}, False),
    ({"address": b"\x01\x02\x03\x04\x05"}, {"address": b"\x01\x02\x03\x04\x06"}, False),
    ({"aw": 5}, {"aw": 4}, False),
    ({"crc": 1}, {"crc": 2}, True),
    ({"width": 4}, {"width": 5}, True),
    ({"auto_ack": True}, {"auto_ack": False, "crc": 2}, True),
    ({"dynamic": False}, {"dynamic": True}, False),
], ids=["channel", "rate", "address", "address-width", "crc-length", "static-width",
        "esb-vs-shockburst", "static-to-dynamic"])
def test_mismatched_settings_hear_nothing(clock, tx_options, rx_options, crc_failure):
    medium = ScriptedMedium(clock)
    tx, rx = _link(clock, medium, tx_options, rx_options)
    assert _send(tx, b"hush") & MAX_RT
    assert rx.chip.rx_fifo_level == 0 and rx.chip.stats.acks_sent == 0
    assert (rx.chip.stats.crc_failures > 0) == crc_failure


def test_transmitter_without_pipe0_return_address_never_sees_the_ack(clock):
    medium = ScriptedMedium(clock)
    tx, rx = _link(clock, medium)
    tx.wreg(RX_ADDR_P0, 0x77)               # §7.2: RX_ADDR_P0 != TX_ADDR on the PTX
    assert _send(tx, b"miss") & MAX_RT
    assert rx.chip.stats.received == 1 and rx.chip.stats.duplicates >= 1


def test_a_corrupted_bit_fails_the_crc_and_the_retry_gets_through(clock):
    medium = ScriptedMedium(clock, flip=lambda packet, rx, i: 60 if i == 0 else None)
    tx, rx = _link(clock, medium)
    assert _send(tx, b"flip") & TX_DS
    assert rx.chip.stats.crc_failures == 1
    assert _drain(rx) == [(0, b"flip")]
    assert tx.r8(OBSERVE_TX) & 0x0F == 1


def test_without_crc_a_corrupted_bit_is_delivered(clock):
    medium = ScriptedMedium(clock, flip=lambda packet, rx, i: 40 if i == 0 else None)
    tx, rx = _link(clock, medium, auto_ack=False, crc=0)
    _send(tx, b"\x00\x00\x00\x00")
    assert _drain(rx) == [(0, b"\x80\x00\x00\x00")]


def test_full_rx_fifo_neither_stores_nor_acknowledges(clock):
    medium = ScriptedMedium(clock)
    tx, rx = _link(clock, medium, arc=2)
    for i in range(3):
        assert _send(tx, bytes([i]) * 4) & TX_DS
    assert rx.r8(0x17) & 0x02                # RX_FULL
    assert _send(tx, b"more") & MAX_RT
    assert rx.chip.stats.rx_fifo_full_drops == 3 and rx.chip.stats.acks_sent == 3
    rx.read_payload(4)
    assert _send(tx, b"room") & TX_DS


# -- MultiCeiver (§4.10, spec fig. 14) -------------------------------------------------------
FIG14 = [bytes.fromhex("7878787878")[::-1], bytes.fromhex("B3B4B5B6F1")[::-1]] + \
    [bytes([lsb]) + bytes.fromhex("B3B4B5B6")[::-1] for lsb in (0xCD, 0xA3, 0x0F, 0x05)]


def test_multiceiver_six_pipes(clock):
    medium = ScriptedMedium(clock)
    rx = make_radio(clock, medium, "prx")
    setup(rx, **LINK)
    rx.wreg(RX_ADDR_P0, *FIG14[0])
    rx.wreg(RX_ADDR_P1, *FIG14[1])
    for pipe in range(2, 6):
        rx.wreg(RX_ADDR_P0 + pipe, FIG14[pipe][0])
    rx.wreg(EN_RXADDR, 0x3F)
    senders = []
    for pipe, address in enumerate(FIG14):
        tx = make_radio(clock, medium, f"ptx{pipe}")
        setup(tx, **{**LINK, "address": address, "ard_us": 250 * (pipe + 2)})
        senders.append(tx)
    settle(clock)
    listen(rx)
    clock.advance(T_STBY2A_NS)
    for pipe, tx in enumerate(senders):
        assert _send(tx, bytes([pipe]) * 4) & TX_DS, pipe
        (got,) = _drain(rx)
        assert got == (pipe, bytes([pipe]) * 4)
        ack = medium.log[-1]
        assert esb.read_bits(ack.bits, 0, 40) == int.from_bytes(FIG14[pipe], "little")
    rx.wreg(EN_RXADDR, 0x3F & ~(1 << 4))     # a disabled pipe hears nothing
    assert _send(senders[4], b"off!") & MAX_RT
    rx.wreg(RX_ADDR_P1, 1, 2, 3, 4, 5)       # pipes 2-5 follow pipe 1's upper bytes
    assert _send(senders[5], b"moved") & MAX_RT


# -- received power detector (§2.11) ---------------------------------------------------------
@pytest.mark.parametrize(("power_dbm", "expected"), [(-40.0, 1), (-63.9, 1), (-64.0, 0),
                                                     (-90.0, 0)])
def test_rpd_reports_power_above_minus_64_dbm(clock, power_dbm, expected):
    medium = PerfectMedium(clock, rx_power_dbm=power_dbm)
    tx, rx = _link(clock, medium, auto_ack=False)
    assert rx.r8(RPD) == 0
    _send(tx, b"rpd!")
    assert rx.r8(RPD) == expected
    rx.ce.value = 0
    assert rx.r8(RPD) == expected             # latched when RX ends
    rx.ce.value = 1
    assert rx.r8(RPD) == 0                    # a new RX period starts from 0


def test_rpd_sees_a_carrier_on_its_channel_only(clock):
    medium = ScriptedMedium(clock)
    carrier = make_radio(clock, medium, "carrier")
    near = make_radio(clock, medium, "near")
    far = make_radio(clock, medium, "far")
    setup(carrier, auto_ack=False)
    setup(near)
    setup(far, channel=30)
    settle(clock)
    for radio in (near, far):
        listen(radio)
    clock.advance(T_STBY2A_NS)
    carrier.wreg(RF_SETUP, carrier.r8(RF_SETUP) | 0x90)   # CONT_WAVE + PLL_LOCK (§4.13)
    carrier.ce.value = 1
    clock.advance(3000 * US)
    assert carrier.chip.mode == "tx" and len(medium.log) >= 2
    carrier.ce.value = 0
    clock.advance(2000 * US)
    assert near.r8(RPD) == 1 and far.r8(RPD) == 0
    assert near.chip.rx_fifo_level == 0 and carrier.chip.mode == "standby_i"


# -- variants (§0, §7.1 #20, #22) ------------------------------------------------------------
def test_original_and_plus_talk_at_1_mbps(clock):
    medium = ScriptedMedium(clock)
    tx = make_radio(clock, medium, "l01", variant="nrf24l01")
    rx = make_radio(clock, medium, "plus")
    for radio in (tx, rx):
        setup(radio, **LINK)
    settle(clock)
    listen(rx)
    clock.advance(T_STBY2A_NS)
    assert _send(tx, b"both") & TX_DS
    assert _drain(rx) == [(0, b"both")]


def test_original_cannot_hear_250_kbps(clock):
    medium = ScriptedMedium(clock)
    tx = make_radio(clock, medium, "plus")
    rx = make_radio(clock, medium, "l01", variant="nrf24l01")
    for radio in (tx, rx):
        setup(radio, **{**LINK, "rate": 250_000})
    settle(clock)
    listen(rx)
    clock.advance(T_STBY2A_NS)
    assert rx.chip.data_rate_bps == 1_000_000
    assert _send(tx, b"slow") & MAX_RT
    assert rx.chip.rx_fifo_level == 0


@pytest.mark.parametrize(("width", "rate", "detected"), [(4, 2_000_000, 0), (32, 1_000_000, 1)])
def test_original_carrier_detect_needs_128_us(clock, width, rate, detected):
    medium = ScriptedMedium(clock)
    tx = make_radio(clock, medium, "tx")
    rx = make_radio(clock, medium, "l01", variant="nrf24l01")
    for radio in (tx, rx):
        setup(radio, **{**LINK, "rate": rate, "width": width, "auto_ack": False})
    settle(clock)
    listen(rx)
    clock.advance(T_STBY2A_NS + 200 * US)
    _send(tx, bytes(width))
    assert (medium.log[0].duration_ns >= 128 * US) == bool(detected)
    assert rx.r8(RPD) == detected



def test_rx_dr_does_not_fire_again_for_payloads_already_queued(clock):
    """§2.9 / §7.1 #4: reading a payload does not clear RX_DR; clearing RX_DR with more payloads
    queued leaves IRQ high; only a new payload sets it again."""
    medium = ScriptedMedium(clock)
    tx, rx = _link(clock, medium)
    _send(tx, b"one!")
    _send(tx, b"two!")
    assert rx.irq.value == 0
    assert rx.read_payload(4) == b"one!"
    assert rx.irq.value == 0 and rx.status() & RX_DR   # still set after the read
    rx.wreg(STATUS, RX_DR)
    assert rx.irq.value == 1 and rx.chip.rx_fifo_level == 1
    assert rx.status() >> 1 & 7 == 0                  # the second payload still waits
    _send(tx, b"new!")
    assert rx.irq.value == 0


def test_flush_rx_during_the_ack_cancels_it(clock):
    medium = ScriptedMedium(clock)
    tx, rx = _link(clock, medium, arc=0)
    tx.load(b"kill")
    tx.pulse()
    data_end = clock.now_ns - 10 * US + T_STBY2A_NS + medium_toa(4)
    clock.advance_to(data_end + 50 * US)         # the PRX is turning around for the ACK
    rx.cmd(0xE2)
    clock.advance(5000 * US)
    assert rx.chip.stats.acks_sent == 0 and tx.status() & MAX_RT
    assert any("FLUSH_RX during an ACK" in m for m in rx.chip.misuse.messages())
    assert rx.chip.mode == "rx"


def medium_toa(width: int) -> int:
    return (8 * (1 + 5 + width + 2) + 9) * US      # 1 Mbps, 5-byte address, CRC-16


def test_one_packet_at_a_time_per_receiver(clock):
    medium = ScriptedMedium(clock)
    a = make_radio(clock, medium, "a")
    b = make_radio(clock, medium, "b")
    rx = make_radio(clock, medium, "prx")
    for radio in (a, b, rx):
        setup(radio, **{**LINK, "auto_ack": False})
    settle(clock)
    listen(rx)
    clock.advance(T_STBY2A_NS)
    a.load(b"aaaa")
    b.load(b"bbbb")
    a.ce.value = 1
    clock.advance(30 * US)                       # b starts while a's packet is on air
    b.ce.value = 1
    clock.advance(1000 * US)
    assert _drain(rx) == [(0, b"aaaa")]


def test_ack_payload_to_a_transmitter_without_dynamic_payloads_fails(clock):
    """§4.9: ACK payloads need DPL on the PTX's pipe 0; without it the PTX expects an empty ACK,
    the ACK's CRC does not check out and the PTX retries until MAX_RT (docs choice 14)."""
    medium = ScriptedMedium(clock)
    tx, rx = _link(clock, medium, rx_options={"ack_payloads": True}, ard_us=1500, arc=2)
    rx.wreg(0x1D, 0x06)                          # EN_DPL + EN_ACK_PAY, pipe 0 stays static
    rx.load(b"lost", opcode=0xA8)
    assert _send(tx, b"data") & MAX_RT
    assert rx.chip.stats.received == 1 and rx.chip.stats.duplicates >= 1
    assert tx.chip.stats.crc_failures >= 2 and tx.chip.stats.acks_received == 0


@pytest.mark.parametrize(("on_air_us", "detected"), [(30, 0), (50, 1)])
def test_rpd_needs_40_us_of_carrier(clock, on_air_us, detected):
    medium = ScriptedMedium(clock)
    carrier = make_radio(clock, medium, "carrier")
    near = make_radio(clock, medium, "near")
    setup(carrier, auto_ack=False)
    setup(near)
    settle(clock)
    listen(near)
    clock.advance(T_STBY2A_NS + 100 * US)
    carrier.wreg(RF_SETUP, carrier.r8(RF_SETUP) | 0x80)
    carrier.ce.value = 1
    clock.advance(T_STBY2A_NS + on_air_us * US)   # the carrier is cut when CE falls
    carrier.ce.value = 0
    clock.advance(2000 * US)
    assert near.r8(RPD) == detected
