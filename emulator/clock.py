"""The virtual clock: integer nanoseconds and an event queue.

Time passes only when something spends it (a bus transaction, a delay, a compute cost). Events are
callbacks scheduled for a virtual time; :meth:`VirtualClock.advance` fires the ones that fall due,
in time order (ties in the order they were scheduled), with ``now_ns`` set to each event's time
while it runs.

In real-time mode the clock still counts virtual nanoseconds, but :meth:`advance` waits until the
wall clock has caught up, so virtual time follows wall time; :meth:`lag_ns` tells how far the host
has fallen behind.

``horizon_ns`` is what makes passing time cheap: every time before it can be reached by setting
``now_ns`` and nothing else (no event falls due before it, and the clock is not following the
wall). It is never later than the earliest pending event (it may be earlier: a cancelled event
keeps it where it was until the queue drops it) and it is below any time in real-time mode.
Hot paths that spend time in several steps (a bus transaction's phases) step ``now_ns`` directly
while the step ends before the horizon, and call :meth:`advance` otherwise.
"""

from __future__ import annotations

import heapq
import itertools
import time as _time
from collections.abc import Callable
from typing import Any

from .errors import ConfigError

NO_EVENT_NS = 1 << 63  # the horizon of a clock with nothing scheduled


class Event:
    """A scheduled callback; :meth:`cancel` removes it from the queue.

    The queue's entry carries the callback and its arguments itself; the event is the handle
    that cancels it (:meth:`VirtualClock.call_at` schedules without one).
    """

    __slots__ = ("args", "callback", "cancelled", "time_ns")

    def __init__(self, time_ns: int, callback: Callable[..., Any], args: tuple) -> None:
        self.time_ns = time_ns
        self.callback = callback
        self.args = args
        self.cancelled = False

    def cancel(self) -> None:
        self.cancelled = True

    def __repr__(self) -> str:
        state = " cancelled" if self.cancelled else ""
        return f"<Event at {self.time_ns} ns {self.callback!r}{state}>"


_new_event = object.__new__


class VirtualClock:
    """One rig's clock. ``now_ns`` is the current virtual time in integer nanoseconds."""

    def __init__(self, *, realtime: bool = False, realtime_factor: float = 1.0) -> None:
        self.now_ns = 0
        self.horizon_ns = NO_EVENT_NS
        # (time, order, callback, args, the Event or None): ordered by time, then by order of
        # scheduling (every order is different, so the rest is never compared)
        self._queue: list[tuple[int, int, Callable[..., Any], tuple, Event | None]] = []
        self._order = itertools.count()
        self._realtime = False
        self._factor = 1.0
        self._wall_origin_ns = 0
        self._virtual_origin_ns = 0
        if realtime:
            self.set_realtime(True, realtime_factor)

    # -- events ---------------------------------------------------------------------------------
    def schedule_at(self, time_ns: int, callback: Callable[..., Any], *args: Any) -> Event:
        """Run ``callback(*args)`` when virtual time reaches ``time_ns``."""
        if not isinstance(time_ns, int) or time_ns < self.now_ns:
            raise ConfigError("time_ns", time_ns, f"an integer >= now_ns ({self.now_ns})")
        # the handle made without a call of Event.__init__: the same four fields it sets
        event = _new_event(Event)
        event.time_ns = time_ns
        event.callback = callback
        event.args = args
        event.cancelled = False
        heapq.heappush(self._queue, (time_ns, next(self._order), callback, args, event))
        if time_ns < self.horizon_ns:
            self.horizon_ns = time_ns
        return event

    def call_at(self, time_ns: int, callback: Callable[..., Any], *args: Any) -> None:
        """:meth:`schedule_at` for a callback nobody will cancel: no :class:`Event` is made."""
        if not isinstance(time_ns, int) or time_ns < self.now_ns:
            raise ConfigError("time_ns", time_ns, f"an integer >= now_ns ({self.now_ns})")
        heapq.heappush(self._queue, (time_ns, next(self._order), callback, args, None))
        if time_ns < self.horizon_ns:
            self.horizon_ns = time_ns

    def schedule_after(self, delay_ns: int, callback: Callable[..., Any], *args: Any) -> Event:
        """Run ``callback(*args)`` ``delay_ns`` nanoseconds from now."""
        if not isinstance(delay_ns, int) or delay_ns < 0:
            raise ConfigError("delay_ns", delay_ns, "an integer >= 0")
        return self.schedule_at(self.now_ns + delay_ns, callback, *args)

    def cancel(self, event: Event) -> None:
        event.cancel()

    def next_event_ns(self) -> int | None:
        """Time of the earliest pending event, or None."""
        queue = self._queue
        while queue and queue[0][4] is not None and queue[0][4].cancelled:
            heapq.heappop(queue)
        self._update_horizon()
        return queue[0][0] if queue else None

    def _update_horizon(self) -> None:
        queue = self._queue
        self.horizon_ns = -1 if self._realtime else queue[0][0] if queue else NO_EVENT_NS

    @property
    def pending(self) -> int:
        """Number of events still to fire (cancelled ones excluded)."""
        return sum(1 for *_, e in self._queue if e is None or not e.cancelled)

    # -- passing time ---------------------------------------------------------------------------
    def advance(self, ns: int) -> None:
        """Let ``ns`` nanoseconds pass, firing every event that falls due on the way."""
        if type(ns) is not int or ns < 0:
            raise ConfigError("ns", ns, "an integer number of nanoseconds >= 0")
        target = self.now_ns + ns
        if target < self.horizon_ns:  # nothing falls due, no wall clock to follow
            self.now_ns = target
            return
        queue = self._queue
        if queue and queue[0][0] <= target:
            self._fire_until(target)
        if self._realtime:
            self._follow_wall(target)
        self.now_ns = target

    def advance_to(self, time_ns: int) -> None:
        """Advance to the absolute virtual time ``time_ns`` (not earlier than now)."""
        if not isinstance(time_ns, int) or time_ns < self.now_ns:
            raise ConfigError("time_ns", time_ns, f"an integer >= now_ns ({self.now_ns})")
        self.advance(time_ns - self.now_ns)

    def run_until_idle(self, limit_ns: int) -> None:
        """Fire events one after another until none is left or ``limit_ns`` is reached."""
        while True:
            nxt = self.next_event_ns()
            if nxt is None or nxt > limit_ns:
                break
            self.advance_to(nxt)

    def _fire_until(self, target: int) -> None:
        queue = self._queue
        while queue and queue[0][0] <= target:
            time_ns, _, callback, args, event = heapq.heappop(queue)
            if event is not None and event.cancelled:
                continue
            if self._realtime:
                self._follow_wall(time_ns)
            self.now_ns = time_ns
            callback(*args)
        self._update_horizon()

    # -- real time ------------------------------------------------------------------------------
    def set_realtime(self, enabled: bool, factor: float = 1.0) -> None:
        """Make virtual time follow the wall clock (``factor`` virtual seconds per wall second)."""
        if not isinstance(factor, int | float) or not factor > 0:
            raise ConfigError("realtime_factor", factor, "a number > 0")
        self._realtime = bool(enabled)
        self._factor = float(factor)
        self._wall_origin_ns = _time.monotonic_ns()
        self._virtual_origin_ns = self.now_ns
        self._update_horizon()

    @property
    def realtime(self) -> bool:
        return self._realtime

    def _wall_deadline_ns(self, virtual_ns: int) -> int:
        return self._wall_origin_ns + int((virtual_ns - self._virtual_origin_ns) / self._factor)

    def _follow_wall(self, virtual_ns: int) -> None:
        wait = self._wall_deadline_ns(virtual_ns) - _time.monotonic_ns()
        if wait > 0:
            _time.sleep(wait / 1e9)

    def lag_ns(self) -> int:
        """In real-time mode: how far virtual time is behind the wall clock (0 when on time)."""
        if not self._realtime:
            return 0
        wall_elapsed = _time.monotonic_ns() - self._wall_origin_ns
        virtual_due = self._virtual_origin_ns + int(wall_elapsed * self._factor)
        return max(0, virtual_due - self.now_ns)

    # -- stand-in for the time module -------------------------------------------------------------
    def time_module(self, epoch_s: float = 0.0) -> VirtualTime:
        """An object with the ``time`` module's clock functions, bound to this clock."""
        return VirtualTime(self, epoch_s)


class VirtualTime:
    """Drop-in for the ``time`` module: ``some_module.time = clock.time_module()``.

    ``sleep`` advances the virtual clock; ``monotonic``, ``perf_counter`` and ``time`` read it.
    Every other attribute falls through to the real ``time`` module (``strftime`` and friends).
    """

    def __init__(self, clock: VirtualClock, epoch_s: float = 0.0) -> None:
        self._clock = clock
        self._epoch_ns = round(epoch_s * 1e9)

    def sleep(self, seconds: float) -> None:
        if not isinstance(seconds, int | float) or seconds < 0 or seconds != seconds:
            raise ValueError("sleep length must be a non-negative number")
        self._clock.advance(round(seconds * 1e9))

    def monotonic_ns(self) -> int:
        return self._clock.now_ns

    def perf_counter_ns(self) -> int:
        return self._clock.now_ns

    def time_ns(self) -> int:
        return self._epoch_ns + self._clock.now_ns

    def monotonic(self) -> float:
        return self._clock.now_ns / 1e9

    def perf_counter(self) -> float:
        return self._clock.now_ns / 1e9

    def time(self) -> float:
        return (self._epoch_ns + self._clock.now_ns) / 1e9

    def __getattr__(self, name: str) -> Any:
        return getattr(_time, name)


class LocalClock:
    """A second MCU's own timeline on a shared clock (the ground station beside the UAV).

    Time that this MCU spends (its bus transactions, its delays) moves only its local time,
    never the shared clock, so its work cannot hold back the board whose timing is audited.
    Its local time is never behind the shared clock: ``now_ns`` is the later of the two.
    Events go to the shared queue. The firmware of such a board runs in event callbacks
    (interrupt handlers), as a receiver's does.
    """

    # Local time passing fires nothing (events fire as the shared clock passes them), so no
    # step of local time has an event inside it: the bus fast paths may step ``now_ns``.
    horizon_ns = NO_EVENT_NS

    def __init__(self, shared: VirtualClock) -> None:
        self.shared = shared
        self._local_ns = shared.now_ns

    @property
    def now_ns(self) -> int:
        shared = self.shared.now_ns
        return shared if shared > self._local_ns else self._local_ns

    @now_ns.setter
    def now_ns(self, time_ns: int) -> None:
        """A step of local time (the fast paths' ``now_ns = t``, never earlier than now)."""
        self._local_ns = time_ns

    @property
    def busy_ahead_ns(self) -> int:
        """How far this MCU's local time runs ahead of the shared clock."""
        return max(0, self._local_ns - self.shared.now_ns)

    def advance(self, ns: int) -> None:
        if type(ns) is not int or ns < 0:
            raise ConfigError("ns", ns, "an integer number of nanoseconds >= 0")
        self._local_ns = self.now_ns + ns

    def advance_to(self, time_ns: int) -> None:
        if not isinstance(time_ns, int) or time_ns < self.now_ns:
            raise ConfigError("time_ns", time_ns, f"an integer >= now_ns ({self.now_ns})")
        self._local_ns = time_ns

    def schedule_at(self, time_ns: int, callback: Callable[..., Any], *args: Any) -> Event:
        return self.shared.schedule_at(max(time_ns, self.shared.now_ns), callback, *args)

    def schedule_after(self, delay_ns: int, callback: Callable[..., Any], *args: Any) -> Event:
        if not isinstance(delay_ns, int) or delay_ns < 0:
            raise ConfigError("delay_ns", delay_ns, "an integer >= 0")
        return self.shared.schedule_at(self.now_ns + delay_ns, callback, *args)

    def call_at(self, time_ns: int, callback: Callable[..., Any], *args: Any) -> None:
        self.shared.call_at(max(time_ns, self.shared.now_ns), callback, *args)

    def cancel(self, event: Event) -> None:
        event.cancel()

    def time_module(self, epoch_s: float = 0.0) -> VirtualTime:
        return VirtualTime(self, epoch_s)  # type: ignore[arg-type]
