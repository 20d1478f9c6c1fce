"""``uavhil monitor PORT``: decode a ground-link stream and show the attitude live.

PORT is anything pyserial's ``serial_for_url`` opens: a device (``/dev/ttyUSB0``, ``COM3``), the
path ``uavhil serve --pty`` printed, or a URL (``loop://``, ``socket://host:port``,
``rfc2217://host:port``). The stream is decoded by :class:`hil.pc_link.TelemetryMonitor`: frames
whose CRC fails are skipped and counted, losses are counted from sequence numbers: on the
serial line from the ground station's frame numbers, on the air from the UAV's telemetry
numbers (less the packets whose frame was lost on the serial line).

On a terminal one line is rewritten in place; otherwise a line is printed every ``--every``
seconds. ``--plot`` adds a live matplotlib window when one can be opened, and says why not
otherwise. ``--duration``, Ctrl-C or SIGTERM end it with a summary line.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, TextIO

import serial

from drivers.telemetry import Status, Telemetry
from emulator.errors import ConfigError
from hil.pc_link import SerialPort, TelemetryMonitor
from hil.realtime import StopRequest

READ_TIMEOUT_S = 0.05  # a read returns after this when nothing arrives, so stopping is prompt
TERMINAL_REFRESH_S = 0.1
PLOT_REFRESH_S = 0.1
ANGLES = ("pitch", "roll", "yaw")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("port", metavar="PORT",
                        help="serial device, pty path or pyserial URL (loop://, "
                             "socket://HOST:PORT, rfc2217://HOST:PORT)")
    parser.add_argument("--baud", type=int, default=115_200, help="baud rate (default 115200)")
    parser.add_argument("--duration", type=float, default=None, metavar="SECONDS",
                        help="stop after this long (default: until Ctrl-C or SIGTERM)")
    parser.add_argument("--plot", action="store_true",
                        help="also plot the angles live in a matplotlib window")
    parser.add_argument("--window", type=float, default=10.0, metavar="SECONDS",
                        help="seconds of history in the plot (default 10)")
    parser.add_argument("--every", type=float, default=1.0, metavar="SECONDS",
                        help="when the output is not a terminal, one line every SECONDS "
                             "(default 1)")


# -- what is shown ---------------------------------------------------------------------------------
def flag_names(status: Status) -> str:
    names = [flag.name for flag in Status if flag in status]
    return "|".join(names) if names else "-"


def corrupt_frames(telemetry: TelemetryMonitor) -> int:
    """Frames skipped as broken: CRC failures and impossible lengths."""
    return telemetry.decoder.corrupt + telemetry.decoder.bad_length


def air_losses(telemetry: TelemetryMonitor) -> tuple[int, float]:
    """Packets lost on the air: gaps in the UAV's telemetry numbers, less the frames lost on
    the serial line (each carried one packet, so its number is missing too), and their share
    of the packets sent."""
    lost = max(0, telemetry.air.lost - telemetry.decoder.sequence.lost)
    sent = lost + telemetry.air.received - telemetry.air.duplicates
    return lost, lost / sent if sent else 0.0


def status_line(telemetry: TelemetryMonitor, last: Telemetry | None) -> str:
    """One line: the latest sample and the counts so far."""
    if last is None:
        head = "waiting for telemetry"
    else:
        head = (f"seq {last.seq:5d}  pitch {last.pitch_deg:+7.2f}  roll {last.roll_deg:+7.2f}  "
                f"yaw {last.yaw_deg:+7.2f}  {flag_names(last.status)}")
    lost, ratio = air_losses(telemetry)
    return (f"{head}  | frames {telemetry.decoder.frames}  lost on air {lost} "
            f"({ratio * 100:.2f} %)  lost on serial {telemetry.decoder.sequence.lost}  "
            f"corrupt {corrupt_frames(telemetry)}")


def summary(telemetry: TelemetryMonitor, elapsed_s: float, ended: str | None = None) -> str:
    """The closing line; ``ended`` says why when it was not the duration running out."""
    decoder = telemetry.decoder
    lost, ratio = air_losses(telemetry)
    how = f"{ended} after {elapsed_s:.1f} s" if ended else f"{elapsed_s:.1f} s"
    return (f"monitor: {how}: {decoder.frames} frames, "
            f"{lost} lost on air ({ratio * 100:.2f} %), "
            f"{decoder.sequence.lost} lost on serial, {corrupt_frames(telemetry)} corrupt, "
            f"{telemetry.bad_payloads} not telemetry, {decoder.skipped_bytes} bytes skipped")


class TerminalDisplay:
    """The live line: rewritten in place on a terminal, printed every ``every_s`` elsewhere."""

    def __init__(self, stream: TextIO, every_s: float = 1.0) -> None:
        self.stream = stream
        self.tty = stream.isatty()
        self.every_s = TERMINAL_REFRESH_S if self.tty else every_s
        self._next = -math.inf
        self._shown = False

    def update(self, telemetry: TelemetryMonitor, last: Telemetry | None, now_s: float) -> None:
        if now_s < self._next:
            return
        self._next = now_s + self.every_s
        line = status_line(telemetry, last)
        if self.tty:
            self.stream.write("\r" + line + "\x1b[K")
            self._shown = True
        else:
            self.stream.write(line + "\n")
        self.stream.flush()

    def close(self) -> None:
        if self._shown:
            self.stream.write("\n")
            self.stream.flush()


# -- the live plot ---------------------------------------------------------------------------------
class LivePlot:
    """Pitch, roll and yaw against arrival time, the last ``window_s`` seconds, in ``figure``.

    Yaw is unwrapped (kept continuous across +-180 deg) so a turn through south is one line.
    ``is_open()`` tells whether the window still exists.
    """

    def __init__(self, figure: Any, window_s: float = 10.0,
                 is_open: Callable[[], bool] = lambda: True) -> None:
        self.figure = figure
        self.window_s = window_s
        self.is_open = is_open
        self.axes = figure.add_subplot(1, 1, 1)
        self.lines = {name: self.axes.plot([], [], label=name)[0] for name in ANGLES}
        self.axes.set_xlabel("time (s)")
        self.axes.set_ylabel("angle (deg; yaw unwrapped)")
        self.axes.grid(alpha=0.3)
        self.axes.legend(loc="upper left")
        self.t: deque[float] = deque()
        self.values: dict[str, deque[float]] = {name: deque() for name in ANGLES}
        self._yaw_turns = 0.0
        self._last_yaw: float | None = None

    def add(self, t_s: float, sample: Telemetry) -> None:
        yaw = sample.yaw_deg
        if self._last_yaw is not None:
            step = yaw - self._last_yaw
            self._yaw_turns -= 360.0 * round(step / 360.0)
        self._last_yaw = yaw
        self.t.append(t_s)
        self.values["pitch"].append(sample.pitch_deg)
        self.values["roll"].append(sample.roll_deg)
        self.values["yaw"].append(yaw + self._yaw_turns)
        while self.t and self.t[0] < t_s - self.window_s:
            self.t.popleft()
            for values in self.values.values():
                values.popleft()

    def refresh(self) -> None:
        if not self.t:
            return
        t = list(self.t)
        for name, line in self.lines.items():
            line.set_data(t, list(self.values[name]))
        end = self.t[-1]
        self.axes.set_xlim(max(0.0, end - self.window_s), max(end, self.window_s))
        self.axes.relim()
        self.axes.autoscale_view(scalex=False)
        self.figure.canvas.draw_idle()
        self.figure.canvas.flush_events()


def _non_interactive_backends() -> set[str]:
    try:
        from matplotlib.backends import BackendFilter, backend_registry
        names = backend_registry.list_builtin(BackendFilter.NON_INTERACTIVE)
    except ImportError:  # matplotlib before 3.9
        from matplotlib import rcsetup
        names = rcsetup.non_interactive_bk
    return {name.lower() for name in names}


def open_live_plot(window_s: float) -> tuple[LivePlot | None, str]:
    """A live plot in a new window, or None and the reason no window can be opened."""
    if sys.platform not in ("darwin", "win32") and not (os.environ.get("DISPLAY")
                                                         or os.environ.get("WAYLAND_DISPLAY")):
        return None, "no display (DISPLAY and WAYLAND_DISPLAY are not set)"
    import matplotlib.pyplot as plt  # picks the backend, falling back to agg without a GUI
    backend = plt.get_backend()
    if backend.lower() in _non_interactive_backends():
        return None, f"matplotlib's backend {backend} cannot open a window"
    try:
        figure = plt.figure("uavhil monitor")
        plot = LivePlot(figure, window_s, lambda: plt.fignum_exists(figure.number))
        plt.show(block=False)
    except Exception as exc:  # a GUI toolkit that fails to start (no X server, no Tk)
        return None, f"matplotlib cannot open a window ({type(exc).__name__}: {exc})"
    return plot, ""


# -- the loop --------------------------------------------------------------------------------------
@dataclass
class MonitorResult:
    telemetry: TelemetryMonitor
    last: Telemetry | None
    elapsed_s: float
    ended: str | None  # None: the duration ran out


def monitor_stream(port: SerialPort, display: TerminalDisplay, *, plot: LivePlot | None = None,
                   duration_s: float | None = None, stop: Callable[[], bool] = lambda: False,
                   clock: Callable[[], float] = time.monotonic) -> MonitorResult:
    """Decode ``port`` until ``duration_s`` has passed, ``stop()`` is true or the port closes."""
    telemetry = TelemetryMonitor()
    last = None
    start = clock()
    next_plot = start
    ended = None
    while True:
        now = clock()
        if duration_s is not None and now - start >= duration_s:
            break
        if stop():
            ended = "stopped"
            break
        try:
            data = port.read(max(1, port.in_waiting))
        except (serial.SerialException, OSError) as exc:
            ended = f"port closed ({exc})"
            break
        now = clock()
        for sample in telemetry.feed(data) if data else ():
            last = sample
            if plot is not None:
                plot.add(now - start, sample)
        display.update(telemetry, last, now - start)
        if plot is not None and now >= next_plot:
            next_plot = now + PLOT_REFRESH_S
            if plot.is_open():
                plot.refresh()
            else:
                print("monitor: plot window closed; the terminal display goes on",
                      file=sys.stderr, flush=True)
                plot = None
    for sample in telemetry.flush():
        last = sample
    display.update(telemetry, last, math.inf)
    display.close()
    return MonitorResult(telemetry, last, clock() - start, ended)


def open_port(url: str, baud: int) -> serial.SerialBase:
    """The pyserial port ``url`` at ``baud``, read with a short timeout."""
    try:
        return serial.serial_for_url(url, baudrate=baud, timeout=READ_TIMEOUT_S)
    except (serial.SerialException, ValueError, OSError) as exc:
        raise ConfigError("PORT", url, "a serial device, pty path or pyserial URL this host "
                                       f"can open ({exc})") from None


def _check(args: argparse.Namespace) -> None:
    if args.duration is not None and not (math.isfinite(args.duration) and args.duration > 0):
        raise ConfigError("--duration", args.duration, "a number of seconds > 0")
    if not 50 <= args.baud <= 12_000_000:
        raise ConfigError("--baud", args.baud, "a baud rate from 50 to 12000000")
    if not (math.isfinite(args.window) and args.window > 0):
        raise ConfigError("--window", args.window, "a number of seconds > 0")
    if not (math.isfinite(args.every) and args.every > 0):
        raise ConfigError("--every", args.every, "a number of seconds > 0")


def main(args: argparse.Namespace) -> int:
    _check(args)
    port = open_port(args.port, args.baud)
    try:
        plot = None
        if args.plot:
            plot, reason = open_live_plot(args.window)
            if plot is None:
                print(f"monitor: no live plot: {reason}; showing the terminal display only",
                      file=sys.stderr, flush=True)
        display = TerminalDisplay(sys.stdout, args.every)
        with StopRequest() as stop:
            result = monitor_stream(port, display, plot=plot, duration_s=args.duration,
                                    stop=lambda: bool(stop))
        ended = f"stopped by {stop.signal_name}" if stop.signal_name else result.ended
    finally:
        port.close()
    print(summary(result.telemetry, result.elapsed_s, ended), flush=True)
    return 0
