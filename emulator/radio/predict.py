"""What the calibrated channel predicts: raw loss from 10 to 400 m, and the link with retries.

Raw loss comes from the same closed forms the calibration solves (:mod:`.calibration`). With
Enhanced ShockBurst retransmissions the tries of one packet are not independent (the fade is
correlated over the coherence time, a foreign burst may outlast a retry), so those figures come
from running exchanges through :class:`~.channel.RadioChannel` itself: the data packet, and for
each delivered one the ACK 130 us after its end (datasheet section 4.5), a retry ARD + 130 us
after the end of the previous try (datasheet section 9, item 21). A packet counts as delivered
when no bit changed, which the CRC-16 sees in all but 2^-16 of corrupted packets.

``python -m emulator.radio.predict`` prints the tables of docs/radio-model.md.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..clock import VirtualClock
from .air import AirPacket
from .calibration import (
    PAPER_LINK,
    LinkConfiguration,
    fading_survival,
    interference_survival,
    packet_loss,
)
from .channel import ChannelModel, RadioChannel

TURNAROUND_NS = 130_000   # datasheet section 3.3: Tstby2a, RX <-> TX settling
MAX_RETRIES = 15           # SETUP_RETR.ARC is 4 bits


def on_air_ns(link: LinkConfiguration) -> int:
    """Datasheet section 4.4: (8 preamble bits + the packet's bits) / rate."""
    return round((8 + link.nbits) * 1e9 / link.data_rate_bps)


def ack_link(link: LinkConfiguration) -> LinkConfiguration:
    """The empty ACK of ``link``: same rate, address and CRC, no payload."""
    return replace(link, payload_bytes=0)


@dataclass(frozen=True)
class RawLoss:
    """Per-packet loss without retransmission at one distance."""

    distance_m: float
    mean_rx_dbm: float
    fading_loss: float
    interference_loss: float
    loss: float
    ack_loss: float


def raw_loss(model: ChannelModel, link: LinkConfiguration, distance_m: float) -> RawLoss:
    mean = model.mean_rx_power_dbm(link.tx_power_dbm, distance_m, link.rf_channel)
    return RawLoss(distance_m, mean, 1.0 - fading_survival(model, link, distance_m),
                   1.0 - interference_survival(model, link), packet_loss(model, link, distance_m),
                   packet_loss(model, ack_link(link), distance_m))


class _Ear:
    """A radio that only remembers whether the last thing it heard was intact."""

    def __init__(self) -> None:
        self.intact = False

    def on_air(self, packet: AirPacket, bits: bytes, rx_power_dbm: float) -> None:
        self.intact = bits == packet.bits


@dataclass(frozen=True)
class RetryStatistics:
    """Outcome of ``packets`` packets, each given up to 16 tries.

    ``acked_on[k]``: packets whose first ACK came back on try k (index 16: never);
    ``delivered_on[k]``: packets whose data first arrived intact on try k (16: never);
    ``acks_sent`` / ``acks_lost``: ACKs the receiver sent and those the sender missed.
    """

    distance_m: float
    packets: int
    acked_on: tuple[int, ...]
    delivered_on: tuple[int, ...]
    acks_sent: int
    acks_lost: int
    retry_period_ns: int

    def max_rt(self, retries: int) -> float:
        """P(all 1 + ``retries`` tries fail): MAX_RT with ARC = ``retries``."""
        return sum(self.acked_on[retries + 1:]) / self.packets

    def undelivered(self, retries: int) -> float:
        """P(the data never reached the receiver in 1 + ``retries`` tries)."""
        return sum(self.delivered_on[retries + 1:]) / self.packets

    def mean_tries(self, retries: int) -> float:
        tries = sum(min(k, retries) * n for k, n in enumerate(self.acked_on)) / self.packets
        return 1.0 + tries

    @property
    def ack_loss(self) -> float:
        """P(an ACK is lost although its packet arrived), over all tries."""
        return self.acks_lost / self.acks_sent if self.acks_sent else 0.0

    @property
    def first_ack_loss(self) -> float:
        """P(the first try's ACK is lost although the first try arrived)."""
        return 1.0 - self.acked_on[0] / self.delivered_on[0] if self.delivered_on[0] else 0.0


def simulate_retries(model: ChannelModel, link: LinkConfiguration, distance_m: float,
                     packets: int, seed: int, ard_ns: int = 500_000,
                     spacing_ns: int = 25_000_000) -> RetryStatistics:
    """Run ``packets`` exchanges with up to 15 retries through the channel at ``distance_m``.

    ``spacing_ns`` between first tries is longer than 16 tries take (20 ms at 250 kbps with
    ARD = 500 us, the shortest the datasheet allows for an ACK at 250 kbps, section 4.6)."""
    clock = VirtualClock()
    channel = RadioChannel(clock, np.random.SeedSequence(seed), distance_m=distance_m,
                           model=model)
    uav, ground = _Ear(), _Ear()
    channel.attach(uav)
    channel.attach(ground)
    data_ns, ack_ns = on_air_ns(link), on_air_ns(ack_link(link))
    data_bits = bytes(-(-link.nbits // 8))
    ack_link_ = ack_link(link)
    ack_bits = bytes(-(-ack_link_.nbits // 8))
    period_ns = data_ns + ard_ns + TURNAROUND_NS
    acked_on = [0] * (MAX_RETRIES + 2)
    delivered_on = [0] * (MAX_RETRIES + 2)
    acks_sent = acks_lost = 0
    for k in range(packets):
        first = k * spacing_ns
        acked = delivered = MAX_RETRIES + 1
        for attempt in range(MAX_RETRIES + 1):
            start = first + attempt * period_ns
            clock.advance_to(start)
            channel.transmit(AirPacket(uav, link.rf_channel, link.data_rate_bps, data_bits,
                                       link.nbits, start, data_ns, link.tx_power_dbm))
            clock.advance_to(start + data_ns)
            if not ground.intact:
                continue
            delivered = min(delivered, attempt)
            ack_start = start + data_ns + TURNAROUND_NS
            clock.advance_to(ack_start)
            channel.transmit(AirPacket(ground, link.rf_channel, link.data_rate_bps, ack_bits,
                                       ack_link_.nbits, ack_start, ack_ns, link.tx_power_dbm))
            clock.advance_to(ack_start + ack_ns)
            acks_sent += 1
            if uav.intact:
                acked = attempt
                break
            acks_lost += 1
        acked_on[acked] += 1
        delivered_on[delivered] += 1
    return RetryStatistics(distance_m, packets, tuple(acked_on), tuple(delivered_on),
                           acks_sent, acks_lost, period_ns)


DISTANCES_M = (10.0, 25.0, 50.0, 100.0, 150.0, 200.0, 250.0, 300.0, 350.0, 400.0)
RETRY_DISTANCES_M = (100.0, 200.0, 300.0, 400.0)
ARC_VALUES = (0, 1, 2, 3, 5, 10, 15)


def _percent(p: float) -> str:
    return f"{100.0 * p:.3g} %" if p else "0"


def raw_loss_markdown(model: ChannelModel, link: LinkConfiguration = PAPER_LINK) -> str:
    lines = ["| Distance | Mean power | Fading loss | Floor (bursts) | Packet loss | ACK loss |",
             "|---|---|---|---|---|---|"]
    for d in DISTANCES_M:
        row = raw_loss(model, link, d)
        lines.append(f"| {d:.0f} m | {row.mean_rx_dbm:.1f} dBm | {_percent(row.fading_loss)} | "
                     f"{_percent(row.interference_loss)} | {_percent(row.loss)} | "
                     f"{_percent(row.ack_loss)} |")
    return "\n".join(lines)


def retries_markdown(model: ChannelModel, link: LinkConfiguration = PAPER_LINK,
                     packets: int = 200_000, seed: int = 2015) -> str:
    """Three tables: P(MAX_RT) (in brackets: independent tries), P(never delivered), and
    the mean number of tries with the ACK loss."""
    results = [simulate_retries(model, link, d, packets, seed) for d in RETRY_DISTANCES_M]
    arcs = " | ".join(f"ARC={r}" for r in ARC_VALUES)
    rule = "|---|" + "---|" * len(ARC_VALUES)
    max_rt = [f"| Distance | {arcs} |", rule]
    undelivered = [f"| Distance | {arcs} |", rule]
    tries = ["| Distance | ACK lost, packet arrived: first try / all tries | " + arcs + " |",
             "|---|---|" + "---|" * len(ARC_VALUES)]
    for stats in results:
        first_fails = stats.max_rt(0)
        label = f"| {stats.distance_m:.0f} m | "
        max_rt.append(label + " | ".join(
            f"{_percent(stats.max_rt(r))} ({_percent(first_fails ** (r + 1))})"
            for r in ARC_VALUES) + " |")
        undelivered.append(label + " | ".join(_percent(stats.undelivered(r))
                                              for r in ARC_VALUES) + " |")
        tries.append(label + f"{_percent(stats.first_ack_loss)} / {_percent(stats.ack_loss)} | "
                     + " | ".join(
            f"{stats.mean_tries(r):.4f}" for r in ARC_VALUES) + " |")
    note = f"({packets} packets per distance, seed {seed}; 0 means none in the run)"
    return "\n\n".join(["\n".join(max_rt), "\n".join(undelivered), "\n".join(tries), note])


def main() -> None:
    model = ChannelModel()
    print(raw_loss_markdown(model))
    print()
    print(retries_markdown(model))


if __name__ == "__main__":
    main()
