"""Speed of the radio channel and of the ground link, per 100 Hz telemetry packet.

Run with ``python -m pytest hil_tests/radio --benchmark-enable -m benchmark``. The whole packet
path (SPI load, air, receive, UART, decode) has a 100 us budget; these are its channel and
UART-frame parts.
"""

import pytest

from drivers.telemetry import FrameEncoder, pack_telemetry
from emulator.radio.air import AirPacket
from hil.pc_link import FrameDecoder, TelemetryMonitor

from .air_rig import ADDRESS, link
from .esb_bits import esb_packet

pytestmark = pytest.mark.benchmark


def test_channel_delivery_per_packet(benchmark):
    channel, uav, ground = link(200.0, seed=1)
    bits, nbits = esb_packet(ADDRESS, pack_telemetry(1, 1.0, 2.0, 3.0))
    clock = channel.clock
    received = ground.received

    def one_packet():
        channel.transmit(AirPacket(uav, 40, 250_000, bits, nbits, clock.now_ns, 612_000, 0.0))
        clock.advance(10_000_000)
        received.pop()

    benchmark(one_packet)
    assert channel.stats.deliveries == channel.stats.transmissions >= 1


def test_uart_frame_encode_and_decode(benchmark):
    encoder, decoder = FrameEncoder(), FrameDecoder()
    payload = pack_telemetry(1, 1.0, 2.0, 3.0)

    def one_frame():
        return decoder.feed(encoder.encode(payload))

    frames = benchmark(one_frame)
    assert frames[0].payload == payload and decoder.sequence.lost == 0


def test_telemetry_pack_frame_decode_unpack(benchmark):
    encoder, monitor = FrameEncoder(), TelemetryMonitor()
    state = {"seq": 0}

    def one_sample():
        state["seq"] += 1
        return monitor.feed(encoder.encode(pack_telemetry(state["seq"], 1.25, -3.5, 179.0, 0x20)))

    samples = benchmark(one_sample)
    assert samples[0].yaw_deg == 179.0 and monitor.air.lost == 0
