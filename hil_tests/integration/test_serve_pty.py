"""The ground link on a pseudo-terminal in real time, read by a pyserial client."""

import math
import threading
import time

import serial

from drivers.telemetry import PAYLOAD_SIZE, unpack_telemetry
from emulator.motion import PAPER_TURNTABLE
from hil.pc_link import FrameDecoder, open_pty
from hil.realtime import RealTimeLoop
from hil.serial_out import PtySink

from .test_serve_realtime import turntable_chain


def _within_turntable(sample, margin_deg=3.0):
    """The paper's table swings pitch 25 deg, roll 20 deg, yaw 20 deg about 180 deg."""
    pitch, roll, yaw = (PAPER_TURNTABLE[a] for a in ("pitch", "roll", "yaw"))
    yaw_off = (sample.yaw_deg - yaw.mean_deg + 180.0) % 360.0 - 180.0
    return (abs(sample.pitch_deg - pitch.mean_deg) <= pitch.amplitude_deg + margin_deg
            and abs(sample.roll_deg - roll.mean_deg) <= roll.amplitude_deg + margin_deg
            and abs(yaw_off) <= yaw.amplitude_deg + margin_deg)


def test_pty_carries_decodable_frames_to_a_pyserial_client():
    chain = turntable_chain(seed=3)
    with open_pty() as pty:
        loop = RealTimeLoop(chain, pty)
        client = serial.Serial(pty.slave_path, 115200, timeout=0.05)
        runner = threading.Thread(target=loop.run, args=(1.0,))
        started = time.monotonic()
        runner.start()
        received = bytearray()
        while runner.is_alive() or client.in_waiting:
            received += client.read(4096)
        runner.join()
        elapsed = time.monotonic() - started
        client.close()
    decoder = FrameDecoder()
    frames = decoder.feed(bytes(received)) + decoder.flush()
    assert len(received) == loop.bytes_out and pty.dropped_bytes == 0
    assert (decoder.corrupt, decoder.skipped_bytes, decoder.sequence.lost) == (0, 0, 0)
    assert len(frames) >= 95  # 100 frames of 10 ms; the channel at 100 m loses about 1 %
    samples = [unpack_telemetry(f.payload) for f in frames]
    assert all(len(f.payload) == PAYLOAD_SIZE for f in frames)
    assert all(_within_turntable(s) for s in samples)
    assert math.isclose(elapsed, 1.0, abs_tol=0.3)  # a second of virtual time took a second


def test_closing_the_pty_lets_a_reading_client_have_the_last_bytes():
    """Hanging up discards unread bytes, and pyserial's read raises on a hang-up, losing what
    that call had gathered: the sink waits for the client to drain the line first."""
    sink = PtySink()
    client = serial.Serial(sink.slave_path, 115200, timeout=0.05)
    received = bytearray()

    def read_to_hangup():
        while True:
            try:
                received.extend(client.read(4096))
            except serial.SerialException:
                return

    reader = threading.Thread(target=read_to_hangup)
    reader.start()
    sink.write(b"a" * 1000)
    sink.write(b"b" * 51)
    sink.close()
    reader.join(timeout=5)
    client.close()
    assert bytes(received) == b"a" * 1000 + b"b" * 51


def test_closing_a_pty_nobody_reads_does_not_wait_long():
    sink = PtySink()
    sink.write(b"x" * 500)
    started = time.monotonic()
    sink.close()
    assert time.monotonic() - started < 0.5
