"""The firmware's frame pacing, and its account of overruns.

Two styles, as STM32 firmware is written:

* ``timer``: a periodic tick (SysTick or a timer interrupt) sets a flag every period; the main
  loop waits for the flag, runs the frame and waits again. A frame that runs past the next tick
  starts the next one late, and ticks that passed while it ran are lost; both are counted.
* ``delay``: the loop runs the frame and then calls ``delay_ms(period)``; the frame period is
  therefore busy time plus the delay, and the rate drifts with the load (it is what the
  simplest tutorial firmware does).

Nothing is hidden: every frame's start, busy time and lateness is returned and counted, and
:meth:`FrameScheduler.report` gives the account: frames, overruns, lost ticks, and the worst
frame (which one, how long it ran, how far past its period).
"""

from __future__ import annotations

from dataclasses import dataclass

from .hal import Clock, Delay

STYLES = ("timer", "delay")


@dataclass
class FrameTiming:
    """Timing of one frame: when it started, how long it ran, how late it began."""

    index: int
    start_ns: int
    busy_ns: int
    late_ns: int
    overrun: bool


@dataclass(frozen=True)
class FrameAccount:
    """The frame loop's account so far."""

    frames: int
    overruns: int
    missed_ticks: int
    period_ns: int
    worst_busy_ns: int
    worst_frame: int | None  # index of the frame that ran longest (None before the first)

    @property
    def worst_overrun_ns(self) -> int:
        """How far the worst frame ran past its period (0 when no frame overran)."""
        return max(0, self.worst_busy_ns - self.period_ns)


class FrameScheduler:
    """Paces the frame loop at ``period_ns`` in the chosen style."""

    def __init__(self, clock: Clock, delay: Delay, period_ns: int, style: str = "timer") -> None:
        if style not in STYLES:
            raise ValueError(f"style={style!r} is not allowed: one of {', '.join(STYLES)}")
        if not isinstance(period_ns, int) or period_ns <= 0:
            raise ValueError(f"period_ns={period_ns!r} is not allowed: an integer > 0")
        self.clock = clock
        self.delay = delay
        self.period_ns = period_ns
        self.style = style
        self.frames = 0
        self.overruns = 0
        self.missed_ticks = 0
        self.worst_busy_ns = 0
        self.worst_frame: int | None = None
        self._next_tick: int | None = None
        self._frame_start = 0
        self._late = 0

    def start(self) -> None:
        """Arm the tick: the first frame starts now."""
        self._next_tick = self.clock.monotonic_ns()

    def begin_frame(self) -> int:
        """Wait for the frame's tick (timer style); return the frame's start time."""
        if self._next_tick is None:
            self.start()
        now = self.clock.monotonic_ns()
        if self.style == "timer":
            tick = self._next_tick
            if now < tick:
                self.delay.delay_us((tick - now) / 1000)
                now = self.clock.monotonic_ns()
            self._late = now - tick
        else:
            self._late = 0
        self._frame_start = now
        return now

    def end_frame(self) -> FrameTiming:
        """Close the frame: account busy time and overruns, and plan the next start."""
        now = self.clock.monotonic_ns()
        busy = now - self._frame_start
        overrun = busy > self.period_ns
        timing = FrameTiming(self.frames, self._frame_start, busy, self._late, overrun)
        if self.worst_frame is None or busy > self.worst_busy_ns:
            self.worst_busy_ns = busy
            self.worst_frame = self.frames
        self.frames += 1
        if overrun:
            self.overruns += 1
        if self.style == "timer":
            tick = self._next_tick + self.period_ns
            if now >= tick:  # ticks that fell while the frame ran are lost, the next is late
                passed = (now - tick) // self.period_ns
                self.missed_ticks += passed
                tick += passed * self.period_ns
            self._next_tick = tick
        else:
            self.delay.delay_us(self.period_ns / 1000)
        return timing

    def report(self) -> FrameAccount:
        """Frames run, overruns, lost ticks and the worst frame so far."""
        return FrameAccount(self.frames, self.overruns, self.missed_ticks, self.period_ns,
                            self.worst_busy_ns, self.worst_frame)
