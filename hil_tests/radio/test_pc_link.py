"""The PC end of the ground link: streaming decoder, loss counting, pyserial ports, the pty."""

import itertools
import os
import time

import pytest
import serial
from hypothesis import given
from hypothesis import strategies as st

from drivers.telemetry import MAX_FRAME_PAYLOAD, FrameEncoder, encode_frame, pack_telemetry
from emulator.clock import VirtualClock
from emulator.errors import ConfigError
from emulator.uart import UART
from hil.pc_link import (
    Frame,
    FrameDecoder,
    SequenceTracker,
    TelemetryMonitor,
    forward_uart,
    open_pty,
    read_port,
)

payloads = st.binary(max_size=MAX_FRAME_PAYLOAD)
frames_st = st.lists(st.tuples(st.integers(0, 65535), payloads), max_size=6)


def _chunks(data, cuts):
    points = sorted({c % (len(data) + 1) for c in cuts})
    edges = [0, *points, len(data)]
    return [data[a:b] for a, b in itertools.pairwise(edges)]


def _decode(data, cuts=()):
    decoder = FrameDecoder()
    frames = []
    for chunk in _chunks(data, cuts):
        frames += decoder.feed(chunk)
    frames += decoder.flush()
    return frames, decoder


def _is_subsequence(wanted, got):
    it = iter(got)
    return all(any(w == g for g in it) for w in wanted)


def test_one_frame():
    frames, decoder = _decode(encode_frame(7, b"hello"))
    assert frames == [Frame(7, b"hello")]
    assert (decoder.frames, decoder.corrupt, decoder.skipped_bytes) == (1, 0, 0)


@given(st.binary(max_size=400), st.lists(st.integers(0, 10_000), max_size=8))
def test_arbitrary_bytes_never_raise_and_every_byte_is_accounted_for(data, cuts):
    frames, decoder = _decode(data, cuts)
    assert decoder.frame_bytes + decoder.skipped_bytes + decoder.truncated_bytes == len(data)
    assert decoder.pending_bytes == 0
    assert all(len(f.payload) <= MAX_FRAME_PAYLOAD for f in frames)


@given(st.lists(st.tuples(st.binary(max_size=60), st.integers(0, 65535), payloads),
                min_size=1, max_size=6),
       st.binary(max_size=60), st.lists(st.integers(0, 10_000), max_size=8))
def test_every_good_frame_embedded_in_garbage_is_recovered(parts, tail, cuts):
    stream = b"".join(garbage + encode_frame(seq, payload) for garbage, seq, payload in parts)
    stream += tail
    frames, _ = _decode(stream, cuts)
    assert _is_subsequence([Frame(seq, payload) for _, seq, payload in parts], frames)


@given(frames_st, st.lists(st.integers(0, 10_000), max_size=8))
def test_chunking_does_not_change_what_is_decoded(frames, cuts):
    stream = b"".join(encode_frame(s, p) for s, p in frames)
    assert _decode(stream, cuts)[0] == _decode(stream)[0] == [Frame(s, p) for s, p in frames]


@given(st.lists(payloads, min_size=3, max_size=6), st.data())
def test_a_corrupted_frame_is_skipped_and_counted(payload_list, data):
    encoded = [encode_frame(i, p) for i, p in enumerate(payload_list)]
    victim = data.draw(st.integers(0, len(encoded) - 1))
    frame = bytearray(encoded[victim])
    bit = data.draw(st.integers(0, 8 * len(frame) - 1))
    frame[bit // 8] ^= 1 << (bit % 8)
    encoded[victim] = bytes(frame)
    frames, decoder = _decode(b"".join(encoded))
    good = [Frame(i, p) for i, p in enumerate(payload_list) if i != victim]
    assert _is_subsequence(good, frames)
    assert Frame(victim, payload_list[victim]) not in frames
    broken_sync = bit < 16
    assert broken_sync or decoder.corrupt + decoder.bad_length + decoder.unfinished >= 1


def test_a_frame_hidden_behind_a_false_long_header_is_found():
    false_header = b"\xa5\x5a\x20\x00\x00"  # claims 32 payload bytes that never come
    frames, decoder = _decode(false_header + encode_frame(3, b"abc"))
    assert frames == [Frame(3, b"abc")]
    assert decoder.skipped_bytes == len(false_header)


def test_bad_length_and_non_bytes():
    frames, decoder = _decode(b"\xa5\x5a\xff" + encode_frame(1, b""))
    assert frames == [Frame(1, b"")] and decoder.bad_length == 1
    with pytest.raises(ConfigError, match="data"):
        FrameDecoder().feed("text")


def test_sequence_losses_across_the_wrap():
    tracker = SequenceTracker()
    lost = [tracker.update(s) for s in (65533, 65534, 65535, 0, 1, 4, 4, 65000, 65001)]
    assert lost == [0, 0, 0, 0, 0, 2, 0, 0, 0]
    assert (tracker.lost, tracker.duplicates, tracker.restarts) == (2, 1, 1)
    wrap = SequenceTracker()
    wrap.update(65535)
    assert wrap.update(2) == 2
    assert wrap.loss_ratio == pytest.approx(2 / 4)


def test_decoder_counts_frames_lost_on_the_line():
    encoder = FrameEncoder(first_seq=65530)
    encoded = [encoder.encode(bytes([i])) for i in range(12)]
    kept = [f for i, f in enumerate(encoded) if i not in (3, 6, 7)]  # 65533, 0, 1 never arrive
    frames, decoder = _decode(b"".join(kept))
    assert len(frames) == 9
    assert decoder.sequence.lost == 3 and decoder.sequence.restarts == 0


def test_monitor_counts_air_and_line_losses_separately():
    encoder = FrameEncoder()
    stream = b"".join(encoder.encode(pack_telemetry(seq, 1.0, 2.0, 3.0))
                      for seq in (65534, 65535, 2, 3))  # 0 and 1 lost on the air
    stream += encoder.encode(b"not telemetry")
    monitor = TelemetryMonitor()
    samples = monitor.feed(stream) + monitor.flush()
    assert [s.seq for s in samples] == [65534, 65535, 2, 3]
    assert monitor.air.lost == 2 and monitor.decoder.sequence.lost == 0
    assert monitor.bad_payloads == 1


def test_loop_port_round_trip():
    port = serial.serial_for_url("loop://", timeout=0.05)
    encoder = FrameEncoder()
    sent = [pack_telemetry(i, i / 10, -i / 10, 90.0) for i in range(50)]
    port.write(b"\x00\xa5garbage" + b"".join(encoder.encode(p) for p in sent))
    decoder = FrameDecoder()
    frames = list(read_port(port, decoder))
    port.close()
    assert [f.payload for f in frames] == sent
    assert decoder.sequence.lost == 0 and decoder.skipped_bytes == 9


def test_pty_round_trip_with_pyserial():
    with open_pty() as pty:
        client = serial.Serial(pty.slave_path, 115200, timeout=0.2)
        try:
            encoder = FrameEncoder()
            sent = [pack_telemetry(i, 0.5, 0.25, -179.0) for i in range(100)]
            # Bytes a cooked terminal would rewrite (CR, LF, ^C, ^D, XON/XOFF) pass unchanged.
            sent.append(bytes([0x0D, 0x0A, 0x03, 0x04, 0x11, 0x13, 0x7F, 0xFF, 0x00, 0x0D]))
            assert pty.write(b"".join(encoder.encode(p) for p in sent)) > 0
            frames = list(read_port(client))
            assert [f.payload for f in frames] == sent
            client.write(b"from the pc\r\n")
            client.flush()
            deadline = time.monotonic() + 2.0
            back = b""
            while len(back) < 13 and time.monotonic() < deadline:
                back += pty.read()
            assert back == b"from the pc\r\n"
        finally:
            client.close()
    with pytest.raises(OSError):
        os.fstat(pty.master_fd)


def test_pty_drops_and_counts_what_nobody_reads():
    with open_pty() as pty:
        data = bytes(1 << 20)
        accepted = pty.write(data)
        assert 0 < accepted < len(data)
        assert pty.dropped_bytes == len(data) - accepted


def test_emulated_uart_stream_reaches_a_serial_program_through_the_pty():
    clock = VirtualClock()
    ground, pc = UART(clock, "ground"), UART(clock, "pc")
    ground.connect(pc)
    with open_pty() as pty:
        forward_uart(pc, pty)
        client = serial.Serial(pty.slave_path, 115200, timeout=0.2)
        try:
            encoder = FrameEncoder()
            for i in range(20):
                ground.write(encoder.encode(pack_telemetry(i, 0.0, 0.0, float(i))))
                clock.advance(10_000_000)
            monitor = TelemetryMonitor()
            decoded = []
            for frame in read_port(client, monitor.decoder):
                decoded += monitor.decode([frame])
            assert [s.yaw_deg for s in decoded] == [float(i) for i in range(20)]
            assert pc.bytes_received == 20 * 17
        finally:
            client.close()


def _reference_decode(stream: bytes) -> tuple[list[Frame], dict]:
    """The module docstring's rules applied to a whole stream at once, one position at a time:
    a sync, a length within 32, the whole frame, a good CRC; else one byte on."""
    import binascii
    import struct
    frames, counts, pos = [], dict(corrupt=0, bad_length=0, unfinished=0, skipped=0), 0
    while pos < len(stream):
        if stream[pos:pos + 2] != b"\xa5\x5a" or len(stream) - pos < 5:
            counts["skipped"] += 1
            pos += 1
            continue
        length = stream[pos + 2]
        end = pos + 7 + length
        if length > MAX_FRAME_PAYLOAD:
            counts["bad_length"] += 1
        elif end > len(stream):
            counts["unfinished"] += 1
        elif binascii.crc_hqx(stream[pos + 2:end - 2], 0xFFFF) != struct.unpack_from(
                "<H", stream, end - 2)[0]:
            counts["corrupt"] += 1
        else:
            frames.append(Frame(struct.unpack_from("<H", stream, pos + 3)[0],
                                stream[pos + 5:end - 2]))
            pos = end
            continue
        counts["skipped"] += 1
        pos += 1
    return frames, counts


@given(st.lists(st.one_of(st.binary(max_size=12),
                          st.tuples(st.integers(0, 65535), payloads).map(
                              lambda f: encode_frame(*f)),
                          st.sampled_from([b"\xa5", b"\xa5\x5a", b"\xa5\x5a\x40"])),
                max_size=8),
       st.lists(st.integers(0, 10_000), max_size=8))
def test_the_streaming_decoder_counts_as_the_whole_stream_rules_say(parts, cuts):
    stream = b"".join(parts)
    frames, decoder = _decode(stream, cuts)
    wanted, counts = _reference_decode(stream)
    assert frames == wanted
    assert (decoder.corrupt, decoder.bad_length, decoder.unfinished) == (
        counts["corrupt"], counts["bad_length"], counts["unfinished"])
    assert decoder.skipped_bytes + decoder.truncated_bytes == counts["skipped"]
    assert decoder.frames == len(wanted)
    assert decoder.frame_bytes == sum(7 + len(f.payload) for f in wanted)
