"""What travels between radios: packets on the air, and the channel that carries them.

A transmitting radio hands the channel an :class:`AirPacket` when its transmission starts: the
RF channel and data rate it is on, and the packet's bits after the preamble (address, packet
control field, payload, CRC) exactly as modulated. The channel decides, for every other radio
attached to it, what arrives: the same bits, or bits with errors, and at what power. It calls
the receiver's ``on_air`` when the packet's last bit has arrived; the receiver then applies its
own address, data-rate and CRC rules to those bits, so a corrupted packet fails its CRC rather
than being dropped by fiat.
"""

from __future__ import annotations

from typing import NamedTuple, Protocol

from ..clock import VirtualClock


class AirPacket(NamedTuple):
    """One transmission. ``bits`` is MSB-first packed, ``nbits`` long (preamble excluded).

    Immutable; a named tuple rather than a frozen dataclass because one is made per packet and
    a tuple is built several times faster.
    """

    sender: object
    rf_channel: int
    data_rate_bps: int
    bits: bytes
    nbits: int
    start_ns: int
    duration_ns: int
    tx_power_dbm: float
    preamble_bits: int = 8

    @property
    def end_ns(self) -> int:
        return self.start_ns + self.duration_ns


class AirReceiver(Protocol):
    """A radio as the channel sees it."""

    def on_air(self, packet: AirPacket, bits: bytes, rx_power_dbm: float) -> None:
        """The packet's last bit has arrived here with ``bits`` (errors included)."""


class Medium(Protocol):
    """What a radio transmits into."""

    def attach(self, radio: AirReceiver) -> None: ...

    def transmit(self, packet: AirPacket) -> None: ...


class PerfectMedium:
    """A medium without loss or errors, every radio at the same strong level: for unit tests."""

    def __init__(self, clock: VirtualClock, rx_power_dbm: float = -40.0) -> None:
        self.clock = clock
        self.rx_power_dbm = rx_power_dbm
        self.radios: list[AirReceiver] = []
        self.packets = 0

    def attach(self, radio: AirReceiver) -> None:
        self.radios.append(radio)

    def transmit(self, packet: AirPacket) -> None:
        self.packets += 1
        for radio in self.radios:
            if radio is not packet.sender:
                self.clock.call_at(packet.end_ns, radio.on_air, packet, packet.bits,
                                       self.rx_power_dbm)
