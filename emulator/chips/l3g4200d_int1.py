"""The L3G4200D INT1 event generator: thresholds, duration, WAIT, latching (sections 3.12-3.15, 7).

Per sample and axis, the INT1_Sel-selected rate in output LSB is compared by magnitude with the
15-bit threshold: above it is a high event (xH), below it a low event (xL) [I: magnitude
comparison, as RIOT describes]. The events enabled in INT1_CFG combine by OR (any) or AND (all)
into the condition. The condition must hold for more than D samples (INT1_DURATION) before the
generator becomes active, i.e. it lasts D output periods; with WAIT = 1 it is released only once the
condition has been absent for more than D samples, with WAIT = 0 at once.

IA follows the generator when LIR = 0. With LIR = 1 the request and the event flags latch; a read
of INT1_SRC returns them and releases the latch, and the generator latches again at the next sample
if the condition still holds (the pin is released only after the read *and* the next sample, as
RIOT observes; the chip handles the pin).
"""

from __future__ import annotations

from .l3g4200d_regs import AND_OR, INT1_WAIT, LIR

IA = 0x40


class Int1Generator:
    """State of the event generator; :meth:`update` runs once per delivered sample."""

    __slots__ = ("_and", "_count", "_duration", "_flags", "_latched", "_lir", "_mask", "_release",
                 "_thresholds", "_wait", "active", "enabled")

    def __init__(self) -> None:
        self._mask = 0
        self.enabled = False  # at least one event enabled (else nothing can happen): set with _mask
        self._and = False
        self._lir = False
        self._thresholds = (0, 0, 0)
        self._duration = 0
        self._wait = False
        self.reset()

    def reset(self) -> None:
        """Forget every event (power-down, or a new configuration of the events)."""
        self.active = False
        self._count = 0
        self._release = 0
        self._flags = 0
        self._latched = False

    def configure(self, cfg: int, thresholds: tuple[int, int, int], duration_reg: int) -> None:
        """INT1_CFG, the three 15-bit thresholds and INT1_DURATION."""
        mask = cfg & 0x3F
        if mask != self._mask:
            self.reset()
        self._mask = mask
        self.enabled = mask != 0
        self._and = bool(cfg & AND_OR)
        lir = bool(cfg & LIR)
        if not lir:
            self._latched = False
        self._lir = lir
        self._thresholds = thresholds
        self._duration = duration_reg & 0x7F
        self._wait = bool(duration_reg & INT1_WAIT)

    def update(self, x: int, y: int, z: int) -> bool:
        """One sample of the selected data in LSB; return True when the generator became active."""
        tx, ty, tz = self._thresholds
        ax, ay, az = abs(x), abs(y), abs(z)
        bits = (2 if ax > tx else 1 if ax < tx else 0) \
            | (8 if ay > ty else 4 if ay < ty else 0) \
            | (32 if az > tz else 16 if az < tz else 0)
        mask = self._mask
        events = bits & mask
        condition = events == mask if self._and else events != 0
        rising = False
        if condition:
            self._count += 1
            self._release = 0
            if not self.active and self._count > self._duration:
                self.active = rising = True
        else:
            self._count = 0
            if self.active:
                self._release += 1
                if not self._wait or self._release > self._duration:
                    self.active = False
        if self._lir:
            if self.active:
                self._latched = True
                self._flags |= events
        else:
            self._flags = events
        return rising

    @property
    def ia(self) -> bool:
        """The interrupt request as INT1_SRC shows it."""
        return self._latched if self._lir else self.active

    def source_byte(self) -> int:
        """INT1_SRC: IA and the event flags (enabled events only)."""
        if self._lir:
            return (IA | self._flags) if self._latched else 0
        return (IA if self.active else 0) | self._flags

    def read_source(self) -> int:
        """A bus read of INT1_SRC: the value, and the latch released when LIR = 1."""
        value = self.source_byte()
        if self._lir:
            self._latched = False
            self._flags = 0
        return value
