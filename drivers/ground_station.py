"""The ground station's firmware: receive telemetry packets, forward each over the UART.

It is interrupt driven, as a receiver's firmware is: the nRF24L01+ pulls IRQ low when a packet
has arrived, and :meth:`GroundStation.service` (the handler) reads every payload waiting in
the RX FIFO and writes it to the UART in a frame of :func:`drivers.telemetry.encode_frame`
(sync, length, frame number, payload, CRC-16) at 115200 baud. Nothing is dropped silently:
payloads forwarded and payloads too long for a frame are counted.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from .hal import SerialPort
from .nrf24l01 import RadioSettings
from .radio_link import PAPER_LINK, configure_link
from .telemetry import MAX_FRAME_PAYLOAD, FrameEncoder


@dataclass
class GroundCounters:
    received: int = 0
    forwarded: int = 0
    too_long: int = 0
    pipes: dict[int, int] = field(default_factory=dict)


class GroundStation:
    """Receiver firmware: an nRF24L01+ driver in, a UART out."""

    def __init__(self, radio: Any, uart: SerialPort, link: RadioSettings | None = None) -> None:
        self.radio = radio
        self.uart = uart
        self.link = link or PAPER_LINK
        self.encoder = FrameEncoder()
        self.counters = GroundCounters()

    def boot(self) -> None:
        self.radio.init()
        configure_link(self.radio, self.link)
        self.radio.start_listening()

    def service(self) -> int:
        """The IRQ handler: forward every waiting payload; returns how many."""
        forwarded = 0
        counters = self.counters
        while True:
            received = self.radio.poll()
            if received is None:
                return forwarded
            pipe, payload = received
            counters.received += 1
            counters.pipes[pipe] = counters.pipes.get(pipe, 0) + 1
            if len(payload) > MAX_FRAME_PAYLOAD:
                counters.too_long += 1
                continue
            self.uart.write(self.encoder.encode(payload))
            counters.forwarded += 1
            forwarded += 1
