"""Radio faults on the calibrated channel: burst loss, interference on one RF channel, a
receiver out of range. The receiver's own CRC check decides what is lost."""

import pytest

from emulator.errors import ConfigError
from emulator.faults import BurstLoss, FaultTiming, Interference, OutOfRange
from hil_tests.radio.air_rig import ADDRESS, Recorder, air_packet, link
from hil_tests.radio.esb_bits import accepted, esb_packet

MS = 1_000_000  # the links below have no foreign interference: only the faults lose packets
SPACING_NS = 2 * MS


def _send(channel, sender, count, rf_channel=40):
    clock = channel.clock
    for i in range(count):
        bits, nbits = esb_packet(ADDRESS, bytes(range(16)), pid=i % 4)
        channel.transmit(air_packet(sender, clock.now_ns, bits, nbits, rf_channel=rf_channel))
        clock.advance(SPACING_NS)


def _accepted(receiver, since=0):
    return [accepted(r.bits, r.packet.nbits, ADDRESS) for r in receiver.received[since:]]


def test_burst_loss_corrupts_every_delivery_in_its_window():
    channel, uav, ground = link(5.0, interference_duty=0.0)
    fault = BurstLoss(FaultTiming(at_s=0.020, for_s=0.040)).install(channel)
    _send(channel, uav, 50)
    ok = _accepted(ground)
    for good, reception in zip(ok, ground.received, strict=True):
        packet = reception.packet
        if packet.end_ns <= 20 * MS or packet.start_ns >= 60 * MS:
            assert good
        elif packet.start_ns >= 20 * MS and packet.end_ns <= 60 * MS:
            assert not good
    assert 19 <= ok.count(False) <= 21
    assert fault.injected >= ok.count(False)


def test_burst_loss_for_one_receiver_spares_the_other():
    channel, uav, ground = link(5.0, interference_duty=0.0)
    other = Recorder("spare").attach_to(channel)
    BurstLoss(receiver=ground).install(channel)
    _send(channel, uav, 10)
    assert not any(_accepted(ground)) and all(_accepted(other))


def test_interference_hits_its_rf_channel_only():
    channel, uav, ground = link(5.0, interference_duty=0.0)
    fault = Interference(40, duty=1.0).install(channel)
    _send(channel, uav, 20, rf_channel=40)
    _send(channel, uav, 20, rf_channel=41)
    ok = _accepted(ground)
    assert not any(ok[:20]) and all(ok[20:])
    assert fault.injected == 20


def test_partial_interference_loses_about_its_duty():
    channel, uav, ground = link(5.0, interference_duty=0.0)
    Interference(40, duty=0.3, burst_s=0.5e-3, seed=4).install(channel)
    _send(channel, uav, 400)
    lost = _accepted(ground).count(False) / 400
    assert 0.25 < lost < 0.7  # a packet lasts about 0.6 ms: bursts overlapping it count too


def test_out_of_range_lowers_the_power_and_loses_the_packets_in_its_window():
    channel, uav, ground = link(5.0, interference_duty=0.0)
    fault = OutOfRange(3000.0, timing=FaultTiming(at_s=0.010, for_s=0.020),
                       radio=ground).install(channel)
    _send(channel, uav, 20)
    powers = [r.power_dbm for r in ground.received]
    ok = _accepted(ground)
    window = [10 * MS <= r.packet.start_ns < 30 * MS for r in ground.received]
    assert all(not good for good, inside in zip(ok, window, strict=True) if inside)
    assert all(good for good, inside in zip(ok, window, strict=True) if not inside)
    near = max(p for p, inside in zip(powers, window, strict=True) if inside)
    assert near < min(p for p, inside in zip(powers, window, strict=True) if not inside) - 40
    assert fault.injected == sum(window)
    assert channel.distance_between(uav, ground) == 5.0


def test_radio_faults_need_an_attached_radio():
    channel, _, _ = link(5.0, interference_duty=0.0)
    with pytest.raises(ConfigError):
        OutOfRange(radio=object()).install(channel)
    with pytest.raises(ConfigError):
        Interference(126)
    with pytest.raises(ConfigError):
        BurstLoss().install("air")
