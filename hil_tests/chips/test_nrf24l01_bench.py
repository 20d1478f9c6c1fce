"""Wall time of the radio's share of one 100 Hz telemetry packet: the firmware driver loads 12
bytes over SPI, pulses CE, the packet crosses a lossless medium (and its ACK comes back), the
ground's driver reads it out. Run with ``--benchmark-enable -m benchmark``."""

from __future__ import annotations

import itertools

import pytest

from emulator.clock import VirtualClock
from emulator.radio.air import PerfectMedium
from hil_tests.drivers.test_nrf24l01_driver import TELEMETRY, Node


def _rig(**settings):
    clock = VirtualClock()
    medium = PerfectMedium(clock)
    air, ground = Node(clock, medium, "uav"), Node(clock, medium, "ground")
    for node in (air, ground):
        node.radio.init()
        node.radio.configure(**{**TELEMETRY, **settings})
    ground.radio.start_listening()
    clock.advance(200_000)
    return air.radio, ground.radio


@pytest.mark.benchmark
@pytest.mark.parametrize("auto_ack", [True, False], ids=["esb-ack", "no-ack"])
def test_telemetry_packet_tx_to_rx(benchmark, auto_ack):
    sender, receiver = _rig(auto_ack=auto_ack, retries=3 if auto_ack else 0)
    count = itertools.count()

    def one_packet():
        payload = next(count).to_bytes(12, "little")  # new telemetry each frame: no cache hits
        sent = sender.send(payload)
        return payload, sent, receiver.receive()

    payload, sent, got = benchmark(one_packet)
    assert sent.ok and got == (0, payload)


@pytest.mark.benchmark
def test_status_read(benchmark):
    sender, _receiver = _rig()
    assert benchmark(sender.status) == 0x0E
