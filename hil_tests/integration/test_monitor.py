"""``uavhil monitor``: decoding a live stream, counting losses and corrupt frames, the display."""

import io
import itertools
import threading
import time

import pytest
import serial
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from drivers.telemetry import FrameEncoder, Status, Telemetry, pack_telemetry
from hil import cli
from hil.commands.monitor import (
    LivePlot,
    TerminalDisplay,
    air_losses,
    flag_names,
    monitor_stream,
    open_live_plot,
    status_line,
)
from hil.pc_link import TelemetryMonitor, open_pty


def build_stream(count=120, lost_on_air=(10, 11, 57), lost_on_serial=(30,), corrupt=(44, 90),
                 garbage_before=(5, 70)):
    """A ground-station stream with known damage.

    Telemetry numbers in ``lost_on_air`` never reach the ground station (no frame at all);
    frames carrying ``lost_on_serial`` are encoded (so they take a frame number) but never sent;
    those carrying ``corrupt`` have a payload byte flipped after the CRC was computed; five
    bytes that start like a frame header with an impossible length (255) precede
    ``garbage_before``.
    """
    encoder = FrameEncoder()
    out = bytearray()
    for seq in range(count):
        if seq in lost_on_air:
            continue
        frame = bytearray(encoder.encode(pack_telemetry(seq, 1.5, -2.25, 179.0 + seq / 10,
                                                        Status.CALIBRATED)))
        if seq in lost_on_serial:
            continue
        if seq in corrupt:
            frame[7] ^= 0x40
        if seq in garbage_before:
            out += b"\xa5\x5a\xff\x00\xa5"
        out += frame
    return bytes(out)


class StepClock:
    """A clock that moves 10 ms per reading, so a duration is a number of reads."""

    def __init__(self):
        self.t = 0.0

    def __call__(self):
        self.t += 0.01
        return self.t


def test_loop_stream_is_decoded_with_losses_and_corrupt_frames_counted():
    port = serial.serial_for_url("loop://", timeout=0.01)
    port.write(build_stream())
    out = io.StringIO()
    result = monitor_stream(port, TerminalDisplay(out, every_s=0.2), duration_s=1.0,
                            clock=StepClock())
    telemetry = result.telemetry
    decoder = telemetry.decoder
    assert decoder.frames == 120 - 3 - 1 - 2
    assert (decoder.corrupt, decoder.bad_length) == (2, 2)
    assert decoder.skipped_bytes == 2 * 5 + 2 * 17  # the garbage and the corrupt frames
    # the serial line lost the one frame never sent and the two the CRC threw away
    assert decoder.sequence.lost == 1 + 2
    # the frames lost on serial or corrupt are gaps in the telemetry numbers too; the monitor
    # takes them out to count what the air lost
    assert telemetry.air.lost == 3 + 1 + 2
    assert air_losses(telemetry) == (3, pytest.approx(3 / 117))
    assert result.last == Telemetry(119, 1.5, -2.25, 179.0 + 11.9, Status.CALIBRATED)
    assert result.ended is None
    lines = out.getvalue().splitlines()
    assert lines[-1].startswith("seq   119  pitch   +1.50  roll   -2.25  yaw +190.90  CALIBRATED")
    # corrupt: two CRC failures and two headers of impossible length
    assert "frames 114  lost on air 3 (2.56 %)  lost on serial 3  corrupt 4" in lines[-1]
    assert 2 <= len(lines) <= 7  # one line per 0.2 s of a 1 s run, and the last one


def test_a_stream_cut_into_any_pieces_counts_the_same():
    stream = build_stream()
    whole = TelemetryMonitor()
    whole.feed(stream)
    pieces = TelemetryMonitor()
    for i in range(0, len(stream), 7):
        pieces.feed(stream[i:i + 7])
    assert status_line(pieces, None) == status_line(whole, None)


def test_status_flags_are_named():
    assert flag_names(Status(0)) == "-"
    assert flag_names(Status.CALIBRATED | Status.OVERRUN) == "OVERRUN|CALIBRATED"


def test_terminal_display_rewrites_one_line_in_place_on_a_tty():
    class Tty(io.StringIO):
        def isatty(self):
            return True

    out = Tty()
    display = TerminalDisplay(out)
    telemetry = TelemetryMonitor()
    sample = Telemetry(7, 1.0, 2.0, 3.0, Status(0))
    for k in range(30):
        display.update(telemetry, sample, k * 0.01)
    display.close()
    text = out.getvalue()
    assert text.count("\r") == 3  # 0.3 s at one refresh per 0.1 s
    assert text.count("\n") == 1 and text.endswith("\n")


def test_monitor_ends_when_the_port_goes_away():
    pty = open_pty()
    port = serial.Serial(pty.slave_path, 115200, timeout=0.05)
    stream = build_stream(count=40, lost_on_air=(), lost_on_serial=(), corrupt=(),
                          garbage_before=())
    threading.Timer(0.2, lambda: (pty.write(stream), time.sleep(0.2), pty.close())).start()
    result = monitor_stream(port, TerminalDisplay(io.StringIO()), duration_s=10.0)
    port.close()
    assert result.ended.startswith("port closed")
    assert result.telemetry.decoder.frames == 40
    assert result.elapsed_s < 5.0


def test_monitor_command_on_a_pty_prints_the_summary(capsys):
    cli.build_parser()  # every command module imported, so the port opens at once
    with open_pty() as pty:
        stream = build_stream()
        # after the monitor has opened the port (opening discards what was waiting)
        timer = threading.Timer(0.4, pty.write, args=(stream,))
        timer.start()
        status = cli.main(["monitor", pty.slave_path, "--duration", "1", "--every", "0.2"])
        timer.join()
    out, _ = capsys.readouterr()
    assert status == 0
    assert out.splitlines()[-1] == (
        "monitor: 1.0 s: 114 frames, 3 lost on air (2.56 %), 3 lost on serial, 4 corrupt, "
        "0 not telemetry, 44 bytes skipped")


def test_plot_without_a_display_falls_back_with_one_line(capsys, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr("sys.platform", "linux")
    plot, reason = open_live_plot(10.0)
    assert plot is None and "no display" in reason
    status = cli.main(["monitor", "loop://", "--duration", "0.2", "--plot"])
    out, err = capsys.readouterr()
    assert status == 0
    assert err == ("monitor: no live plot: no display (DISPLAY and WAYLAND_DISPLAY are not "
                   "set); showing the terminal display only\n")
    assert out.splitlines()[-1].startswith("monitor: 0.2 s: 0 frames")


def test_plot_on_a_non_interactive_backend_says_so(monkeypatch):
    monkeypatch.setenv("DISPLAY", ":99")
    monkeypatch.setattr("matplotlib.pyplot.get_backend", lambda: "agg")
    plot, reason = open_live_plot(10.0)
    assert plot is None and reason == "matplotlib's backend agg cannot open a window"


def test_live_plot_keeps_a_window_of_history_with_yaw_unwrapped():
    figure = Figure()
    FigureCanvasAgg(figure)
    plot = LivePlot(figure, window_s=2.0)
    for k in range(400):  # 4 s at 100 Hz, yaw turning through 180 deg at 10 deg/s
        yaw = (170.0 + 0.1 * k + 180.0) % 360.0 - 180.0
        plot.add(k / 100, Telemetry(k, 5.0, -5.0, yaw, Status(0)))
    plot.refresh()
    t, yaw = plot.lines["yaw"].get_data()
    assert t[0] >= 3.99 - 2.0 and t[-1] == pytest.approx(3.99)
    steps = [b - a for a, b in itertools.pairwise(yaw)]
    assert all(s == pytest.approx(0.1) for s in steps)  # no 360 deg jump at +-180
    assert yaw[-1] == pytest.approx(170.0 + 39.9)
    assert list(plot.lines["pitch"].get_data()[1]) == [5.0] * len(t)
    assert plot.axes.get_xlim() == pytest.approx((1.99, 3.99))


@pytest.mark.parametrize(("argv", "option"), [
    (["/nonexistent/ttyUSB9"], "PORT"),
    (["loop://", "--duration", "0"], "--duration"),
    (["loop://", "--baud", "10"], "--baud"),
    (["loop://", "--every", "0"], "--every"),
    (["loop://", "--window", "-1"], "--window"),
])
def test_bad_monitor_options_end_in_one_line(capsys, argv, option):
    assert cli.main(["monitor", *argv]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"uavhil monitor: {option}=") and err.count("\n") == 1
