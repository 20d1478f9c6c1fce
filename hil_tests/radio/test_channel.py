"""The radio channel as a Medium: who receives what, when, at what power; determinism; loss
with distance; ACKs; correlated retries; collisions between attached radios."""

import itertools
import math

import numpy as np
import pytest

from emulator.clock import VirtualClock
from emulator.errors import ConfigError
from emulator.radio.calibration import PAPER_LINK, LinkConfiguration, packet_loss
from emulator.radio.channel import ChannelModel, RadioChannel

from .air_rig import ADDRESS, Recorder, air_packet, link, send_and_count
from .esb_bits import accepted, esb_packet

TELEMETRY = bytes(range(10))
ACK_LINK = LinkConfiguration(payload_bytes=0)
TURNAROUND_NS = 130_000  # datasheet section 3.3: RX -> TX settling before the ACK


def _bits(payload=TELEMETRY):
    return esb_packet(ADDRESS, payload)


def test_every_other_radio_receives_at_the_packets_end():
    channel, uav, ground = link(5.0)
    third = Recorder("third").attach_to(channel)
    bits, nbits = _bits()
    packet = air_packet(uav, 1_000, bits, nbits)
    channel.transmit(packet)
    assert ground.received == [] and third.received == []
    channel.clock.advance(10_000_000)
    assert uav.received == []
    for radio in (ground, third):
        (rx,) = radio.received
        assert rx.time_ns == packet.end_ns
        assert rx.packet is packet
        assert rx.bits == bits  # 5 m: a 20+ dB fade would be needed to flip a bit
    assert channel.stats.transmissions == 1 and channel.stats.deliveries == 2


def test_a_radio_attached_after_traffic_receives_the_next_packets():
    """Each radio's list of peers (who its packets reach) is rebuilt on every attach."""
    channel, uav, ground = link(5.0)
    bits, nbits = _bits()
    channel.transmit(air_packet(uav, 1_000, bits, nbits))
    channel.clock.advance(10_000_000)
    third = Recorder("third").attach_to(channel)
    channel.transmit(air_packet(uav, 11_000_000, bits, nbits))
    channel.transmit(air_packet(third, 22_000_000, bits, nbits))
    channel.clock.advance(20_000_000)
    assert [rx.packet.sender for rx in ground.received] == [uav, uav, third]
    assert [rx.packet.sender for rx in third.received] == [uav]
    assert [rx.packet.sender for rx in uav.received] == [third]


def test_received_power_is_the_mean_plus_a_fade_of_mean_one():
    channel, uav, ground = link(150.0, seed=3)
    bits, nbits = _bits()
    for i in range(4000):
        channel.transmit(air_packet(uav, channel.clock.now_ns, bits, nbits, tx_power_dbm=-6.0))
        channel.clock.advance(50_000_000 + i)
    mean_dbm = channel.model.mean_rx_power_dbm(-6.0, 150.0, 40)
    gains = np.array([10 ** ((r.power_dbm - mean_dbm) / 10) for r in ground.received])
    assert gains.mean() == pytest.approx(1.0, abs=4 * gains.std() / math.sqrt(len(gains)))
    assert gains.std() > 0.3  # it does fade


def test_errors_change_only_the_packets_bits():
    channel, uav, ground = link(2000.0, seed=2)  # far: most packets have errors
    bits, nbits = esb_packet(ADDRESS, bytes(10))  # 145 bits: 7 pad bits in the last byte
    padded = bits[:-1] + bytes([bits[-1] | 0x7F])
    for _ in range(300):
        channel.transmit(air_packet(uav, channel.clock.now_ns, padded, nbits))
        channel.clock.advance(20_000_000)
    assert all(r.bits[-1] & 0x7F == 0x7F and len(r.bits) == len(padded) for r in ground.received)
    assert sum(r.bits != padded for r in ground.received) > 250


def test_bit_errors_fall_at_random_positions():
    channel, uav, ground = link(3000.0, seed=6, interference_duty=0.0)
    bits, nbits = _bits()
    counts = np.zeros(nbits)
    for _ in range(2000):
        channel.transmit(air_packet(uav, channel.clock.now_ns, bits, nbits))
        channel.clock.advance(30_000_000)
    sent = int.from_bytes(bits, "big")
    total = 8 * len(bits)
    for rx in ground.received:
        diff = int.from_bytes(rx.bits, "big") ^ sent
        counts += [(diff >> (total - 1 - i)) & 1 for i in range(nbits)]
    # Same expected count at every position: chi-square with nbits - 1 degrees of freedom.
    chi2 = ((counts - counts.mean()) ** 2 / counts.mean()).sum()
    assert counts.sum() > 5000
    assert chi2 < nbits - 1 + 5 * math.sqrt(2 * (nbits - 1))


def test_distances_default_and_per_pair():
    channel, uav, ground = link(100.0)
    third = Recorder("third").attach_to(channel)
    channel.set_distance(uav, third, 20.0)
    assert channel.distance_between(uav, ground) == 100.0
    assert channel.distance_between(third, uav) == 20.0
    channel.distance_m = 300.0
    assert channel.distance_between(uav, ground) == 300.0
    assert channel.distance_between(uav, third) == 20.0
    channel.set_distance(uav, third, None)
    assert channel.distance_between(uav, third) == 300.0


def test_distance_sets_the_mean_received_power():
    channel, uav, ground = link(10.0, seed=8, rician_k_db=40.0)  # nearly no fading
    bits, nbits = _bits()
    channel.transmit(air_packet(uav, 0, bits, nbits))
    channel.clock.advance(1_000_000)
    channel.distance_m = 100.0
    channel.transmit(air_packet(uav, channel.clock.now_ns, bits, nbits))
    channel.clock.advance(1_000_000)
    near, far = ground.received
    assert near.power_dbm - far.power_dbm == pytest.approx(20.0, abs=0.2)


@pytest.mark.parametrize(("call", "argument"), [
    (lambda: RadioChannel(VirtualClock(), 1, distance_m=0.0), "distance_m"),
    (lambda: RadioChannel(VirtualClock(), 1, distance_m="far"), "distance_m"),
    (lambda: RadioChannel(VirtualClock(), 1, antenna_gain=3.0), "antenna_gain"),
    (lambda: RadioChannel(VirtualClock(), "seed"), "rng"),
    (lambda: RadioChannel(VirtualClock(), 1, rician_k_db=math.nan), "rician_k_db"),
    (lambda: RadioChannel(VirtualClock(), 1, relative_speed_m_s=0.0), "relative_speed_m_s"),
    (lambda: RadioChannel(VirtualClock(), 1, interference_duty=1.0), "interference_duty"),
    (lambda: ChannelModel(sensitivity_dbm={250_000: -94.0}), "sensitivity_dbm"),
])
def test_configuration_errors_name_the_argument(call, argument):
    with pytest.raises(ConfigError) as error:
        call()
    assert error.value.argument == argument
    assert "is not allowed" in str(error.value)


def test_misuse_of_the_air_raises_config_errors():
    channel, uav, _ = link(10.0)
    stranger = Recorder("stranger")
    bits, nbits = _bits()
    with pytest.raises(ConfigError, match=r"packet\.sender"):
        channel.transmit(air_packet(stranger, 0, bits, nbits))
    with pytest.raises(ConfigError, match=r"packet\.data_rate_bps"):
        channel.transmit(air_packet(uav, 0, bits, nbits, rate=500_000))
    with pytest.raises(ConfigError, match=r"packet\.nbits"):
        channel.transmit(air_packet(uav, 0, bits, 8 * len(bits) + 1))
    with pytest.raises(ConfigError, match="radio"):
        channel.attach(uav)
    with pytest.raises(ConfigError, match="radio_b"):
        channel.set_distance(uav, uav, 3.0)
    with pytest.raises(ConfigError, match="radio_a"):
        channel.distance_between(stranger, uav)


def _run(seed, distance=400.0, extra_radio=False, extra_after=0):
    channel, uav, ground = link(distance, seed=seed)
    bits, nbits = _bits()
    for count in range(400):
        if extra_radio and count == extra_after:
            Recorder("extra").attach_to(channel)
        channel.transmit(air_packet(uav, channel.clock.now_ns, bits, nbits))
        channel.clock.advance(10_000_000)
    return [(r.bits, r.power_dbm) for r in ground.received]


def test_same_seed_same_bits_and_powers():
    assert _run(11) == _run(11)
    assert _run(11) != _run(12)


def test_another_radio_does_not_change_an_existing_links_draws():
    assert _run(11) == _run(11, extra_radio=True)


def test_a_radio_attached_mid_traffic_continues_the_existing_links_streams():
    """Attaching rebuilds every node's peers, each with its link's bit-error stream: the
    streams already drawn from are kept, not started again."""
    received = _run(11)
    assert sum(bits != _bits()[0] for bits, _ in received) > 0  # errors drawn before and after
    assert _run(11, extra_radio=True, extra_after=200) == received


def test_seed_may_be_a_generator_or_a_seed_sequence():
    a = RadioChannel(VirtualClock(), np.random.default_rng(5))
    b = RadioChannel(VirtualClock(), np.random.SeedSequence(5))
    assert a._seed.entropy == b._seed.entropy


def test_loss_rises_with_distance():
    model = ChannelModel()
    distances = [10, 25, 50, 100, 150, 200, 250, 300, 350, 400]
    expected = [packet_loss(model, PAPER_LINK, d) for d in distances]
    assert all(a < b for a, b in itertools.pairwise(expected))
    simulated = []
    for d in (50, 250, 400):
        channel, uav, ground = link(d, seed=21)
        simulated.append(1 - send_and_count(channel, uav, ground, [TELEMETRY] * 6000,
                                            spacing_ns=50_000_000) / 6000)
    assert simulated[0] < simulated[1] < simulated[2]


def _exchanges(distance, packets, seed, **parameters):
    """Data UAV -> ground, and for each accepted packet an ACK ground -> UAV 130 us later.
    Returns (data accepted, ACKs accepted)."""
    channel, uav, ground = link(distance, seed=seed, **parameters)
    clock = channel.clock
    data_bits, data_n = _bits()
    ack_bits, ack_n = esb_packet(ADDRESS, b"")
    data_ok = ack_ok = 0
    for _ in range(packets):
        channel.transmit(air_packet(uav, clock.now_ns, data_bits, data_n))
        clock.run_until_idle(clock.now_ns + 10_000_000)
        rx = ground.received[-1]
        if accepted(rx.bits, data_n, ADDRESS):
            data_ok += 1
            clock.advance(TURNAROUND_NS)
            channel.transmit(air_packet(ground, clock.now_ns, ack_bits, ack_n))
            clock.run_until_idle(clock.now_ns + 10_000_000)
            ack_ok += accepted(uav.received[-1].bits, ack_n, ADDRESS)
        clock.advance(40_000_000)
    return data_ok, ack_ok


def test_acks_are_lost_too_and_share_their_packets_fade():
    packets = 8000
    unconditional = packet_loss(ChannelModel(), ACK_LINK, 400.0)
    # Independent fades: an ACK is lost as often as any ACK-sized packet.
    data_ok, ack_ok = _exchanges(400.0, packets, seed=31, relative_speed_m_s=math.inf)
    lost = 1 - ack_ok / data_ok
    sigma = math.sqrt(unconditional * (1 - unconditional) / data_ok)
    assert lost == pytest.approx(unconditional, abs=3.3 * sigma)
    # Reciprocal, nearly frozen fade 130 us later: a delivered packet's ACK rarely fades out.
    data_ok, ack_ok = _exchanges(400.0, packets, seed=31)
    correlated = 1 - ack_ok / data_ok
    assert 0 < correlated < unconditional - 3.3 * sigma


def _loss_runs(spacing_ns, packets, seed, **parameters):
    channel, uav, ground = link(400.0, seed=seed, **parameters)
    bits, nbits = _bits()
    for _ in range(packets):
        channel.transmit(air_packet(uav, channel.clock.now_ns, bits, nbits))
        channel.clock.advance(spacing_ns)
    lost = np.array([not accepted(r.bits, nbits, ADDRESS) for r in ground.received])
    return lost.mean(), lost[1:][lost[:-1]].mean()


def test_retries_see_correlated_fades_unless_the_link_moves_fast():
    # Retries 1.24 ms apart (612 us packet + ARD 500 us + 130 us settling) at 5 m/s: Tc = 10 ms.
    p, p_after_loss = _loss_runs(1_242_000, 20_000, seed=41)
    assert p_after_loss > 3 * p
    p, p_after_loss = _loss_runs(1_242_000, 20_000, seed=41, relative_speed_m_s=math.inf)
    assert p_after_loss < 2 * p


def _collide(second_distance, second_offset_ns, rf_channel=40):
    channel, a, b = link(10.0, seed=51, interference_duty=0.0, rician_k_db=40.0)
    c = Recorder("c").attach_to(channel)
    channel.set_distance(c, b, second_distance)
    bits, nbits = _bits()
    first = air_packet(a, 0, bits, nbits)
    second = air_packet(c, second_offset_ns, bits, nbits, rf_channel=rf_channel)
    channel.transmit(first)
    channel.clock.advance(second_offset_ns)
    channel.transmit(second)
    channel.clock.advance(10_000_000)
    return [accepted(r.bits, nbits, ADDRESS) for r in b.received], channel.stats.collisions


def test_overlapping_packets_of_equal_power_destroy_each_other():
    assert _collide(10.0, 100_000) == ([False, False], 2)


def test_a_packet_captures_the_receiver_over_one_7_db_weaker():
    # Datasheet section 5: co-channel C/I 7 dB at 250 kbps. 10 m vs 30 m is 9.5 dB.
    assert _collide(30.0, 100_000) == ([True, False], 1)


def test_no_collision_without_overlap_or_on_another_rf_channel():
    assert _collide(10.0, 700_000) == ([True, True], 0)
    assert _collide(10.0, 100_000, rf_channel=42) == ([True, True], 0)


def test_the_mean_power_follows_a_new_model_and_distance():
    # the channel keeps the mean received power per (power, distance, RF channel); a packet
    # after a change of distance or of the whole model must see the new figure
    channel, uav, ground = link(50.0, seed=4, rician_k_db=40.0)
    bits, nbits = _bits()

    def received_dbm() -> float:
        channel.transmit(air_packet(uav, channel.clock.now_ns, bits, nbits))
        channel.clock.advance(50_000_000)
        return ground.received[-1].power_dbm

    near = received_dbm()
    channel.distance_m = 500.0
    far = received_dbm()
    assert near - far == pytest.approx(20.0, abs=1.0)  # free space: 20 dB per decade, K 40 dB
    channel.model = ChannelModel(antenna_gain_dbi=10.8107, rician_k_db=40.0)
    assert received_dbm() - far == pytest.approx(20.0, abs=1.0)  # 10 dB more at each end
