"""When a fault acts: a window at ``at_s`` lasting ``for_s``, repeated ``every_s``, hit with a
``probability``.

Windows are ``[at + i every, at + i every + for)`` for i = 0, 1, ... (one window when
``every_s`` is None; an open-ended one when ``for_s`` is None). What ``probability`` applies to
depends on the fault (see :class:`emulator.faults.base.Fault`): for an event fault (a NACK, a bit
error, a corrupted byte) every opportunity inside a window is hit with that probability; for a
window fault (a dropout, a bias step, a receiver out of range) each window happens or not.
All times are integer nanoseconds of the rig's virtual clock.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from ..errors import ConfigError

NS_PER_S = 1_000_000_000
MAX_S = 1e7  # about 116 days of virtual time


def _seconds(argument: str, value: object, positive: bool) -> None:
    """Refuse anything but a finite number of seconds in range (None is checked by callers)."""
    ok = (isinstance(value, int | float) and not isinstance(value, bool)
          and math.isfinite(value) and (value > 0 if positive else value >= 0)
          and value <= MAX_S)
    if not ok:
        bound = "> 0" if positive else ">= 0"
        raise ConfigError(argument, value, f"a number of seconds {bound} and <= {MAX_S:g}"
                          + (" (or None)" if positive else ""))


@dataclass(frozen=True)
class FaultTiming:
    """A fault's windows and probability (see the module docstring)."""

    at_s: float = 0.0
    for_s: float | None = None
    every_s: float | None = None
    probability: float = 1.0
    at_ns: int = field(init=False, repr=False)
    for_ns: int | None = field(init=False, repr=False)
    every_ns: int | None = field(init=False, repr=False)

    def __post_init__(self) -> None:
        _seconds("at_s", self.at_s, positive=False)
        for name in ("for_s", "every_s"):
            if getattr(self, name) is not None:
                _seconds(name, getattr(self, name), positive=True)
        p = self.probability
        if not (isinstance(p, int | float) and not isinstance(p, bool) and 0.0 <= p <= 1.0):
            raise ConfigError("probability", p, "a number from 0 to 1")
        if self.every_s is not None and (self.for_s is None or self.for_s > self.every_s):
            raise ConfigError("for_s", self.for_s,
                              f"a window length <= every_s ({self.every_s} s) when windows repeat")
        object.__setattr__(self, "at_ns", round(self.at_s * NS_PER_S))
        object.__setattr__(self, "for_ns", None if self.for_s is None
                           else max(1, round(self.for_s * NS_PER_S)))
        object.__setattr__(self, "every_ns", None if self.every_s is None
                           else round(self.every_s * NS_PER_S))

    def window_of(self, t_ns: int) -> int | None:
        """Index of the window containing ``t_ns``, or None."""
        offset = t_ns - self.at_ns
        if offset < 0:
            return None
        every, length = self.every_ns, self.for_ns
        if every is None:
            return 0 if length is None or offset < length else None
        index, phase = divmod(offset, every)
        return index if phase < length else None

    def bounds(self, index: int) -> tuple[int, int | None]:
        """Start and end (None: open) of window ``index``, in ns."""
        start = self.at_ns + index * (self.every_ns or 0)
        return start, None if self.for_ns is None else start + self.for_ns

    def first_window_from(self, t_ns: int) -> int | None:
        """Index of the first window that has not ended by ``t_ns`` (None: none is left)."""
        offset = t_ns - self.at_ns
        if offset < 0:
            return 0
        if self.every_ns is None:
            return 0 if self.for_ns is None or offset < self.for_ns else None
        index, phase = divmod(offset, self.every_ns)
        return index if phase < self.for_ns else index + 1

    def windows_between(self, t0_ns: int, t1_ns: int) -> list[tuple[int, int, int | None]]:
        """(index, start, end) of every window overlapping the span (t0, t1]."""
        out: list[tuple[int, int, int | None]] = []
        index = self.first_window_from(t0_ns + 1)
        while index is not None:
            start, end = self.bounds(index)
            if start > t1_ns:
                break
            out.append((index, start, end))
            if self.every_ns is None:
                break
            index += 1
        return out

    def as_dict(self) -> dict:
        return {"at_s": self.at_s, "for_s": self.for_s, "every_s": self.every_s,
                "probability": self.probability}
