"""Frame formats shared by the UAV firmware, the ground station and the PC.

Telemetry payload (UAV -> ground station, one nRF24L01+ packet per 10 ms frame), 10 bytes,
little-endian as the Cortex-M3 stores ``struct { uint16_t seq; int16_t pitch, roll, yaw;
uint16_t status; }`` (naturally aligned, no padding):

    offset 0  seq     u16  frame counter, wraps 65535 -> 0
           2  pitch   i16  centi-degrees
           4  roll    i16  centi-degrees
           6  yaw     i16  centi-degrees
           8  status  u16  :class:`Status` bits

Angles as int16 centi-degrees rather than float32: 0.01 deg steps are thirty times finer than
the attitude's own noise (about 0.3 deg), +-327.67 deg covers every Euler angle, and the packet
is 10 instead of 16 bytes: 612 instead of 804 us on air at 250 kbps (5-byte address, 2-byte CRC,
9-bit control field), 192 us less per try inside the 10 ms frame, and fewer bits to lose.

UART frame (ground station -> PC, 115200 baud 8N1; docs/ground-link.md has the byte diagram):

    0xA5 0x5A | LEN u8 | SEQ u16 | PAYLOAD (LEN bytes) | CRC u16

LEN counts payload bytes (0..32, an nRF24L01+ payload at most); SEQ numbers the frames the
ground station sends, so the PC tells losses on the serial line from losses on the air (the
payload's own ``seq``); CRC is CRC-16-CCITT (polynomial 0x1021, initial 0xFFFF, no reflection,
no final XOR) over LEN, SEQ and PAYLOAD. Multi-byte fields little-endian.
"""

from __future__ import annotations

import binascii
import struct
from enum import IntFlag
from typing import NamedTuple


class Status(IntFlag):
    """Status bits of a telemetry payload; bits 8-15 are reserved and sent as 0."""

    ACCEL_FAULT = 1 << 0   # the accelerometer did not answer or failed its ID check
    GYRO_FAULT = 1 << 1    # the gyroscope did not answer or failed its ID check
    MAG_FAULT = 1 << 2     # the magnetometer did not answer or failed its ID check
    OVERRUN = 1 << 3       # the previous frame overran its 10 ms slot
    SATURATED = 1 << 4     # a sensor axis read at its full-scale limit in this frame
    CALIBRATED = 1 << 5    # calibration constants are applied to the sensor readings
    STALE = 1 << 6         # a sensor's output did not change for several frames (stuck, dropout)
    BUS_RECOVERED = 1 << 7  # the IIC bus failed in this frame and was recovered


PAYLOAD = struct.Struct("<HhhhH")
PAYLOAD_SIZE = PAYLOAD.size
CENTI = 100.0
ANGLE_LIMIT_DEG = 32767 / CENTI
SEQ_MODULUS = 1 << 16
_NUMBER = (int, float)


class Telemetry(NamedTuple):
    """One decoded telemetry payload; angles in degrees (immutable: a named tuple, one is made
    per packet)."""

    seq: int
    pitch_deg: float
    roll_deg: float
    yaw_deg: float
    status: Status


def _centi(name: str, angle_deg: float) -> int:
    # NaN fails both comparisons and the infinities the range, so the range check is also the
    # finiteness check
    if not (isinstance(angle_deg, _NUMBER) and -ANGLE_LIMIT_DEG <= angle_deg <= ANGLE_LIMIT_DEG):
        raise ValueError(f"{name}={angle_deg!r} is not allowed: a finite angle from "
                         f"-{ANGLE_LIMIT_DEG} to {ANGLE_LIMIT_DEG} degrees")
    return round(angle_deg * CENTI)


def pack_telemetry(seq: int, pitch_deg: float, roll_deg: float, yaw_deg: float,
                   status: Status | int = 0) -> bytes:
    """The 10-byte payload; ``seq`` is taken modulo 65536, angles rounded to 0.01 deg."""
    if not 0 <= int(status) < SEQ_MODULUS:
        raise ValueError(f"status={status!r} is not allowed: 16 status bits")
    return PAYLOAD.pack(seq % SEQ_MODULUS, _centi("pitch_deg", pitch_deg),
                        _centi("roll_deg", roll_deg), _centi("yaw_deg", yaw_deg), int(status))


def unpack_telemetry(payload: bytes) -> Telemetry:
    """Decode a payload; raises ValueError unless it is exactly :data:`PAYLOAD_SIZE` bytes."""
    if len(payload) != PAYLOAD_SIZE:
        raise ValueError(f"payload length={len(payload)} is not allowed: {PAYLOAD_SIZE} bytes")
    seq, pitch, roll, yaw, status = PAYLOAD.unpack(payload)
    flags = _STATUS_OF.get(status)
    if flags is None:
        flags = _STATUS_OF[status] = Status(status)
    return _new_tuple(Telemetry, (seq, pitch / CENTI, roll / CENTI, yaw / CENTI, flags))


# a named tuple built from its fields' tuple in C (its own constructor is a Python function)
_new_tuple = tuple.__new__


# Status(value) for each status word seen: the enum returns the same (cached) member for a
# value every time, this only skips its slow constructor; at most 65536 entries
_STATUS_OF: dict[int, Status] = {}


# -- UART frame ------------------------------------------------------------------------------------
FRAME_SYNC = b"\xa5\x5a"
FRAME_HEADER = struct.Struct("<2sBH")   # sync, LEN, SEQ
FRAME_CRC = struct.Struct("<H")
FRAME_OVERHEAD = FRAME_HEADER.size + FRAME_CRC.size
MAX_FRAME_PAYLOAD = 32
CRC16_INIT = 0xFFFF


def frame_crc(data: bytes | bytearray) -> int:
    """CRC-16-CCITT (0x1021, init 0xFFFF, MSB first, no final XOR); 0x29B1 for b"123456789"."""
    return binascii.crc_hqx(data, CRC16_INIT)


def encode_frame(seq: int, payload: bytes) -> bytes:
    """One UART frame carrying ``payload`` (at most 32 bytes) as frame number ``seq``."""
    if len(payload) > MAX_FRAME_PAYLOAD:
        raise ValueError(f"payload length={len(payload)} is not allowed: at most "
                         f"{MAX_FRAME_PAYLOAD} bytes")
    head = FRAME_HEADER.pack(FRAME_SYNC, len(payload), seq % SEQ_MODULUS) + payload
    return head + FRAME_CRC.pack(frame_crc(head[2:]))


class FrameEncoder:
    """The ground station's side: numbers its frames 0, 1, ... 65535, 0, ..."""

    __slots__ = ("seq",)

    def __init__(self, first_seq: int = 0) -> None:
        self.seq = first_seq % SEQ_MODULUS

    def encode(self, payload: bytes) -> bytes:
        frame = encode_frame(self.seq, payload)
        self.seq = (self.seq + 1) % SEQ_MODULUS
        return frame
