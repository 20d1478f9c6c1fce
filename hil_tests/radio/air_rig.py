"""Minimal radios for channel tests: they record what the channel hands them, nothing more."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from emulator.clock import VirtualClock
from emulator.radio.air import AirPacket
from emulator.radio.channel import RadioChannel

from .esb_bits import accepted, esb_packet

RATE = 250_000
ADDRESS = bytes([0x34, 0x43, 0x10, 0x10, 0x01])
PREAMBLE_BITS = 8


@dataclass
class Reception:
    time_ns: int
    packet: AirPacket
    bits: bytes
    power_dbm: float


class Recorder:
    """An attached radio that keeps every reception."""

    def __init__(self, name: str) -> None:
        self.name = name
        self.received: list[Reception] = []

    def on_air(self, packet: AirPacket, bits: bytes, rx_power_dbm: float) -> None:
        self.received.append(Reception(self._clock.now_ns, packet, bits, rx_power_dbm))

    def attach_to(self, channel: RadioChannel) -> Recorder:
        self._clock = channel.clock
        channel.attach(self)
        return self

    def __repr__(self) -> str:
        return f"<Recorder {self.name}>"


def air_packet(sender: object, start_ns: int, bits: bytes, nbits: int, *, rf_channel: int = 40,
               rate: int = RATE, tx_power_dbm: float = 0.0) -> AirPacket:
    duration_ns = round((PREAMBLE_BITS + nbits) * 1e9 / rate)
    return AirPacket(sender, rf_channel, rate, bits, nbits, start_ns, duration_ns, tx_power_dbm)


def link(distance_m: float, seed: int = 1, **parameters) -> tuple[RadioChannel, Recorder,
                                                                  Recorder]:
    """A channel with a transmitter (UAV) and a receiver (ground) at ``distance_m``."""
    channel = RadioChannel(VirtualClock(), np.random.SeedSequence(seed), distance_m=distance_m,
                           **parameters)
    return channel, Recorder("uav").attach_to(channel), Recorder("ground").attach_to(channel)


def send_and_count(channel: RadioChannel, sender: Recorder, receiver: Recorder,
                   payloads: list[bytes], spacing_ns: int) -> int:
    """Send one ESB packet per payload, ``spacing_ns`` apart; count those the receiver accepts
    (address match and CRC)."""
    clock = channel.clock
    start = len(receiver.received)
    for i, payload in enumerate(payloads):
        bits, nbits = esb_packet(ADDRESS, payload, pid=i % 4)
        channel.transmit(air_packet(sender, clock.now_ns, bits, nbits))
        clock.advance(spacing_ns)
    return sum(accepted(r.bits, r.packet.nbits, ADDRESS) for r in receiver.received[start:])
