"""The nRF24L01 driver against the emulated part, and user-space code through board.spidev()."""

from __future__ import annotations

import numpy as np
import pytest

from drivers.nrf24l01 import (
    NotRespondingError,
    NRF24L01Driver,
    NRF24L01Error,
    RadioConfigError,
    TxResult,
    minimum_retry_delay_us,
    time_on_air_us,
)
from emulator.board import Board
from emulator.chips.nrf24l01 import NRF24L01
from emulator.clock import VirtualClock
from emulator.radio.channel import RadioChannel
from hil_tests.chips.test_nrf24l01_rig import ScriptedMedium

US = 1000
ADDRESS = b"\x01\x02\x03\x04\x05"
TELEMETRY = dict(channel=40, data_rate_bps=250_000, address=ADDRESS, payload_size=12,
                 retries=3, retry_delay_us=1500)


class Node:
    """One board: an nRF24L01(+) on SPI 0.0 with CE and IRQ, and its driver."""

    def __init__(self, clock, medium, name, *, variant="nrf24l01+", irq=True, **driver_options):
        self.board = Board(name, clock)
        bus = self.board.add_spi(0, hz=8_000_000)
        self.chip = NRF24L01(clock, medium, variant=variant, name=name, misuse=self.board.misuse)
        bus.attach(0, self.chip.port, mode=0)
        self.ce = self.board.add_pin("NRF_CE", "out")
        self.irq = self.board.add_pin("NRF_IRQ", "in", level=1)
        self.chip.connect_pin("CE", self.ce)
        self.chip.connect_pin("IRQ", self.irq)
        self.radio = NRF24L01Driver(bus.device(0), self.ce, self.irq if irq else None,
                                    delay=self.board, clock=self.board, **driver_options)


@pytest.fixture
def clock():
    return VirtualClock()


@pytest.fixture
def medium(clock):
    return ScriptedMedium(clock)


def _link(clock, medium, *, tx_irq=True, rx_irq=True, variant="nrf24l01+", **settings):
    tx = Node(clock, medium, "uav", irq=tx_irq, variant=variant)
    rx = Node(clock, medium, "ground", irq=rx_irq)
    for node in (tx, rx):
        node.radio.init()
        node.radio.configure(**{**TELEMETRY, **settings})
    rx.radio.start_listening()
    return tx, rx


# -- bring-up -----------------------------------------------------------------------------------
class _Floating:
    def __init__(self, level):
        self.level = level

    def transfer(self, data):
        return bytes([self.level]) * len(data)


class _Line:
    value = 0


class _Time:
    def __init__(self):
        self.now = 0

    def delay_us(self, us):
        self.now += round(us * 1000)

    def monotonic_ns(self):
        return self.now


@pytest.mark.parametrize("level", [0x00, 0xFF])
def test_init_reports_a_part_that_does_not_answer(level):
    t = _Time()
    radio = NRF24L01Driver(_Floating(level), _Line(), delay=t, clock=t)
    with pytest.raises(NotRespondingError, match="TX_ADDR"):
        radio.init()


def test_configure_programs_the_registers(clock, medium):
    node = Node(clock, medium, "n")
    node.radio.init()
    node.radio.configure(channel=76, data_rate_bps=250_000, power_dbm=-6, address=ADDRESS,
                         crc_bytes=1, retries=15, retry_delay_us=1500, dynamic=True)
    v = node.chip.regs.values
    assert v[0x00] == 0x0A                     # EN_CRC, 1-byte CRC, PWR_UP, PTX
    assert (v[0x01], v[0x02], v[0x03], v[0x04], v[0x05], v[0x06]) == \
        (0x3F, 0x01, 0x03, 0x5F, 76, 0x24)
    assert v[0x10] == v[0x0A] == 0x0504030201
    assert (v[0x1C], v[0x1D]) == (0x3F, 0x05)
    assert node.chip.data_rate_bps == 250_000 and node.chip.tx_power_dbm == -6
    assert node.board.misuse.records == []
    assert node.chip.mode == "standby_i"


def test_init_unlocks_the_original_parts_features_even_when_already_unlocked(clock, medium):
    plus = Node(clock, medium, "plus")
    original = Node(clock, medium, "original", variant="nrf24l01")
    plus.radio.init()
    original.radio.init()
    assert plus.radio.features_unlocked and not plus.radio.needed_activate
    assert original.radio.features_unlocked and original.radio.needed_activate
    again = NRF24L01Driver(original.radio.spi, original.ce, original.irq, delay=original.board,
                           clock=original.board)
    again.init()                               # MCU reset, chip still activated (§1.4, #401)
    assert again.features_unlocked and not again.needed_activate
    again.configure(**TELEMETRY, dynamic=True)
    assert original.chip.regs.read(0x1D) == 0x05


@pytest.mark.parametrize(("argument", "value"), [
    ("channel", 126), ("data_rate_bps", 500_000), ("power_dbm", 3), ("address", b"\x01\x02"),
    ("crc_bytes", 0), ("retries", 16), ("retry_delay_us", 300), ("payload_size", 33)])
def test_configure_rejects_bad_arguments(clock, medium, argument, value):
    node = Node(clock, medium, "n")
    node.radio.init()
    with pytest.raises(RadioConfigError, match=argument):
        node.radio.configure(**{**TELEMETRY, argument: value})


def test_retry_delay_must_cover_the_ack():
    # §4.6: 250 kbps needs ARD >= 500 us, 1500 us with ACK payloads; 250/500 us otherwise
    assert minimum_retry_delay_us(250_000, False) == 500
    assert minimum_retry_delay_us(250_000, True) == 1500
    assert minimum_retry_delay_us(2_000_000, True) == 500
    with pytest.raises(RadioConfigError, match="retry_delay_us"):
        NRF24L01Driver(_Floating(0), _Line(), delay=_Time(), clock=_Time()).configure(
            **{**TELEMETRY, "retry_delay_us": 250})


# -- sending and receiving ----------------------------------------------------------------------
@pytest.mark.parametrize(("tx_irq", "rx_irq"), [(True, True), (False, False)])
def test_send_and_receive(clock, medium, tx_irq, rx_irq):
    tx, rx = _link(clock, medium, tx_irq=tx_irq, rx_irq=rx_irq)
    for i in range(5):
        result = tx.radio.send(bytes([i]) * 12)
        assert result.ok and not result.lost and result.retransmits == 0
        assert rx.radio.receive() == (0, bytes([i]) * 12)
    assert rx.radio.receive() is None
    assert tx.board.misuse.records == [] and rx.board.misuse.records == []


@pytest.mark.parametrize("rx_irq", [True, False])
def test_poll_reads_every_waiting_payload_and_never_waits(clock, medium, rx_irq):
    tx, rx = _link(clock, medium, rx_irq=rx_irq)
    for i in range(3):  # three payloads: the RX FIFO's depth
        assert tx.radio.send(bytes([i]) * 12).ok
    for i in range(3):
        assert rx.radio.poll() == (0, bytes([i]) * 12)
    bus = rx.board.spi(0)
    bus.enable_log()
    before = clock.now_ns
    assert rx.radio.poll() is None
    assert rx.radio.poll() is None
    # one frame finds the FIFO empty; with IRQ wired (high, FIFO seen empty) the next look
    # makes none (section 6.3's IRQ-driven read), without it every look asks STATUS
    assert [mosi for _, _, _, mosi, _ in bus.log] == [b"\x27\x40"] * (1 if rx_irq else 2)
    assert clock.now_ns - before == sum(end - start for _, start, end, _, _ in bus.log)


def test_short_payloads_are_padded_to_the_static_size(clock, medium):
    tx, rx = _link(clock, medium)
    assert tx.radio.send(b"abc").ok
    assert rx.radio.receive() == (0, b"abc" + bytes(9))
    with pytest.raises(RadioConfigError, match="payload"):
        tx.radio.send(bytes(13))


def test_dynamic_payloads_and_ack_payloads(clock, medium):
    tx, rx = _link(clock, medium, dynamic=True, ack_payloads=True)
    assert rx.radio.write_ack_payload(0, b"cmd")
    result = tx.radio.send(b"telemetry!")
    assert result.ok and result.ack_payload == b"cmd"
    assert rx.radio.receive() == (0, b"telemetry!")
    assert tx.radio.send(b"x").ack_payload is None
    assert rx.radio.receive() == (0, b"x")


def test_no_ack_send(clock, medium):
    tx, rx = _link(clock, medium)
    result = tx.radio.send(b"fire&forget!", no_ack=True)
    assert result.ok and rx.radio.receive() == (0, b"fire&forget!")
    assert rx.chip.stats.acks_sent == 0


def test_lost_ack_is_retried_and_received_once(clock):
    medium = ScriptedMedium(clock, drop=lambda packet, rx, i: i == 1)
    tx, rx = _link(clock, medium)
    result = tx.radio.send(b"twelve bytes")
    assert result.ok and result.retransmits == 1
    assert rx.radio.receive() == (0, b"twelve bytes")
    assert rx.radio.receive() is None
    assert rx.chip.stats.duplicates == 1


def test_max_rt_flushes_and_reports_lost(clock, medium):
    tx, rx = _link(clock, medium)
    rx.radio.power_down()
    result = tx.radio.send(b"nobody hears")
    assert result.lost and not result.ok and result.retransmits == 3
    assert tx.chip.tx_fifo_level == 0 and tx.radio.observe_tx() == (1, 3)
    assert tx.radio.send(b"still nobody").lost
    assert tx.radio.observe_tx() == (2, 3)


def test_a_radio_that_never_transmits_times_out(clock, medium):
    tx, _rx = _link(clock, medium)
    tx.radio.power_down()
    start = clock.now_ns
    result = tx.radio.send(b"powered down")
    assert result.timed_out and not result.ok and not result.lost
    settings = tx.radio.settings
    toa = time_on_air_us(5, 12, 2, 250_000)
    worst_us = (settings.retries + 1) * (130 + toa + settings.retry_delay_us)
    assert clock.now_ns - start >= worst_us * US
    assert tx.chip.tx_fifo_level == 0


def test_receive_waits_at_most_its_timeout(clock, medium):
    _tx, rx = _link(clock, medium)
    start = clock.now_ns
    assert rx.radio.receive(timeout_us=2000) is None
    assert 2000 * US <= clock.now_ns - start <= 2100 * US


def test_a_node_can_send_and_listen_in_turn(clock, medium):
    a, b = _link(clock, medium)
    assert a.radio.send(b"ping").ok and b.radio.receive() == (0, b"ping" + bytes(8))
    a.radio.start_listening()
    assert b.radio.send(b"pong").ok
    assert a.radio.receive() == (0, b"pong" + bytes(8))
    b.radio.start_listening()
    assert a.radio.send(b"again").ok
    assert b.radio.receive() == (0, b"again" + bytes(7))


def test_multiceiver_pipes(clock, medium):
    ground = Node(clock, medium, "ground")
    ground.radio.init()
    ground.radio.configure(**TELEMETRY)
    ground.radio.open_reading_pipe(1, b"\xa1\xb2\xc3\xd4\xe5")
    ground.radio.open_reading_pipe(3, b"\xa3")
    with pytest.raises(RadioConfigError, match="upper bytes"):
        ground.radio.open_reading_pipe(4, b"\xa4\x00\x00\x00\x00")
    ground.radio.start_listening()
    for name, address, pipe in (("p1", b"\xa1\xb2\xc3\xd4\xe5", 1),
                                ("p3", b"\xa3\xb2\xc3\xd4\xe5", 3), ("p0", ADDRESS, 0)):
        node = Node(clock, medium, name)
        node.radio.init()
        node.radio.configure(**{**TELEMETRY, "address": address})
        assert node.radio.send(name.encode()).ok
        assert ground.radio.receive() == (pipe, name.encode() + bytes(10))
    ground.radio.close_reading_pipe(3)
    assert node.radio.send(b"closed?").ok          # pipe 0 still open
    assert ground.radio.receive()[0] == 0


def test_driver_api_errors(clock, medium):
    tx, _rx = _link(clock, medium)
    with pytest.raises(NRF24L01Error, match="ACK payloads"):
        tx.radio.write_ack_payload(0, b"x")
    with pytest.raises(RadioConfigError, match="pipe"):
        tx.radio.open_reading_pipe(6, b"\x01")
    with pytest.raises(RadioConfigError, match="poll_us"):
        NRF24L01Driver(tx.radio.spi, tx.ce, delay=tx.board, clock=tx.board, poll_us=0)


# -- user-space code on a Linux-like board (board.spidev()) -------------------------------------
class UserSpaceRadio:
    """What someone writes on a Raspberry Pi with py-spidev and a GPIO line: no driver module,
    plain register writes, ``time.sleep`` for waits."""

    def __init__(self, board, time_module):
        self.spi = board.spidev()
        self.spi.open(0, 0)
        self.spi.mode = 0
        self.spi.max_speed_hz = 8_000_000
        self.ce = board.pin("NRF_CE")
        self.time = time_module

    def reg(self, register, *values):
        return self.spi.xfer2([0x20 | register, *values])[0]

    def begin(self, channel, address, payload_size):
        self.ce.value = 0
        self.reg(0x00, 0x0C)                      # CRC16, powered down
        self.reg(0x01, 0x3F)
        self.reg(0x02, 0x01)
        self.reg(0x03, 0x03)
        self.reg(0x04, 0x5F)                      # ARD 1500 us, 15 retries
        self.reg(0x05, channel)
        self.reg(0x06, 0x26)                      # 250 kbps, 0 dBm
        self.reg(0x0A, *address)
        self.reg(0x10, *address)
        self.reg(0x11, payload_size)
        self.reg(0x07, 0x70)
        self.spi.xfer2([0xE1])
        self.spi.xfer2([0xE2])
        self.reg(0x00, 0x0E)                      # power up
        self.time.sleep(0.005)
        self.size = payload_size

    def listen(self):
        self.reg(0x00, 0x0F)
        self.ce.value = 1
        self.time.sleep(0.00013)

    def write(self, data):
        self.spi.xfer2([0xA0, *data])
        self.ce.value = 1
        self.time.sleep(0.000015)
        self.ce.value = 0
        deadline = self.time.monotonic() + 0.1
        while self.time.monotonic() < deadline:
            status = self.spi.xfer2([0xFF])[0]
            if status & 0x30:
                break
            self.time.sleep(0.0001)
        self.reg(0x07, 0x70)
        if status & 0x10:
            self.spi.xfer2([0xE1])
        return bool(status & 0x20)

    def read(self):
        status = self.spi.xfer2([0xFF])[0]
        if status >> 1 & 7 == 7:
            return None
        data = bytes(self.spi.xfer2([0x61] + [0xFF] * self.size)[1:])
        self.reg(0x07, 0x40)
        return data


def _user_space_pair(clock, medium):
    time_module = clock.time_module()
    air, ground = Node(clock, medium, "uav"), Node(clock, medium, "ground")
    sender, receiver = UserSpaceRadio(air.board, time_module), \
        UserSpaceRadio(ground.board, time_module)
    return air, ground, sender, receiver


def _five_metres(clock):
    return RadioChannel(clock, np.random.SeedSequence(2015), distance_m=5.0)


def test_user_space_radios_exchange_packets_with_acks(clock):
    """The bar: two radios 5 m apart on the calibrated channel, driven by ordinary user-space
    code, exchange packets with ACKs."""
    channel = _five_metres(clock)
    air, ground, sender, receiver = _user_space_pair(clock, channel)
    for radio in (sender, receiver):
        radio.begin(40, ADDRESS, 12)
    receiver.listen()
    received = []
    for i in range(20):
        assert sender.write(f"attitude {i:03d}".encode()[:12])
        received.append(receiver.read())
    assert received == [f"attitude {i:03d}".encode()[:12] for i in range(20)]
    assert air.chip.stats.acks_received == 20
    assert ground.chip.stats.acks_sent == 20 + ground.chip.stats.duplicates
    assert channel.stats.deliveries >= 40
    assert air.board.misuse.records == [] and ground.board.misuse.records == []


def test_a_radio_on_another_channel_hears_nothing_and_the_sender_reports_max_rt(clock):
    """The bar: MAX_RT comes after ARC retries, at (ARC + 1) (130 us + T_OA + ARD) after the CE
    edge (§4.4), computed here from the settings."""
    channel = _five_metres(clock)
    air, ground, sender, receiver = _user_space_pair(clock, channel)
    sender.begin(40, ADDRESS, 12)
    receiver.begin(41, ADDRESS, 12)
    receiver.listen()
    falls, rises = [], []
    air.irq.on_edge(lambda _p, _l: falls.append(clock.now_ns), "falling")
    air.ce.on_edge(lambda _p, _l: rises.append(clock.now_ns), "rising")
    assert not sender.write(b"anybody out?")
    assert receiver.read() is None and ground.chip.stats.received == 0
    arc, ard_us = 15, 1500
    toa_us = (8 * (1 + 5 + 12 + 2) + 9) / 250_000 * 1e6
    expected_ns = round((arc + 1) * (130 + toa_us + ard_us) * US)
    assert falls[0] - rises[0] == expected_ns
    assert air.chip.regs.values[0x08] == 0x10 | arc
    assert air.chip.stats.packets_sent == arc + 1
    assert channel.stats.deliveries == arc + 1       # every copy reached the other radio ...
    assert ground.chip.stats.crc_failures == 0       # ... which ignored it: wrong RF channel


def test_the_driver_reports_max_rt_in_the_time_the_datasheet_implies(clock, medium):
    tx, rx = _link(clock, medium)
    rx.radio.configure(**{**TELEMETRY, "channel": 41})
    rx.radio.start_listening()
    result = tx.radio.send(b"twelve bytes")
    assert isinstance(result, TxResult) and result.lost and result.retransmits == 3
    toa = time_on_air_us(5, 12, 2, 250_000)
    implied_ns = round(4 * (130 + toa + 1500) * US)
    upload_ns = 13 * 8 * 1000 // 8          # 13 bytes at 8 MHz
    assert implied_ns + upload_ns <= result.elapsed_ns <= implied_ns + upload_ns + 40 * US


def test_far_beyond_sensitivity_bit_errors_fail_the_crc(clock):
    """At 900 m the calibrated channel's mean power is below the -94 dBm sensitivity: packets
    arrive with bit errors, the chip rejects them on their CRC, and the driver retries."""
    channel = RadioChannel(clock, np.random.SeedSequence(7), distance_m=900.0)
    tx, rx = _link(clock, channel, retries=15)
    results, got = [], []
    for i in range(30):
        results.append(tx.radio.send(bytes([i]) * 12))
        while (packet := rx.radio.receive()) is not None:
            got.append(packet[1])
    assert channel.stats.corrupted > 0 and rx.chip.stats.crc_failures > 0
    assert sum(r.retransmits for r in results) > 0
    delivered = [bytes([i]) * 12 for i, r in enumerate(results) if r.ok]
    assert set(delivered) <= set(got)                  # TX_DS only for what arrived intact
