"""Independent checks for the CAN tests: reassembly with dronecan, and attitude arithmetic.

Decoding here uses the ``dronecan`` package directly (its Frame, TransferManager and
Transfer.from_frames, which checks tail bits and the transfer CRC before deserialising), not the
bench's own decoder, so the tests do not check the bench with itself.
"""

from __future__ import annotations

import math
from collections.abc import Iterable

import can
import dronecan

FLOAT16_HALF_ULP_BELOW_1 = 2.0 ** -12  # rounding error of a float16 in [0.5, 1)


def decode(frames: Iterable[can.Message]) -> list[tuple[float, int, str, object]]:
    """(timestamp, source node, type name, message) of each complete transfer, in order."""
    transport = dronecan.transport
    manager = transport.TransferManager()
    out = []
    for msg in frames:
        assert msg.is_extended_id, "DroneCAN uses 29-bit identifiers"
        assert 1 <= len(msg.data) <= 8
        frames_of_transfer = manager.receive_frame(
            transport.Frame(msg.arbitration_id, msg.data, ts_monotonic=msg.timestamp))
        if frames_of_transfer is None:
            continue
        transfer = transport.Transfer()
        transfer.from_frames(frames_of_transfer)  # raises on a bad tail, toggle or CRC
        payload = transfer.payload
        out.append((transfer.ts_monotonic, transfer.source_node_id,
                    str(transport.get_dronecan_data_type(payload)), payload))
    assert not manager.active_transfers, "a transfer was left incomplete"
    return out


def of_type(decoded, type_name: str) -> list:
    return [d for d in decoded if d[2] == type_name]


def drain(bus: can.BusABC) -> list[can.Message]:
    frames = []
    while (msg := bus.recv(timeout=0)) is not None:
        frames.append(msg)
    return frames


def matrix_from_quaternion(q) -> list[list[float]]:
    """The rotation matrix of (w, x, y, z), written out independently of the bench's code."""
    w, x, y, z = q
    return [[w * w + x * x - y * y - z * z, 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), w * w - x * x + y * y - z * z, 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), w * w - x * x - y * y + z * z]]


def column(m, j: int) -> tuple[float, float, float]:
    return (m[0][j], m[1][j], m[2][j])


def enu_to_ned(v) -> tuple[float, float, float]:
    return (v[1], v[0], -v[2])


def aerospace_euler_deg(q) -> tuple[float, float, float]:
    """(roll, pitch, heading) of a quaternion rotating FRD into NED, Z-Y-X sequence."""
    w, x, y, z = q
    roll = math.atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2 * (w * y - z * x))))
    heading = math.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return math.degrees(roll), math.degrees(pitch), math.degrees(heading)


def angle_difference_deg(a: float, b: float) -> float:
    return (a - b + 180.0) % 360.0 - 180.0


def wxyz(solution) -> tuple[float, float, float, float]:
    x, y, z, w = (float(c) for c in solution.orientation_xyzw)
    return (w, x, y, z)
