"""Reading DroneCAN back: CAN frames (from a bus or a log file) to messages, with ``dronecan``.

Frames are grouped into transfers by their CAN ID and 5-bit transfer ID; a complete transfer is
checked (tail bits, and for multi-frame transfers the CRC seeded with the data type signature)
and deserialised by ``dronecan`` itself. A transfer that fails those checks is counted, not
dropped silently.
"""

from __future__ import annotations

import pathlib
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from typing import Any

import can

from .can_output import load_dronecan


@dataclass(frozen=True)
class DecodedMessage:
    """One DroneCAN message: when its first frame was seen, who sent it, what it says."""

    timestamp: float
    source_node_id: int
    type_name: str
    message: Any


@dataclass
class DecodeStats:
    """What a decode saw besides good messages."""

    frames: int = 0
    bad_transfers: int = 0
    errors: list[str] = field(default_factory=list)


def decode_messages(frames: Iterable[can.Message],
                    stats: DecodeStats | None = None) -> Iterator[DecodedMessage]:
    """DroneCAN messages in ``frames`` (python-can messages with 29-bit IDs), in order."""
    dronecan = load_dronecan()
    transport = dronecan.transport
    manager = transport.TransferManager()
    stats = stats if stats is not None else DecodeStats()
    for msg in frames:
        if not msg.is_extended_id or msg.is_error_frame or msg.is_remote_frame or not msg.data:
            continue
        stats.frames += 1
        frame = transport.Frame(msg.arbitration_id, msg.data, ts_monotonic=msg.timestamp)
        complete = manager.receive_frame(frame)
        if complete is None:
            continue
        transfer = transport.Transfer()
        try:
            transfer.from_frames(complete)
        except (transport.TransferError, ValueError) as exc:
            stats.bad_transfers += 1
            stats.errors.append(str(exc))
            continue
        payload = transfer.payload
        yield DecodedMessage(transfer.ts_monotonic, transfer.source_node_id,
                             str(transport.get_dronecan_data_type(payload)), payload)


def read_can_log(path: str | pathlib.Path,
                 stats: DecodeStats | None = None) -> Iterator[DecodedMessage]:
    """DroneCAN messages in a CAN log (.asc, .blf, .log, .csv) read with python-can."""
    return decode_messages(can.LogReader(path), stats)
