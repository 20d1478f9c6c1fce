"""``uavhil serve`` as a user runs it: the pty line first, the real byte rate, clean stops."""

import itertools
import math
import os
import re
import select
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import serial

from drivers.telemetry import FRAME_OVERHEAD, PAYLOAD_SIZE, unpack_telemetry
from hil import cli
from hil.can_decode import DecodeStats, read_can_log
from hil.pc_link import FrameDecoder, open_pty

ROOT = Path(__file__).resolve().parents[2]
FRAME_BYTES = FRAME_OVERHEAD + PAYLOAD_SIZE  # 7 bytes of framing around the 10-byte payload
FRAME_RATE_HZ = 100.0
STREAM_BPS = FRAME_RATE_HZ * FRAME_BYTES  # 1700 B/s when no packet is lost on the air
PTY_LINE = re.compile(r"^pty: (/dev/\S+)$")


def child_env():
    """This process's environment with the worktree first on the import path."""
    paths = (str(ROOT), os.environ.get("PYTHONPATH", ""))
    return {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in paths if p)}


def start_serve(*argv):
    return subprocess.Popen([sys.executable, "-m", "hil.cli", "serve", *argv], cwd=ROOT,
                            env=child_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)


def first_line(proc, timeout_s=30.0):
    ready, _, _ = select.select([proc.stdout], [], [], timeout_s)
    assert ready, "serve printed nothing"
    return proc.stdout.readline().rstrip("\n")


def read_until_closed(path, proc, limit_s):
    """(arrival time, bytes) as a pyserial client sees them, until serve closes the pty."""
    arrivals = []
    deadline = time.monotonic() + limit_s
    with serial.Serial(path, 115200, timeout=0.05) as port:
        while time.monotonic() < deadline:
            try:
                data = port.read(4096)
            except serial.SerialException:  # the master side closed: serve has ended
                break
            if data:
                arrivals.append((time.monotonic(), data))
            elif proc.poll() is not None:
                break
    return arrivals


def test_serve_pty_streams_at_the_real_byte_rate_and_exits_cleanly():
    proc = start_serve("--pty", "--duration", "4")
    try:
        line = first_line(proc)
        match = PTY_LINE.match(line)
        assert match, f"first line is {line!r}"
        line_at = time.monotonic()
        arrivals = read_until_closed(match.group(1), proc, limit_s=15.0)
        out, err = proc.communicate(timeout=10)
    finally:
        proc.kill()
    ended_at = time.monotonic()
    assert proc.returncode == 0, err
    assert ended_at - line_at < 4.0 + 3.0  # ends within a few seconds of the duration
    summary = out.strip().splitlines()[-1]
    assert summary.startswith("serve: 4.00 s in real time, 400 frames, ")
    assert "Traceback" not in err

    stream = b"".join(data for _, data in arrivals)
    decoder = FrameDecoder()
    frames = decoder.feed(stream) + decoder.flush()
    assert (decoder.corrupt, decoder.skipped_bytes) == (0, 0)
    samples = [unpack_telemetry(f.payload) for f in frames]
    assert len(samples) > 300
    # nothing sent is lost at the end: the client has every frame from its first one on
    forwarded = int(re.search(r" \((\d+) telemetry frames, ", summary).group(1))
    assert len(frames) == forwarded - frames[0].seq

    # Virtual time follows the wall clock: the telemetry numbers received span as many 10 ms
    # frames as the wall time between their arrivals (a tenth of a second allows for the
    # release granularity and the host's scheduling at both ends of a ~4 s window).
    wall_span = arrivals[-1][0] - arrivals[0][0]
    virtual_span = ((samples[-1].seq - samples[0].seq) % 65536) / FRAME_RATE_HZ
    assert wall_span == pytest.approx(virtual_span, abs=0.1)
    # The byte rate is the stream's: 1700 B/s less the packets lost on the air (0.7 % at
    # 100 m on the calibrated channel). The bounds allow up to about 4 % lost and a frame of
    # granularity at each end; an unpaced run would be 20 times faster, a pacing error shows
    # in the span check above.
    rate = len(stream) / wall_span
    assert 0.95 * STREAM_BPS < rate < 1.02 * STREAM_BPS, rate
    # and it is steady: every whole second after the first arrival carries a second's worth
    t0 = arrivals[0][0]
    per_second = [0] * int(wall_span)
    for t, data in arrivals:
        second = int(t - t0)
        if second < len(per_second):
            per_second[second] += len(data)
    assert per_second and all(0.8 * STREAM_BPS < b < 1.2 * STREAM_BPS for b in per_second), \
        per_second


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_serve_stops_cleanly_on_a_signal(signum):
    proc = start_serve("--pty", "--report-s", "0")
    try:
        assert PTY_LINE.match(first_line(proc))
        time.sleep(1.0)
        proc.send_signal(signum)
        out, err = proc.communicate(timeout=10)
    finally:
        proc.kill()
    assert proc.returncode == 0, err
    summary = out.strip().splitlines()[-1]
    name = signal.Signals(signum).name
    assert re.match(rf"^serve: stopped by {name} after \d+\.\d\d s, \d+ frames, ", summary)
    frames = int(re.search(r", (\d+) frames, ", summary).group(1))
    assert 50 <= frames <= 1000
    assert "Traceback" not in err


def test_a_host_too_slow_is_reported_on_stderr_and_in_the_summary(capsys):
    """20 ms of extra wall time per 10 ms frame: the host runs at under half real time."""
    status = cli.main(["serve", "--pty", "--duration", "0.6", "--extra-wall-ms", "20",
                       "--report-s", "0"])
    out, err = capsys.readouterr()
    assert status == 0
    lines = out.splitlines()
    assert PTY_LINE.match(lines[0])
    warning = re.search(r"serve: behind real time: (\d+) of (\d+) frames late \(> 5\.00 ms\)"
                        r".*; the host runs the chain at 0\.(\d+)x real time: too slow", err)
    assert warning, err
    assert int(warning.group(1)) == int(warning.group(2)) > 0
    summary = lines[-1]
    late = int(re.search(r", (\d+) late \(> 5\.00 ms\)", summary).group(1))
    assert late == 60
    assert "too slow to keep up" in summary


def test_a_fast_host_prints_status_lines_and_its_speed(capsys):
    """Status lines at their interval; the host is faster than real time. (Whether a frame
    is late here depends on the host's other load, which the loop reports but a test cannot
    control; the fake-clock tests pin that down.)"""
    status = cli.main(["serve", "--pty", "--duration", "1.2", "--report-s", "0.5"])
    out, err = capsys.readouterr()
    assert status == 0
    assert len(re.findall(r"^serve: \d+\.\d s: \d+ frames, \d+ bytes, 0 dropped, lag ",
                          err, re.M)) in (2, 3)
    assert "too slow" not in err
    for warning in re.findall(r"^serve: behind real time: .*$", err, re.M):
        assert warning.endswith("fast enough: the delays are other load on the host")
    assert re.search(r"; host \d+x real time$", out.splitlines()[-1])


def test_serial_writes_the_stream_to_a_port_in_8n1(capsys, tmp_path):
    """A pty pair stands for a null-modem cable: serve writes one end as a serial port."""
    with open_pty() as cable:
        status = cli.main(["serve", "--serial", cable.slave_path, "--duration", "0.5"])
        out, _ = capsys.readouterr()
        received = bytearray()
        while data := cable.read():
            received += data
    assert status == 0
    assert out.splitlines()[0] == f"serial: {cable.slave_path} 115200 8N1"
    decoder = FrameDecoder()
    frames = decoder.feed(bytes(received)) + decoder.flush()
    assert decoder.corrupt == 0 and 45 <= len(frames) <= 50


def test_can_log_gets_one_attitude_per_frame_in_real_time(capsys, tmp_path):
    log = tmp_path / "attitude.asc"
    status = cli.main(["serve", "--pty", "--duration", "0.3", "--can-log", str(log),
                       "--motion", "static"])
    capsys.readouterr()
    assert status == 0
    stats = DecodeStats()
    solutions = [m for m in read_can_log(log, stats)
                 if m.type_name == "uavcan.equipment.ahrs.Solution"]
    assert stats.bad_transfers == 0
    assert len(solutions) == 30
    for m in solutions:
        x, y, z, w = m.message.orientation_xyzw
        assert abs(x * x + y * y + z * z + w * w - 1.0) < 2e-3  # float16 fields
        # held level, so only a turn about Down, but the chain runs uncalibrated: an ADXL345
        # zero-g offset of up to 150 mg on X and Y (adxl345.md 4.4) tilts it by up to 8.5 deg
        tilt_limit = math.sin(math.atan(0.150) / 2)
        assert abs(x) < tilt_limit and abs(y) < tilt_limit
    steps = [b.timestamp - a.timestamp for a, b in itertools.pairwise(solutions)]
    assert all(0.009 < s < 0.011 for s in steps)


@pytest.mark.parametrize(("argv", "option"), [
    (["--pty", "--duration", "-1"], "--duration"),
    (["--pty", "--seed", "-3"], "--seed"),
    (["--pty", "--profile", "nosuch"], "--profile"),
    (["--pty", "--distance", "0"], "--distance"),
    (["--pty", "--motion", "loop"], "--motion"),
    (["--pty", "--late-ms", "0"], "--late-ms"),
    (["--pty", "--report-s", "-1"], "--report-s"),
    (["--pty", "--extra-wall-ms", "-5"], "--extra-wall-ms"),
    (["--serial", "/nonexistent/ttyUSB9"], "--serial"),
    (["--pty", "--can", "nosuch:x"], "--can"),
])
def test_bad_options_end_in_one_line_naming_the_option(capsys, argv, option):
    assert cli.main(["serve", *argv]) == 2
    out, err = capsys.readouterr()
    assert out == ""
    assert err.startswith(f"uavhil serve: {option}=") and err.count("\n") == 1


def test_serve_needs_a_pty_or_a_serial_port(capsys):
    with pytest.raises(SystemExit) as exit_info:
        cli.main(["serve", "--duration", "1"])
    assert exit_info.value.code == 2
    assert "one of the arguments --pty --serial is required" in capsys.readouterr().err
