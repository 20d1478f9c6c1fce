"""Radio faults: what the air does to packets, on top of the channel's calibrated physics.

They are consulted by :class:`~emulator.radio.channel.RadioChannel` for every delivery of a
packet to a receiver while installed. Corruption is done the way the channel does it for
interference: the bits inside a span become coin tosses, so the receiver's own CRC check is what
rejects the packet (and a packet whose random bits happen to come out right survives, as on air).

* :class:`BurstLoss`: in each window every delivery (to ``receiver``, or to all) is corrupted
  over the part of the packet inside the window.
* :class:`Interference`: a foreign transmitter on one RF channel: in each window, packets on
  ``rf_channel`` see it busy a fraction ``duty`` of the time, in bursts of mean ``burst_s``.
* :class:`OutOfRange`: in each window the distance of every pair involving ``radio`` (both
  directions: packets and their ACKs) is ``distance_m``; the channel's physics does the rest.

``injected`` counts the deliveries each fault changed.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import ConfigError, check_range
from ..radio.air import AirPacket, AirReceiver
from ..radio.channel import RadioChannel
from ..radio.draws import UniformDraws
from ..radio.interference import OccupancyProcess
from .base import Fault
from .i2c import check_count
from .timing import FaultTiming


class ChannelFault(Fault):
    """A fault of the air of the channel it is installed on (hooks do nothing by default)."""

    layer = "radio"
    per_window = True
    unit = "delivery"

    def __init__(self, timing: FaultTiming | None = None, *, radio: object | None = None,
                 name: str | None = None, seed: int = 0) -> None:
        super().__init__(timing, name=name, seed=seed)
        self.radio = radio
        self.channel: RadioChannel | None = None

    def parameters(self) -> dict[str, Any]:
        radio = self.radio
        return {"radio": None if radio is None else getattr(radio, "name", repr(radio))}

    def install(self, target: RadioChannel) -> ChannelFault:
        if not isinstance(target, RadioChannel):
            raise ConfigError("target", target, "an emulator.radio.channel.RadioChannel")
        if self.radio is not None and not target.attached(self.radio):
            raise ConfigError("radio", self.radio, "a radio attached to this channel (or None)")
        self._installing("radio channel")
        target.add_fault(self)
        self.channel = target
        return self

    def remove(self) -> None:
        if self.channel is None or not self.installed:
            return
        self.channel.remove_fault(self)
        self.installed = False
        self.channel = None

    def _windows(self, packet: AirPacket) -> list[tuple[int, int]]:
        """The parts of the packet's time on air inside windows that happen."""
        out = []
        for index, start, end in self.timing.windows_between(packet.start_ns - 1,
                                                              packet.end_ns - 1):
            if self.window_happens(index):
                out.append((max(start, packet.start_ns),
                            packet.end_ns if end is None else min(end, packet.end_ns)))
        return out

    def distance_m(self, packet: AirPacket, receiver: AirReceiver, distance_m: float) -> float:
        return distance_m

    def corrupt_spans(self, packet: AirPacket, receiver: AirReceiver, receiver_index: int,
                      spans: list[tuple[float, float]]) -> None:
        """Append the spans in which ``receiver`` gets random bits."""


class BurstLoss(ChannelFault):
    """Deliveries corrupted in each window (to ``receiver``, or to every radio)."""

    kind = "radio.burst_loss"

    def __init__(self, timing: FaultTiming | None = None, *, receiver: object | None = None,
                 name: str | None = None, seed: int = 0) -> None:
        super().__init__(timing, radio=receiver, name=name, seed=seed)

    def corrupt_spans(self, packet: AirPacket, receiver: AirReceiver, receiver_index: int,
                      spans: list[tuple[float, float]]) -> None:
        if self.radio is not None and receiver is not self.radio:
            return
        parts = self._windows(packet)
        if parts:
            self.injected += 1
            spans.extend(parts)


class Interference(ChannelFault):
    """A foreign transmitter on RF channel ``rf_channel`` in each window (see the module
    docstring); ``duty = 1`` occupies the whole window."""

    kind = "radio.interference"

    def __init__(self, rf_channel: int, *, duty: float = 1.0, burst_s: float = 1e-3,
                 timing: FaultTiming | None = None, receiver: object | None = None,
                 name: str | None = None, seed: int = 0) -> None:
        super().__init__(timing, radio=receiver, name=name, seed=seed)
        self.rf_channel = check_count("rf_channel", rf_channel, 0, 125)
        check_range("duty", duty, 0.001, 1.0)
        check_range("burst_s", burst_s, 1e-6, 10.0, "s")
        self.duty = float(duty)
        self.burst_s = float(burst_s)
        self._occupancy: dict[int, OccupancyProcess] = {}

    def parameters(self) -> dict[str, Any]:
        return {**super().parameters(), "rf_channel": self.rf_channel, "duty": self.duty,
                "burst_s": self.burst_s}

    def _process(self, receiver_index: int) -> OccupancyProcess:
        process = self._occupancy.get(receiver_index)
        if process is None:
            root = self._root
            draws = UniformDraws(np.random.SeedSequence(
                root.entropy, spawn_key=(*root.spawn_key, 4, receiver_index)))
            process = OccupancyProcess(self.duty, self.burst_s * 1e9, draws)
            self._occupancy[receiver_index] = process
        return process

    def corrupt_spans(self, packet: AirPacket, receiver: AirReceiver, receiver_index: int,
                      spans: list[tuple[float, float]]) -> None:
        if packet.rf_channel != self.rf_channel:
            return
        if self.radio is not None and receiver is not self.radio:
            return
        parts = self._windows(packet)
        if not parts:
            return
        if self.duty < 1.0:
            busy = self._process(receiver_index).busy_spans(packet.start_ns, packet.end_ns,
                                                            packet.start_ns)
            parts = [(max(a, s), min(b, e)) for a, b in parts for s, e in busy
                     if max(a, s) < min(b, e)]
        if parts:
            self.injected += 1
            spans.extend(parts)


class OutOfRange(ChannelFault):
    """``radio`` (None: every radio) at ``distance_m`` from the others in each window."""

    kind = "radio.out_of_range"

    def __init__(self, distance_m: float = 2000.0, *, timing: FaultTiming | None = None,
                 radio: object | None = None, name: str | None = None, seed: int = 0) -> None:
        super().__init__(timing, radio=radio, name=name, seed=seed)
        check_range("distance_m", distance_m, 0.01, 1e6, "m")
        self.distance = float(distance_m)

    def parameters(self) -> dict[str, Any]:
        return {**super().parameters(), "distance_m": self.distance}

    def distance_m(self, packet: AirPacket, receiver: AirReceiver, distance_m: float) -> float:
        radio = self.radio
        if radio is not None and receiver is not radio and packet.sender is not radio:
            return distance_m
        if not self.active_at(packet.start_ns):
            return distance_m
        self.injected += 1
        return self.distance
