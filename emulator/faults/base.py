"""What every fault shares: its timing, its seeded random streams, its count, its description.

A fault is built with a :class:`~.timing.FaultTiming`, a ``name`` and the rig ``seed``; its
random streams come from ``emulator.seeds.component_seed(seed, "fault:" + name)``, so the same
seed and name give the same injections bit for bit, and adding a fault does not change another
fault's draws (nor any chip's or the channel's). ``install(target)`` puts it on the hardware it
acts on and ``remove()`` takes it off; ``injected`` counts how often it changed something (what
one count is depends on the fault: ``unit``).

Probability: an *event* fault (``per_window = False``) is tried at every opportunity inside an
active window (a transaction, a byte, a delivery) and hits with ``probability``; a *window* fault
(``per_window = True``) happens in each window with ``probability``, decided once per window.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, ClassVar

import numpy as np

from ..clock import Event, VirtualClock
from ..errors import ConfigError
from ..radio.draws import UniformDraws
from ..seeds import check_seed, component_seed
from .timing import FaultTiming

FAULT_KINDS: dict[str, type[Fault]] = {}
_TWO_POW_32 = 4294967296.0


class Fault:
    """Base of every fault (see the module docstring)."""

    kind: ClassVar[str] = ""
    layer: ClassVar[str] = ""
    per_window: ClassVar[bool] = False
    unit: ClassVar[str] = "event"

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        if cls.kind:
            FAULT_KINDS[cls.kind] = cls

    def __init__(self, timing: FaultTiming | None = None, *, name: str | None = None,
                 seed: int = 0) -> None:
        if timing is None:
            timing = FaultTiming()
        elif not isinstance(timing, FaultTiming):
            raise ConfigError("timing", timing, "a FaultTiming (or None: always active)")
        if name is not None and (not isinstance(name, str) or not name):
            raise ConfigError("name", name, "a non-empty string (or None: the fault's kind)")
        self.timing = timing
        self.name = name or self.kind
        self.seed = check_seed(seed)
        root = component_seed(seed, f"fault:{self.name}")
        self._root = root
        self._event_draws = UniformDraws(np.random.SeedSequence(
            root.entropy, spawn_key=(*root.spawn_key, 1)))
        self.draws = UniformDraws(np.random.SeedSequence(root.entropy,
                                                         spawn_key=(*root.spawn_key, 2)))
        self._decided: tuple[int, bool] = (-1, False)
        self.injected = 0
        self.target = ""
        self.installed = False
        self._window_event: Event | None = None

    # -- when ------------------------------------------------------------------------------------
    def window_happens(self, index: int) -> bool:
        """Whether window ``index`` of a window fault happens (drawn once, from the index alone,
        so the answer does not depend on when or how often it is asked)."""
        p = self.timing.probability
        if p >= 1.0:
            return True
        if p <= 0.0:
            return False
        last, decision = self._decided
        if last != index:
            root = self._root
            word = np.random.SeedSequence(root.entropy, spawn_key=(*root.spawn_key, 0, index)
                                          ).generate_state(1)[0]
            decision = int(word) / _TWO_POW_32 < p
            self._decided = (index, decision)
        return decision

    def active_at(self, t_ns: int) -> bool:
        """Window fault: whether it acts at ``t_ns``."""
        index = self.timing.window_of(t_ns)
        return index is not None and self.window_happens(index)

    def hits(self, t_ns: int) -> bool:
        """Event fault: whether the opportunity at ``t_ns`` is hit (one draw when p < 1)."""
        if self.timing.window_of(t_ns) is None:
            return False
        p = self.timing.probability
        return p >= 1.0 or self._event_draws.uniform() < p

    def random_byte(self) -> int:
        return int(self.draws.uniform() * 256.0)

    def random_bit(self, nbits: int) -> int:
        return int(self.draws.uniform() * nbits)

    # -- windows driven by the clock (for faults that change state at a boundary) ---------------
    def follow_windows(self, clock: VirtualClock, begin: Callable[[int], None],
                       end: Callable[[int], None]) -> None:
        """Call ``begin(i)`` at the start of every window that happens and ``end(i)`` at its
        end, from now on, keeping one clock event pending at a time."""
        index = self.timing.first_window_from(clock.now_ns)
        self._next_window(clock, index, begin, end)

    def _next_window(self, clock: VirtualClock, index: int | None,
                     begin: Callable[[int], None], end: Callable[[int], None]) -> None:
        self._window_event = None
        if index is None or not self.installed:
            return
        start, _ = self.timing.bounds(index)
        self._window_event = clock.schedule_at(max(start, clock.now_ns), self._window_begins,
                                               clock, index, begin, end)

    def _window_begins(self, clock: VirtualClock, index: int, begin: Callable[[int], None],
                       end: Callable[[int], None]) -> None:
        happens = self.window_happens(index)
        if happens:
            begin(index)
        _, stop = self.timing.bounds(index)
        following = index + 1 if self.timing.every_ns is not None else None
        if stop is None:
            self._window_event = None
            return
        self._window_event = clock.schedule_at(max(stop, clock.now_ns), self._window_ends,
                                               clock, index, happens, following, begin, end)

    def _window_ends(self, clock: VirtualClock, index: int, happened: bool,
                     following: int | None, begin: Callable[[int], None],
                     end: Callable[[int], None]) -> None:
        if happened:
            end(index)
        self._next_window(clock, following, begin, end)

    def _stop_following(self) -> None:
        if self._window_event is not None:
            self._window_event.cancel()
            self._window_event = None

    # -- installation ----------------------------------------------------------------------------
    def install(self, target: Any) -> Fault:
        """Put the fault on ``target`` (what that is depends on the fault); returns it."""
        raise NotImplementedError

    def remove(self) -> None:
        """Take the fault off again (its count stays)."""
        raise NotImplementedError

    def _installing(self, target: str) -> None:
        if self.installed:
            raise ConfigError("fault", self.name, "a fault not installed yet (remove() it first)")
        self.installed = True
        self.target = target

    def parameters(self) -> dict[str, Any]:
        """The fault's own options (JSON-able), for reports."""
        return {}

    def describe(self) -> dict[str, Any]:
        """What this fault is and what it did (JSON-able)."""
        return {"name": self.name, "kind": self.kind, "layer": self.layer,
                "target": self.target, "timing": self.timing.as_dict(),
                "parameters": self.parameters(), "unit": self.unit,
                "injected": self.injected}

    def __repr__(self) -> str:
        return f"<{type(self).__name__} {self.name!r} on {self.target or '-'}: " \
               f"{self.injected} injected>"
