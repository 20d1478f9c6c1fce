"""``uavhil serve``: the whole chain in real time, its ground link on a pty or a serial port.

The first line on stdout names where the stream is (``pty: /dev/pts/4`` or
``serial: /dev/ttyUSB0 115200 8N1``), printed and flushed before the first frame. The run ends
after ``--duration`` seconds, or on Ctrl-C or SIGTERM, with one summary line on stdout. While it
runs, a status line goes to stderr every ``--report-s`` seconds, and a warning whenever frames
went out late.
"""

from __future__ import annotations

import argparse
import math
import sys

from emulator import motion as motions
from emulator.errors import ConfigError
from emulator.seeds import check_seed
from hil.can_options import add_can_arguments, open_can_output
from hil.chain import Chain, boot_chain, build_chain
from hil.profiles import PROFILES, profile
from hil.realtime import RealTimeLoop, Snapshot, StopRequest, Tally
from hil.serial_out import open_output

MOTIONS = ("turntable", "static", "vibration")
DISTANCE_RANGE_M = (0.01, 1e6)  # what the radio channel accepts
WARN_EVERY_S = 1.0  # late frames are looked for this often
VIBRATION_HORIZON_S = 86_400.0  # bursts are drawn ahead for a day when no duration is given


def add_arguments(parser: argparse.ArgumentParser) -> None:
    where = parser.add_mutually_exclusive_group(required=True)
    where.add_argument("--pty", action="store_true",
                       help="make a pseudo-terminal and print its path (first line of output)")
    where.add_argument("--serial", metavar="DEVICE",
                       help="write to this serial port (or pyserial URL) at 115200 8N1")
    parser.add_argument("--duration", type=float, default=None, metavar="SECONDS",
                        help="stop after this long (default: until Ctrl-C or SIGTERM)")
    parser.add_argument("--seed", type=int, default=0, help="rig seed (default 0)")
    parser.add_argument("--profile", default="paper",
                        help=f"timing profile: {', '.join(PROFILES)} (default paper)")
    parser.add_argument("--distance", type=float, default=100.0, metavar="M",
                        help="radio distance between the UAV and the ground station "
                             "(default 100 m)")
    parser.add_argument("--motion", default="turntable",
                        help=f"what the airframe does: {', '.join(MOTIONS)} (default turntable: "
                             "the paper's three-axis table, pitch 25 deg at 0.5 Hz, roll and "
                             "yaw 20 deg at 1 Hz about 180 deg yaw)")
    timing = parser.add_argument_group("real-time reporting")
    timing.add_argument("--late-ms", type=float, default=None, metavar="MS",
                        help="a frame whose output leaves more than this after its time is "
                             "late (default half a frame period, 5 ms)")
    timing.add_argument("--report-s", type=float, default=10.0, metavar="S",
                        help="status line on stderr every S seconds (0: only warnings; "
                             "default 10)")
    timing.add_argument("--extra-wall-ms", type=float, default=0.0, metavar="MS",
                        help="spend MS of wall time per frame on top of the emulation, as a "
                             "slower host would (to see the lag report)")
    add_can_arguments(parser)


def _check(args: argparse.Namespace) -> None:
    if args.duration is not None and not (math.isfinite(args.duration) and args.duration > 0):
        raise ConfigError("--duration", args.duration, "a number of seconds > 0")
    try:
        check_seed(args.seed)
    except ConfigError:
        raise ConfigError("--seed", args.seed, "an integer >= 0") from None
    if args.profile not in PROFILES:
        raise ConfigError("--profile", args.profile, f"one of {', '.join(PROFILES)}")
    low, high = DISTANCE_RANGE_M
    if not low <= args.distance <= high:
        raise ConfigError("--distance", args.distance, f"a distance from {low:g} to {high:g} m")
    if args.motion not in MOTIONS:
        raise ConfigError("--motion", args.motion, f"one of {', '.join(MOTIONS)}")
    if args.late_ms is not None and not (math.isfinite(args.late_ms) and args.late_ms > 0):
        raise ConfigError("--late-ms", args.late_ms, "milliseconds > 0")
    if not (math.isfinite(args.report_s) and args.report_s >= 0):
        raise ConfigError("--report-s", args.report_s, "seconds >= 0 (0: only warnings)")
    if not (math.isfinite(args.extra_wall_ms) and 0 <= args.extra_wall_ms < 10_000):
        raise ConfigError("--extra-wall-ms", args.extra_wall_ms, "milliseconds from 0 to 10000")


def world_motion(name: str, seed: int, duration_s: float | None = None) -> motions.Motion:
    """The airframe's motion called ``name`` (one of :data:`MOTIONS`) for ``duration_s``."""
    if name == "static":
        return motions.static()
    if name == "vibration":
        horizon = VIBRATION_HORIZON_S if duration_s is None else duration_s + 1.0
        return motions.MicroVibration(seed=seed, horizon_s=horizon)
    return motions.turntable()


def build(args: argparse.Namespace) -> Chain:
    """The chain ``args`` describe, its world moving, booted."""
    chain = build_chain(args.seed, profile(args.profile), distance_m=args.distance, boot=False)
    chain.rig.world.set_motion(world_motion(args.motion, args.seed, args.duration))
    boot_chain(chain)
    return chain


def _ms(ns: int) -> str:
    return f"{ns / 1e6:.2f} ms"


def _speed(tally: Tally) -> str:
    speed = tally.speed
    if speed < 1:
        return f"the host runs the chain at {speed:.2f}x real time: too slow to keep up"
    return f"host {speed:.0f}x real time" if math.isfinite(speed) else "host idle"


def _cause(tally: Tally) -> str:
    """Why frames were late: a host too slow, or one busy with other work."""
    if tally.speed < 1:
        return _speed(tally)
    return f"{_speed(tally)}, fast enough: the delays are other load on the host"


class Reporter:
    """Stderr lines: a warning for every stretch with late frames, a status line now and then."""

    def __init__(self, late_after_ns: int, status_every_s: float, stream=None) -> None:
        self.late_after_ns = late_after_ns
        self.status_every_ns = round(status_every_s * 1e9)
        self.stream = stream or sys.stderr
        self._last_report_ns = 0
        self._last_status_ns = 0

    def __call__(self, snap: Snapshot) -> None:
        interval, total = snap.interval, snap.total
        since_report_ns = snap.wall_elapsed_ns - self._last_report_ns
        self._last_report_ns = snap.wall_elapsed_ns
        if interval.late:
            self._print(f"serve: behind real time: {interval.late} of {interval.frames} frames "
                        f"late (> {_ms(self.late_after_ns)}) in the last "
                        f"{since_report_ns / 1e9:.1f} s; lag now {_ms(snap.lag_ns)}, max "
                        f"{_ms(interval.max_lag_ns)}; {_cause(interval)}")
        # wall time as the loop saw it: the frames' own wall time leaves out the loop's work
        # between frames, so a status due every report would sometimes be skipped
        if (self.status_every_ns
                and snap.wall_elapsed_ns - self._last_status_ns >= self.status_every_ns):
            self._last_status_ns = snap.wall_elapsed_ns
            self._print(f"serve: {total.virtual_ns / 1e9:.1f} s: {total.frames} frames, "
                        f"{snap.bytes_out} bytes, {snap.dropped_bytes} dropped, lag "
                        f"{_ms(snap.lag_ns)} (max {_ms(total.max_lag_ns)}), {total.late} late")

    def _print(self, line: str) -> None:
        print(line, file=self.stream, flush=True)


def summary(loop: RealTimeLoop, stopped_by: str | None) -> str:
    total = loop.total
    air = loop.stream.air
    seconds = f"{total.virtual_ns / 1e9:.2f} s"
    how = f"stopped by {stopped_by} after {seconds}" if stopped_by else f"{seconds} in real time"
    return (f"serve: {how}, {total.frames} frames, "
            f"{loop.bytes_out} bytes ({loop.stream.decoder.frames} telemetry frames, "
            f"{air.lost} lost on air), {loop.dropped_bytes} dropped; "
            f"lag max {_ms(total.max_lag_ns)}, {total.late} late "
            f"(> {_ms(loop.late_after_ns)}); {_speed(total)}")


def main(args: argparse.Namespace) -> int:
    _check(args)
    chain = build(args)
    period_ns = chain.uav.settings.frame_period_ns
    late_after_ns = period_ns // 2 if args.late_ms is None else round(args.late_ms * 1e6)
    can_out = open_can_output(args, start_ns=chain.rig.clock.now_ns)
    try:
        sink, where = open_output(args.serial, chain.rig.pc_port.format)
        try:
            loop = RealTimeLoop(chain, sink,
                                publisher=can_out.publisher if can_out is not None else None,
                                late_after_ns=late_after_ns,
                                extra_wall_s=args.extra_wall_ms / 1e3)
            reporter = Reporter(late_after_ns, args.report_s)
            with StopRequest() as stop:
                print(where, flush=True)
                loop.run(args.duration, stop=lambda: bool(stop), report=reporter,
                         report_every_s=min(WARN_EVERY_S, args.report_s or WARN_EVERY_S))
            print(summary(loop, stop.signal_name), flush=True)
        finally:
            sink.close()
    finally:
        if can_out is not None:
            can_out.close()
    return 0
