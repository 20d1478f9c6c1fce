"""The telemetry payload and the UART frame (drivers/telemetry.py, docs/ground-link.md)."""

import math
import struct

import pytest
from hypothesis import given
from hypothesis import strategies as st

from drivers.telemetry import (
    ANGLE_LIMIT_DEG,
    FRAME_OVERHEAD,
    PAYLOAD_SIZE,
    FrameEncoder,
    Status,
    encode_frame,
    frame_crc,
    pack_telemetry,
    unpack_telemetry,
)
from emulator.uart import UARTFormat

angles = st.floats(-ANGLE_LIMIT_DEG, ANGLE_LIMIT_DEG, allow_nan=False)


def test_payload_layout_is_little_endian_seq_angles_status():
    payload = pack_telemetry(0x1234, 12.34, -0.05, 179.99, Status.CALIBRATED | Status.OVERRUN)
    assert PAYLOAD_SIZE == 10
    assert payload == struct.pack("<HhhhH", 0x1234, 1234, -5, 17999, 0x28)


@given(st.integers(0, 200_000), angles, angles, angles, st.integers(0, 0xFFFF))
def test_payload_round_trip_to_a_hundredth_of_a_degree(seq, pitch, roll, yaw, status):
    sample = unpack_telemetry(pack_telemetry(seq, pitch, roll, yaw, status))
    assert sample.seq == seq % 65536
    for sent, got in ((pitch, sample.pitch_deg), (roll, sample.roll_deg),
                      (yaw, sample.yaw_deg)):
        assert abs(sent - got) <= 0.005 + 1e-9
    assert int(sample.status) == status  # reserved bits survive


def test_status_bits_are_distinct_named_flags():
    names = ["ACCEL_FAULT", "GYRO_FAULT", "MAG_FAULT", "OVERRUN", "SATURATED", "CALIBRATED"]
    values = [Status[name].value for name in names]
    assert all(v & (v - 1) == 0 for v in values) and len(set(values)) == len(values)
    flags = unpack_telemetry(pack_telemetry(1, 0, 0, 0, Status.MAG_FAULT | Status.SATURATED))
    assert Status.MAG_FAULT in flags.status and Status.GYRO_FAULT not in flags.status


@pytest.mark.parametrize(("argument", "value"), [
    ("pitch_deg", 400.0), ("roll_deg", math.nan), ("yaw_deg", -math.inf), ("pitch_deg", "1"),
])
def test_angles_out_of_range_are_refused_by_name(argument, value):
    kwargs = {"pitch_deg": 0.0, "roll_deg": 0.0, "yaw_deg": 0.0, argument: value}
    with pytest.raises(ValueError, match=argument):
        pack_telemetry(0, **kwargs)


def test_wrong_payload_lengths_are_refused():
    with pytest.raises(ValueError, match="payload length"):
        unpack_telemetry(bytes(9))
    with pytest.raises(ValueError, match="status"):
        pack_telemetry(0, 0, 0, 0, 1 << 16)


def test_int16_payload_is_shorter_on_air_than_float32():
    # Datasheet section 4.4 at 250 kbps, 5-byte address, 2-byte CRC, 9-bit control field.
    def on_air_us(payload_bytes):
        return (8 * (1 + 5 + payload_bytes + 2) + 9) / 250_000 * 1e6

    assert on_air_us(PAYLOAD_SIZE) == pytest.approx(612)
    assert on_air_us(2 + 3 * 4 + 2) == pytest.approx(804)


def test_frame_layout():
    frame = encode_frame(0x0102, b"\x10\x20\x30")
    assert frame[:2] == b"\xa5\x5a"
    assert frame[2] == 3
    assert frame[3:5] == b"\x02\x01"
    assert frame[5:8] == b"\x10\x20\x30"
    assert frame[8:] == struct.pack("<H", frame_crc(frame[2:8]))
    assert len(frame) == 3 + FRAME_OVERHEAD


def test_frame_crc_is_crc16_ccitt_false():
    # The standard check value of CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF).
    assert frame_crc(b"123456789") == 0x29B1


def test_telemetry_frame_fits_the_uart_budget():
    # Timing-notes section 4: 115200 8N1 is 86.8 us per byte.
    size = len(encode_frame(0, pack_telemetry(0, 0, 0, 0)))
    byte_s = UARTFormat().byte_ps * 1e-12
    assert size == 17
    assert size * byte_s == pytest.approx(1.476e-3, abs=1e-6)
    assert size * byte_s < 10e-3 / 6


def test_encoder_numbers_frames_and_wraps():
    encoder = FrameEncoder(first_seq=65534)
    seqs = [struct.unpack_from("<H", encoder.encode(b"x"), 3)[0] for _ in range(4)]
    assert seqs == [65534, 65535, 0, 1]


def test_oversized_frame_payload_is_refused():
    with pytest.raises(ValueError, match="at most 32"):
        encode_frame(0, bytes(33))
