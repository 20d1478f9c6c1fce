"""GPIO lines: a level, a direction, and edge callbacks.

A :class:`Pin` is one wire between the MCU and a chip. The MCU sets its direction; whoever drives
it (the MCU for an output such as CE, a chip for IRQ/DRDY/INT) changes the level, and every change
calls the edge callbacks registered for it. A chip that computes its outputs lazily registers a
``refresh`` function, which the pin calls before its level is read, so a polled pin is always
up to date with virtual time.
"""

from __future__ import annotations

from collections.abc import Callable

from .clock import VirtualClock
from .errors import MisuseLog, check_choice

EdgeCallback = Callable[["Pin", int], None]
EDGES = ("rising", "falling", "both")


class Pin:
    """One GPIO line. ``value`` reads the level (0/1); writing it drives an MCU output."""

    def __init__(self, name: str, clock: VirtualClock, direction: str = "in", level: int = 0,
                 misuse: MisuseLog | None = None) -> None:
        check_choice("direction", direction, ("in", "out"))
        self.name = name
        self.clock = clock
        self.direction = direction
        self._level = 1 if level else 0
        self._callbacks: list[tuple[str, EdgeCallback]] = []
        # the callbacks of each edge in registration order, rebuilt whenever the list changes:
        # what ``drive`` walks, so a change costs no filtering (index 0 falling, 1 rising)
        self._by_edge: tuple[tuple[EdgeCallback, ...], tuple[EdgeCallback, ...]] = ((), ())
        # True when someone waits for edges (a lazy chip must then schedule its changes); kept
        # with the callbacks, so chips test it on every access without a call
        self.has_listeners = False
        self._refresh: Callable[[], None] | None = None
        self._listen_hooks: list[Callable[[], None]] = []
        self.misuse = misuse or MisuseLog()
        self.edges = 0

    # -- the MCU side ---------------------------------------------------------------------------
    @property
    def value(self) -> int:
        if self._refresh is not None:
            self._refresh()
        return self._level

    @value.setter
    def value(self, level: int) -> None:
        if self.direction != "out":
            self.misuse.report(self.clock.now_ns, self.name,
                               "write to a pin configured as input is ignored")
            return
        self.drive(level)

    def set_direction(self, direction: str) -> None:
        check_choice("direction", direction, ("in", "out"))
        self.direction = direction

    # -- the chip side --------------------------------------------------------------------------
    def drive(self, level: int) -> None:
        """Set the line's level (from whichever side drives it); fire callbacks on a change."""
        level = 1 if level else 0
        if level == self._level:
            return
        self._level = level
        self.edges += 1
        for callback in self._by_edge[level]:
            callback(self, level)

    def set_refresh(self, refresh: Callable[[], None] | None) -> None:
        """Called before every read of ``value`` (for chips that update lazily)."""
        self._refresh = refresh

    # -- edge callbacks -------------------------------------------------------------------------
    def on_edge(self, callback: EdgeCallback, edge: str = "both") -> EdgeCallback:
        """Call ``callback(pin, level)`` on every ``edge`` ('rising', 'falling', 'both')."""
        check_choice("edge", edge, EDGES)
        self._callbacks.append((edge, callback))
        self._group_callbacks()
        for hook in tuple(self._listen_hooks):
            hook()
        return callback

    def add_listen_hook(self, hook: Callable[[], None]) -> None:
        """Call ``hook()`` whenever an edge callback is added, so a lazy chip can bring itself
        up to date and schedule its next edges from that moment on."""
        self._listen_hooks.append(hook)

    def remove_callback(self, callback: EdgeCallback) -> None:
        self._callbacks = [(e, c) for e, c in self._callbacks if c is not callback]
        self._group_callbacks()

    def _group_callbacks(self) -> None:
        callbacks = self._callbacks
        self._by_edge = (tuple(c for e, c in callbacks if e != "rising"),
                         tuple(c for e, c in callbacks if e != "falling"))
        self.has_listeners = bool(callbacks)

    def __repr__(self) -> str:
        return f"<Pin {self.name} {self.direction} level={self._level}>"
