"""The radio settings both ends of the telemetry link share.

They are the nRF24L01+ driver's own :class:`~drivers.nrf24l01.RadioSettings`; the paper's link
is 250 kbps, a 5-byte address, CRC on, and no retransmission (its loss figures are per packet),
carrying the 10-byte telemetry payload.
"""

from __future__ import annotations

from dataclasses import asdict
from typing import Any

from .nrf24l01 import RadioSettings
from .telemetry import PAYLOAD_SIZE

PAPER_LINK = RadioSettings(data_rate_bps=250_000, auto_ack=False, retries=0,
                           payload_size=PAYLOAD_SIZE)


def configure_link(radio: Any, link: RadioSettings) -> None:
    """Configure ``radio`` (an :class:`~drivers.nrf24l01.NRF24L01Driver`) for ``link``."""
    radio.configure(**asdict(link))
