"""The radio settings both ends of the telemetry link share."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from .telemetry import PAYLOAD_SIZE


@dataclass(frozen=True)
class RadioLink:
    """The radio settings both ends share (the paper: 250 kbps, 5-byte address, CRC on)."""

    channel: int = 76
    data_rate_bps: int = 250_000
    power_dbm: int = 0
    address: bytes = b"\xe7\xe7\xe7\xe7\xe7"
    crc_bytes: int = 2
    auto_ack: bool = False
    retries: int = 0
    retry_delay_us: int = 1500
    payload_size: int = PAYLOAD_SIZE

    def as_kwargs(self) -> dict[str, Any]:
        return {"channel": self.channel, "data_rate_bps": self.data_rate_bps,
                "power_dbm": self.power_dbm, "address": self.address,
                "crc_bytes": self.crc_bytes, "auto_ack": self.auto_ack,
                "retries": self.retries, "retry_delay_us": self.retry_delay_us,
                "payload_size": self.payload_size}


