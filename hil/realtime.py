"""Real time: the chain's virtual time on the wall clock, and an account of every late frame.

The mapping is fixed when the loop starts: virtual time v is due at wall time
``wall_origin + (v - virtual_origin)``. The emulation computes each 10 ms frame ahead in one
go (it runs many times faster than real time); what leaves the bench is held back until its
virtual time is due: each chunk the PC's serial port has received, at the virtual time its last
stop bit passed, and the frame's attitude on CAN, at the time it was computed. After the frame's
outputs the loop waits for the frame's own end, so the emulation is never more than one frame
ahead of the wall clock.

An output released after its due time is late by the difference, its *lag*. A frame whose lag
is above ``late_after_ns`` counts as late. The mapping is never moved to hide lag: a host
that is slower than real time shows a lag that keeps growing, and its speed (virtual time per
wall second spent working, not sleeping) below 1x says why.

The loop waits once per output, a few times per frame, rather than on every step of virtual
time as :meth:`emulator.clock.VirtualClock.set_realtime` does (about 120 waits per frame, one
per bus transaction and delay), which costs about twice the CPU for the same result.
"""

from __future__ import annotations

import contextlib
import math
import signal
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from types import FrameType
from typing import Protocol

from emulator.errors import ConfigError
from emulator.uart import UART
from emulator.world import STANDARD_GRAVITY
from hil.chain import Chain
from hil.pc_link import TelemetryMonitor

WallClock = Callable[[], int]
Sleep = Callable[[float], None]


class ByteSink(Protocol):
    """Where the PC port's bytes go: a pseudo-terminal, a serial port."""

    dropped_bytes: int

    def write(self, data: bytes) -> int: ...


class AttitudePublisher(Protocol):
    """What the loop needs of :class:`hil.can_output.AttitudeCANPublisher`."""

    def publish(self, t_ns: int, quaternion_wxyz_enu: tuple, body_rate_rfu: tuple,
                accel_rfu: tuple, mag_rfu_gauss: tuple) -> int: ...


class Pacer:
    """Holds a virtual instant back until the wall clock reaches it; measures the lag."""

    def __init__(self, virtual_origin_ns: int, *, wall_ns: WallClock = time.monotonic_ns,
                 sleep: Sleep = time.sleep) -> None:
        self._wall_ns = wall_ns
        self._sleep = sleep
        self.virtual_origin_ns = virtual_origin_ns
        self.wall_origin_ns = wall_ns()
        self.slept_ns = 0

    def due_ns(self, virtual_ns: int) -> int:
        """The wall time at which ``virtual_ns`` is due."""
        return self.wall_origin_ns + (virtual_ns - self.virtual_origin_ns)

    def wait_for(self, virtual_ns: int) -> int:
        """Sleep until ``virtual_ns`` is due; return the lag: how far past due it is now (>= 0)."""
        due = self.due_ns(virtual_ns)
        now = self._wall_ns()
        if now < due:
            self._sleep((due - now) / 1e9)
            woke = self._wall_ns()
            self.slept_ns += woke - now
            now = woke
        return max(0, now - due)

    def wall_elapsed_ns(self) -> int:
        return self._wall_ns() - self.wall_origin_ns


@dataclass(frozen=True, slots=True)
class FrameCost:
    """One frame in real time: its lag, the virtual time it covered, wall time, time working."""

    lag_ns: int
    virtual_ns: int
    wall_ns: int
    busy_ns: int


@dataclass
class Tally:
    """Frames, late frames and lag over a stretch of the run (the whole run, or one report)."""

    frames: int = 0
    late: int = 0
    max_lag_ns: int = 0
    virtual_ns: int = 0
    wall_ns: int = 0
    busy_ns: int = 0

    def add(self, cost: FrameCost, late_after_ns: int) -> None:
        self.frames += 1
        self.late += cost.lag_ns > late_after_ns
        self.max_lag_ns = max(self.max_lag_ns, cost.lag_ns)
        self.virtual_ns += cost.virtual_ns
        self.wall_ns += cost.wall_ns
        self.busy_ns += cost.busy_ns

    @property
    def speed(self) -> float:
        """Virtual time emulated per wall time spent working (not waiting): above 1 keeps up."""
        return self.virtual_ns / self.busy_ns if self.busy_ns else math.inf


@dataclass(frozen=True)
class Snapshot:
    """The loop's state for a periodic report: this stretch, the whole run, the lag now.

    ``wall_elapsed_ns`` is the wall time since the loop started, idle time and the loop's own
    work between frames included (the tallies count only the time inside frames).
    """

    interval: Tally
    total: Tally
    lag_ns: int
    bytes_out: int
    dropped_bytes: int
    wall_elapsed_ns: int


class RealTimeLoop:
    """Runs ``chain``'s UAV frames in real time; the PC port's bytes go to ``sink``.

    Nothing else may read ``chain.rig.pc_port``: the loop takes every chunk as it completes.
    ``publisher`` (optional) gets each frame's attitude on CAN. ``extra_wall_s`` spends that
    much wall time per frame on top of the emulation, to see how the loop reports a host that
    cannot keep up.
    """

    def __init__(self, chain: Chain, sink: ByteSink, *, publisher: AttitudePublisher | None = None,
                 late_after_ns: int = 5_000_000, extra_wall_s: float = 0.0,
                 wall_ns: WallClock = time.monotonic_ns, sleep: Sleep = time.sleep) -> None:
        if not isinstance(late_after_ns, int) or late_after_ns <= 0:
            raise ConfigError("late_after_ns", late_after_ns, "an integer number of ns > 0")
        if not isinstance(extra_wall_s, int | float) or not 0 <= extra_wall_s < 10:
            raise ConfigError("extra_wall_s", extra_wall_s, "seconds from 0 to 10")
        self.chain = chain
        self.clock = chain.rig.clock
        self.sink = sink
        self.publisher = publisher
        self.late_after_ns = late_after_ns
        self.extra_wall_s = float(extra_wall_s)
        self._wall_ns = wall_ns
        self._sleep = sleep
        self.stream = TelemetryMonitor()
        self.total = Tally()
        self.lag_ns = 0
        self.bytes_out = 0
        self.pacer: Pacer | None = None
        self._pending: list[tuple[int, bytes]] = []
        chain.rig.pc_port.on_receive(self._arrived)

    def _arrived(self, port: UART) -> None:
        data = port.read()
        if data:
            self._pending.append((self.clock.now_ns, data))

    @property
    def dropped_bytes(self) -> int:
        return self.sink.dropped_bytes

    def start(self) -> None:
        """Fix the mapping: the clock's present instant is due now."""
        self.pacer = Pacer(self.clock.now_ns, wall_ns=self._wall_ns, sleep=self._sleep)

    def _release(self, until_ns: int) -> int:
        """Send every received chunk up to ``until_ns`` at its time; return the largest lag."""
        pacer = self.pacer
        lag = 0
        pending = self._pending
        while pending and pending[0][0] <= until_ns:
            t_ns, data = pending.pop(0)
            lag = max(lag, pacer.wait_for(t_ns))
            self.bytes_out += self.sink.write(data)
            self.stream.feed(data)
        return lag

    def frame(self) -> FrameCost:
        """One UAV frame with its outputs on time."""
        if self.pacer is None:
            self.start()
        pacer = self.pacer
        wall_start = self._wall_ns()
        slept_start = pacer.slept_ns
        virtual_start = self.clock.now_ns
        record = self.chain.uav.frame()
        if self.extra_wall_s:
            self._sleep(self.extra_wall_s)
        lag = 0
        if self.publisher is not None:
            # the attitude exists once the fusion step is done
            t_ns = record.timing.start_ns + record.acquisition_ns + record.fusion_ns
            lag = max(self._release(t_ns), pacer.wait_for(t_ns))
            a = record.accel_g
            g = STANDARD_GRAVITY
            self.publisher.publish(t_ns, record.quaternion, record.gyro_rad_s,
                                   (a[0] * g, a[1] * g, a[2] * g), record.mag_gauss)
        end_ns = self.clock.now_ns
        lag = max(lag, self._release(end_ns), pacer.wait_for(end_ns))
        wall = self._wall_ns() - wall_start
        cost = FrameCost(lag, end_ns - virtual_start, wall, wall - (pacer.slept_ns - slept_start))
        self.total.add(cost, self.late_after_ns)
        self.lag_ns = lag
        return cost

    def finish(self, end_ns: int | None = None) -> None:
        """Let virtual time reach ``end_ns`` (the end of the run) and send what arrived by then."""
        if self.pacer is None:
            self.start()
        if end_ns is not None and end_ns > self.clock.now_ns:
            self.clock.advance_to(end_ns)
        now = self.clock.now_ns
        self.lag_ns = max(self._release(now), self.pacer.wait_for(now))

    def run(self, duration_s: float | None = None, *, stop: Callable[[], bool] = lambda: False,
            report: Callable[[Snapshot], None] | None = None,
            report_every_s: float = 10.0) -> Tally:
        """Frames until ``duration_s`` of virtual time has passed or ``stop()`` is true.

        Every ``report_every_s`` wall seconds (0: never) ``report`` gets a :class:`Snapshot`.
        """
        if duration_s is not None and not (isinstance(duration_s, int | float)
                                           and 0 < duration_s < math.inf):
            raise ConfigError("duration_s", duration_s, "seconds > 0, or None (until stopped)")
        if not isinstance(report_every_s, int | float) or not report_every_s >= 0:
            raise ConfigError("report_every_s", report_every_s, "seconds >= 0 (0: no reports)")
        duration_ns = None if duration_s is None else round(duration_s * 1e9)
        period = self.chain.uav.settings.frame_period_ns
        # frames start one period apart from now: those that start before the end
        frames = None if duration_ns is None else -(-duration_ns // period)
        every_ns = round(report_every_s * 1e9) if report is not None else 0
        self.start()
        start_ns = self.clock.now_ns
        done = 0
        interval = Tally()
        next_report = self._wall_ns() + every_ns
        while (frames is None or done < frames) and not stop():
            interval.add(self.frame(), self.late_after_ns)
            done += 1
            if every_ns and self._wall_ns() >= next_report:
                report(Snapshot(interval, self.total, self.lag_ns, self.bytes_out,
                                self.dropped_bytes, self.pacer.wall_elapsed_ns()))
                interval = Tally()
                next_report = self._wall_ns() + every_ns
        self.finish(None if duration_ns is None else start_ns + duration_ns)
        return self.total


class StopRequest:
    """SIGINT and SIGTERM become a request to stop; a second one interrupts at once.

    As a context manager it installs its handlers (main thread only; elsewhere signals keep
    their handlers) and puts the previous ones back on exit. It is true once a stop was asked.
    """

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self) -> None:
        self.signal_name: str | None = None
        self._previous: dict[int, object] = {}

    def __bool__(self) -> bool:
        return self.signal_name is not None

    def _handle(self, number: int, _frame: FrameType | None) -> None:
        if self.signal_name is not None:
            raise KeyboardInterrupt
        self.signal_name = signal.Signals(number).name

    def __enter__(self) -> StopRequest:
        if threading.current_thread() is threading.main_thread():
            for number in self.SIGNALS:
                self._previous[number] = signal.signal(number, self._handle)
        return self

    def __exit__(self, *exc: object) -> None:
        for number, handler in self._previous.items():
            with contextlib.suppress(ValueError, TypeError):
                signal.signal(number, handler)
        self._previous.clear()

