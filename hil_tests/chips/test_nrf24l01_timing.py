"""The nRF24L01(+) state machine over virtual time (nrf24l01.md §3, §4.4-§4.6).

Expected instants are built from the reference's constants (Tpd2stby, Tstby2a = 130 us,
Thce = 10 us, ARD steps of 250 us, the ACK windows) and time on air from §4.4's formula.
"""

from __future__ import annotations

import pytest

from emulator.clock import VirtualClock
from emulator.radio import esb
from hil_tests.chips.test_nrf24l01_rig import (
    CONFIG,
    MAX_RT,
    OBSERVE_TX,
    PRIM_RX,
    PWR_UP,
    RX_DR,
    STATUS,
    T_STBY2A_NS,
    TPD2STBY_NS,
    TX_DS,
    US,
    ScriptedMedium,
    listen,
    make_radio,
    settle,
    setup,
    toa_ns,
)

ACK_WINDOW_NS = {250_000: 500 * US, 1_000_000: 250 * US, 2_000_000: 250 * US}  # §3.3


@pytest.fixture
def clock():
    return VirtualClock()


@pytest.fixture
def medium(clock):
    return ScriptedMedium(clock)


def _pair(clock, medium, **options):
    tx = make_radio(clock, medium, "ptx")
    rx = make_radio(clock, medium, "prx")
    setup(tx, **options)
    setup(rx, **options)
    settle(clock)
    listen(rx)
    clock.advance(T_STBY2A_NS)
    return tx, rx


def _edges(pin, clock):
    times = []
    pin.on_edge(lambda _p, level: times.append((clock.now_ns, level)))
    return times


# -- power up (§3.3, §9 #6) ---------------------------------------------------------------------
@pytest.mark.parametrize(("options", "variant", "expected_us"), [
    ({}, "nrf24l01+", 1500), ({"crystal_ls_mh": 60}, "nrf24l01+", 3000),
    ({"crystal_ls_mh": 90}, "nrf24l01+", 4500), ({"oscillator": "external"}, "nrf24l01+", 150),
    ({}, "nrf24l01", 1500), ({"oscillator": "external"}, "nrf24l01", 150)])
def test_power_up_takes_tpd2stby(clock, medium, options, variant, expected_us):
    radio = make_radio(clock, medium, variant=variant, **options)
    assert radio.chip.mode == "power_down"
    radio.wreg(CONFIG, PWR_UP)
    start = clock.now_ns
    assert radio.chip.mode == "startup"
    clock.advance_to(start + expected_us * US - 1)
    assert radio.chip.mode == "startup"
    clock.advance(1)
    assert radio.chip.mode == "standby_i"


def test_ce_high_during_start_up_takes_effect_at_standby(clock, medium):
    radio = make_radio(clock, medium)
    radio.wreg(CONFIG, PWR_UP | PRIM_RX)
    start = clock.now_ns
    radio.ce.value = 1
    clock.advance_to(start + TPD2STBY_NS)
    assert radio.chip.mode == "rx_settling"
    clock.advance(T_STBY2A_NS)
    assert radio.chip.mode == "rx"
    assert radio.chip.misuse.records == []


def test_power_down_is_immediate_and_keeps_registers_and_fifos(clock, medium):
    radio = make_radio(clock, medium)
    setup(radio)
    settle(clock)
    radio.load(b"keep")
    listen(radio)
    clock.advance(T_STBY2A_NS)
    assert radio.chip.mode == "rx"
    radio.wreg(CONFIG, radio.r8(CONFIG) & ~PWR_UP)
    assert radio.chip.mode == "power_down"
    assert radio.chip.tx_fifo_level == 1
    assert radio.rreg(0x10, 5) == b"\x01\x02\x03\x04\x05"


# -- CE rules (§3.2) ----------------------------------------------------------------------------
def test_tx_starts_130_us_after_ce_and_lasts_its_time_on_air(clock, medium):
    tx, _rx = _pair(clock, medium, rate=250_000, width=12, ard_us=1500)
    tx.load(bytes(12))
    rise = clock.now_ns
    tx.pulse()
    clock.advance(3000 * US)
    packet = medium.sent_by(tx)[0]
    assert packet.start_ns == rise + T_STBY2A_NS
    assert packet.duration_ns == toa_ns(5, 12, 2, 250_000)
    assert packet.nbits == packet.duration_ns // 4000 - 8
    assert packet.data_rate_bps == 250_000 and packet.rf_channel == 10


@pytest.mark.parametrize(("pulse_us", "sent"), [(9.999, 0), (10, 1), (500, 1)])
def test_ce_pulse_must_last_10_us(clock, medium, pulse_us, sent):
    tx = make_radio(clock, medium)
    setup(tx, auto_ack=False)
    settle(clock)
    tx.load(b"data")
    tx.pulse(pulse_us)
    clock.advance(1000 * US)
    assert len(medium.log) == sent
    assert tx.chip.mode == "standby_i"
    assert bool(tx.chip.misuse.records) == (not sent)


def test_a_ce_pulse_sends_one_payload(clock, medium):
    tx = make_radio(clock, medium)
    setup(tx, auto_ack=False)
    settle(clock)
    for value in b"abc":
        tx.load(bytes([value]) * 4)
    tx.pulse()
    clock.advance(2000 * US)
    assert len(medium.log) == 1 and tx.chip.tx_fifo_level == 2
    assert tx.status() & TX_DS


def test_ce_held_high_drains_the_fifo_then_standby_ii(clock, medium):
    tx = make_radio(clock, medium)
    setup(tx, auto_ack=False, crc=1)
    settle(clock)
    for value in b"abc":
        tx.load(bytes([value]) * 4)
    rise = clock.now_ns
    tx.ce.value = 1
    clock.advance(2000 * US)
    starts = [p.start_ns for p in medium.log]
    duration = toa_ns(5, 4, 1, 1_000_000, esb=False)  # EN_AA = 0: ShockBurst frames (§4.2)
    assert starts == [rise + T_STBY2A_NS + k * (duration + T_STBY2A_NS) for k in range(3)]
    assert tx.chip.mode == "standby_ii" and tx.chip.tx_fifo_level == 0
    upload = clock.now_ns
    tx.load(b"dddd")                        # in standby-II an upload starts TX at CSN rise
    upload_end = clock.now_ns
    assert upload_end > upload
    clock.advance(1000 * US)
    assert medium.log[3].start_ns == upload_end + T_STBY2A_NS
    tx.ce.value = 0
    assert tx.chip.mode == "standby_i"


def test_prim_rx_write_in_standby_ii_with_ce_high_enters_rx(clock, medium):
    radio = make_radio(clock, medium)
    setup(radio)
    settle(clock)
    radio.ce.value = 1
    assert radio.chip.mode == "standby_ii"
    radio.wreg(CONFIG, radio.r8(CONFIG) | PRIM_RX)
    assert radio.chip.mode == "rx_settling"
    clock.advance(T_STBY2A_NS)
    assert radio.chip.mode == "rx"
    radio.ce.value = 0
    assert radio.chip.mode == "standby_i"


# -- one acknowledged packet (§4.5) -------------------------------------------------------------
@pytest.mark.parametrize("rate", [250_000, 1_000_000, 2_000_000])
def test_acknowledged_packet_timeline(clock, medium, rate):
    tx, rx = _pair(clock, medium, rate=rate, width=8, ard_us=1500)
    tx_irq, rx_irq = _edges(tx.irq, clock), _edges(rx.irq, clock)
    tx.load(bytes(range(8)))
    rise = clock.now_ns
    tx.pulse()
    data_start = rise + T_STBY2A_NS
    data_end = data_start + toa_ns(5, 8, 2, rate)
    ack_start = data_end + T_STBY2A_NS
    ack_end = ack_start + toa_ns(5, 0, 2, rate)
    checks = [
        (data_start - 1, "tx_settling", "rx"), (data_start, "tx", "rx"),
        (data_end - 1, "tx", "rx"), (data_end, "rx_settling", "tx_settling"),
        (ack_start, "rx", "tx"), (ack_end, "standby_i", "rx_settling"),
        (ack_end + T_STBY2A_NS, "standby_i", "rx")]
    for at, tx_mode, rx_mode in checks:
        clock.advance_to(at)
        assert (tx.chip.mode, rx.chip.mode) == (tx_mode, rx_mode), at - rise
    data, ack = medium.log
    assert (data.start_ns, data.end_ns, ack.start_ns, ack.end_ns) == \
        (data_start, data_end, ack_start, ack_end)
    assert rx_irq == [(data_end, 0)]       # RX_DR when the packet ends
    assert tx_irq == [(ack_end, 0)]        # TX_DS when the ACK ends
    assert tx.status() & TX_DS and rx.status() & RX_DR


def test_ce_low_during_the_ack_turnaround_still_sends_the_ack(clock, medium):
    tx, rx = _pair(clock, medium, width=4)
    tx.load(b"ping")
    tx.pulse()
    data_end = clock.now_ns - 10 * US + T_STBY2A_NS + toa_ns(5, 4, 2, 1_000_000)
    clock.advance_to(data_end + 50 * US)
    rx.ce.value = 0
    assert rx.chip.mode == "tx_settling"
    clock.advance(1000 * US)
    assert rx.chip.mode == "standby_i"
    assert tx.status() & TX_DS


# -- retransmission and MAX_RT (§2.6, §3.4, §4.5, §9 #21) ----------------------------------------
@pytest.mark.parametrize(("ard_us", "arc", "rate"), [(750, 3, 1_000_000), (500, 15, 250_000),
                                                     (4000, 1, 2_000_000), (250, 0, 1_000_000)])
def test_retransmissions_follow_ard_and_end_in_max_rt(clock, medium, ard_us, arc, rate):
    tx = make_radio(clock, medium)
    setup(tx, rate=rate, ard_us=ard_us, arc=arc, width=6)
    settle(clock)
    irq = _edges(tx.irq, clock)
    tx.load(b"abcdef")
    rise = clock.now_ns
    tx.ce.value = 1                       # held high: MAX_RT still ends the sequence
    toa = toa_ns(5, 6, 2, rate)
    clock.advance((arc + 1) * (T_STBY2A_NS + toa + ard_us * US) + 1000 * US)
    packets = medium.sent_by(tx)
    assert len(packets) == arc + 1
    expected = rise + T_STBY2A_NS
    for packet in packets:                # retransmit on air at end + ARD + 130 us
        assert packet.start_ns == expected
        expected = packet.end_ns + ard_us * US + T_STBY2A_NS
    assert {esb.read_bits(p.bits, 40, 9) for p in packets} == \
        {esb.read_bits(packets[0].bits, 40, 9)}          # same PID on every retry
    max_rt_at = rise + (arc + 1) * (T_STBY2A_NS + toa + ard_us * US)  # §4.4's worst case
    assert irq == [(max_rt_at, 0)]
    assert tx.status() & MAX_RT and tx.r8(OBSERVE_TX) == 0x10 | arc
    assert tx.chip.mode == "standby_i" and tx.chip.tx_fifo_level == 1


def test_max_rt_blocks_until_cleared_and_ce_toggled(clock, medium):
    tx = make_radio(clock, medium)
    setup(tx, arc=1)
    settle(clock)
    tx.load(b"stck")
    tx.ce.value = 1
    clock.advance(5000 * US)
    assert tx.status() & MAX_RT and len(medium.log) == 2
    tx.load(b"next")                       # queued behind the failed one, nothing goes out
    clock.advance(5000 * US)
    tx.wreg(STATUS, MAX_RT)                # cleared with CE still high: still nothing (§9 #11)
    clock.advance(5000 * US)
    assert len(medium.log) == 2
    tx.ce.value = 0
    tx.ce.value = 1                        # the CE edge restarts the same packet
    clock.advance(5000 * US)
    assert len(medium.log) == 4
    assert medium.log[2].bits == medium.log[0].bits
    assert tx.r8(OBSERVE_TX) == 0x21       # two lost packets, ARC_CNT 1 in this sequence


@pytest.mark.parametrize(("rate", "ard_us", "acked"), [
    (250_000, 250, False), (250_000, 500, True), (1_000_000, 250, True), (2_000_000, 250, True)])
def test_ard_must_cover_the_ack(clock, medium, rate, ard_us, acked):
    """At 250 kbps an empty ACK takes 292 us after a 130 us turnaround: ARD 250 us never sees
    it; the PRX still gets the packet once and the retries as duplicates (§4.6)."""
    tx, rx = _pair(clock, medium, rate=rate, ard_us=ard_us, arc=3, width=4)
    tx.load(b"abcd")
    tx.pulse()
    clock.advance(20_000 * US)
    assert bool(tx.status() & TX_DS) == acked
    assert bool(tx.status() & MAX_RT) == (not acked)
    assert rx.chip.stats.received == 1
    # every copy the PRX hears is ACKed; retries that come while it is itself sending an ACK
    # (half duplex) are not heard at all
    assert rx.chip.stats.acks_sent == 1 + rx.chip.stats.duplicates
    assert (rx.chip.stats.duplicates > 0) == (not acked)


@pytest.mark.parametrize(("late_us", "acked"), [(190, True), (210, False)])
def test_ack_address_must_arrive_within_the_window(clock, late_us, acked):
    """The ACK's address (preamble + 5 bytes, 48 us at 1 Mbps) must be in within the 250 us
    window that follows RX settling (§4.5); the medium here delays ACKs by ``late_us``."""
    late = late_us * US

    class LateAcks(ScriptedMedium):
        def transmit(self, packet):
            if packet.sender.regs.values[CONFIG] & PRIM_RX:
                packet = packet._replace(start_ns=packet.start_ns + late)
            super().transmit(packet)

    medium = LateAcks(clock)
    tx, _rx = _pair(clock, medium, ard_us=1500, arc=0, width=4)
    tx.load(b"abcd")
    tx.pulse()
    clock.advance(5000 * US)
    ack = medium.log[1]
    window_end = medium.log[0].end_ns + T_STBY2A_NS + ACK_WINDOW_NS[1_000_000]
    assert (ack.start_ns + 48 * US <= window_end) == acked
    assert bool(tx.status() & TX_DS) == acked and bool(tx.status() & MAX_RT) != acked


# -- RX settling and listening (§3.1, §4.5) ------------------------------------------------------
@pytest.mark.parametrize(("lead_ns", "received"), [(0, True), (1, False), (-1, True)])
def test_nothing_is_received_before_rx_has_settled(clock, medium, lead_ns, received):
    tx = make_radio(clock, medium, "ptx")
    rx = make_radio(clock, medium, "prx")
    for radio in (tx, rx):
        setup(radio, auto_ack=False, crc=2)
    settle(clock)
    tx.load(b"abcd")
    rx.wreg(CONFIG, rx.r8(CONFIG) | PRIM_RX)
    # the packet starts 130 us after the PTX's CE edge; the PRX listens 130 us after its own
    clock.advance(10 * US)
    if lead_ns > 0:
        tx.ce.value = 1
        clock.advance(lead_ns)
        rx.ce.value = 1
    else:
        rx.ce.value = 1
        clock.advance(-lead_ns)
        tx.ce.value = 1
    clock.advance(1000 * US)
    assert (rx.chip.rx_fifo_level == 1) == received


def test_rx_stops_when_ce_drops(clock, medium):
    tx, rx = _pair(clock, medium, auto_ack=False, width=4)
    tx.load(b"abcd")
    tx.pulse()
    clock.advance(T_STBY2A_NS + 20 * US)       # packet on air
    rx.ce.value = 0
    assert rx.chip.mode == "standby_i"
    clock.advance(1000 * US)
    assert rx.chip.rx_fifo_level == 0


def test_power_down_cuts_the_packet_on_air(clock, medium):
    tx, rx = _pair(clock, medium, width=16, arc=0)
    tx.load(bytes(16))
    tx.pulse()
    clock.advance(T_STBY2A_NS + 100 * US)      # 100 of its 201 bits are out
    tx.wreg(CONFIG, tx.r8(CONFIG) & ~PWR_UP)
    assert tx.chip.mode == "power_down"
    clock.advance(2000 * US)
    assert rx.chip.rx_fifo_level == 0 and rx.chip.stats.acks_sent == 0
    assert tx.chip.tx_fifo_level == 1 and not tx.status() & (TX_DS | MAX_RT)


# -- REUSE_TX_PL (§1.3, §4.11, §9 #16) ----------------------------------------------------------
def test_reuse_repeats_the_last_payload_per_pulse_and_while_ce_is_held(clock, medium):
    tx = make_radio(clock, medium)
    setup(tx, auto_ack=False, crc=1)
    settle(clock)
    tx.load(b"same")
    tx.pulse()
    clock.advance(1000 * US)
    tx.cmd(0xE3)
    tx.wreg(STATUS, TX_DS)
    tx.pulse()                                  # one more copy per CE pulse
    clock.advance(1000 * US)
    assert len(medium.log) == 2 and medium.log[1].bits == medium.log[0].bits
    tx.ce.value = 1                             # held high: repeated until CE drops
    clock.advance(1000 * US)
    tx.ce.value = 0
    period = T_STBY2A_NS + toa_ns(5, 4, 1, 1_000_000, esb=False)
    assert len(medium.log) == 2 + 1000 * US // period + (1000 * US % period > T_STBY2A_NS)
    assert {p.bits for p in medium.log} == {medium.log[0].bits}
    clock.advance(1000 * US)                    # the copy on air when CE fell completes
    tx.load(b"next")                            # a new payload ends reuse
    tx.pulse()
    clock.advance(1000 * US)
    assert esb.read_bytes(medium.log[-1].bits, 40, 4) == b"next"


@pytest.mark.parametrize(("rate", "ard_us", "largest"), [
    (250_000, 750, 10), (250_000, 1000, 18), (250_000, 1250, 25), (1_000_000, 250, 5),
    (2_000_000, 250, 20)])
def test_largest_ack_payload_that_fits_before_ard(clock, medium, rate, ard_us, largest):
    """The ACK must end before ARD runs out: 130 us + T_ACK(n) < ARD (docs choice 15)."""
    def toa(n):
        return toa_ns(5, n, 2, rate)

    assert T_STBY2A_NS + toa(largest) < ard_us * US <= T_STBY2A_NS + toa(largest + 1)
    for size, acked in ((largest, True), (largest + 1, False)):
        if size > 32:
            continue
        clock_ = VirtualClock()
        medium_ = ScriptedMedium(clock_)
        tx, rx = _pair(clock_, medium_, rate=rate, ard_us=ard_us, arc=0, dynamic=True,
                       ack_payloads=True)
        rx.load(bytes(size), opcode=0xA8)
        tx.load(b"q")
        tx.pulse()
        clock_.advance(10_000 * US)
        assert bool(tx.status() & TX_DS) == acked, size


def test_prim_rx_is_sampled_again_when_a_transmission_ends_with_ce_high(clock, medium):
    tx, _rx = _pair(clock, medium, width=4)
    tx.load(b"last")
    tx.ce.value = 1
    clock.advance(T_STBY2A_NS + 20 * US)
    tx.wreg(CONFIG, tx.r8(CONFIG) | PRIM_RX)   # during the transaction (reported)
    assert tx.chip.mode == "tx"
    clock.advance(1000 * US)
    assert tx.status() & TX_DS and tx.chip.mode == "rx"


@pytest.mark.parametrize("back_at_us", [50, 150])   # in the turnaround, during the ACK
def test_ce_back_high_during_the_ack_keeps_the_prx_listening(clock, medium, back_at_us):
    tx, rx = _pair(clock, medium, width=4)
    tx.load(b"ping")
    tx.pulse()
    data_end = clock.now_ns - 10 * US + T_STBY2A_NS + toa_ns(5, 4, 2, 1_000_000)
    clock.advance_to(data_end + 20 * US)
    rx.ce.value = 0
    clock.advance_to(data_end + back_at_us * US)
    rx.ce.value = 1
    clock.advance(1000 * US)
    assert tx.status() & TX_DS and rx.chip.mode == "rx"
