"""The L3G4200D's 32-level FIFO of X, Y, Z triples and its five modes (l3g4200d.md section 6).

The FIFO stores what Out_Sel selects (section 6.1). Its behaviour per mode:

* bypass: unused and kept empty; the OUT registers show the newest sample;
* FIFO: fills, stops collecting when full (OVRN = 1) until bypass is written again (reading
  entries does not restart it);
* stream: fills, then discards the oldest entry for each new sample;
* stream-to-FIFO: stream until an INT1 event, then FIFO;
* bypass-to-stream: bypass until an INT1 event, then stream.

FIFO_SRC (section 6.3): EMPTY when nothing is unread, FSS = unread entries saturating at 31,
OVRN while all 32 are full; WTM by default when the count exceeds the watermark (the ST Linux
and RIOT reading) or, with ``watermark_rule='at_least'``, at count >= WTM (the datasheet's words).
"""

from __future__ import annotations

from collections import deque

from .l3g4200d_regs import (
    FIFO_DEPTH,
    FM_BYPASS,
    FM_BYPASS_TO_STREAM,
    FM_FIFO,
    FM_STREAM,
    FM_STREAM_TO_FIFO,
)

Triple = tuple[int, int, int]
WATERMARK_RULES = ("greater", "at_least")


class GyroFifo:
    """FIFO contents and mode; ``behaviour`` is what the FIFO does now (after any trigger), and
    ``active`` whether the OUT registers read from the FIFO (any behaviour but bypass): both
    set together, in :meth:`_set_behaviour`."""

    __slots__ = ("active", "at_least", "behaviour", "entries", "mode", "stopped", "triggered",
                 "watermark")

    def __init__(self, watermark_rule: str = "greater") -> None:
        self.entries: deque[Triple] = deque()
        self.mode = FM_BYPASS
        self.behaviour = FM_BYPASS
        self.active = False
        self.triggered = False
        self.stopped = False
        self.watermark = 0
        self.at_least = watermark_rule == "at_least"

    def configure(self, mode: int, watermark: int) -> None:
        """A new effective mode (FM with FIFO_EN = 1, else bypass) and watermark level."""
        if mode != self.mode:
            self.triggered = False
        self.mode = mode
        self.watermark = watermark
        self._set_behaviour()
        if self.behaviour == FM_BYPASS:
            self.entries.clear()  # section 6.1: bypass keeps the FIFO empty (the restart path)
            self.stopped = False

    def _set_behaviour(self) -> None:
        """``behaviour`` and ``active`` from the mode and the trigger."""
        mode = self.mode
        if mode == FM_STREAM_TO_FIFO:
            behaviour = FM_FIFO if self.triggered else FM_STREAM
        elif mode == FM_BYPASS_TO_STREAM:
            behaviour = FM_STREAM if self.triggered else FM_BYPASS
        else:
            behaviour = mode
        self.behaviour = behaviour
        self.active = behaviour != FM_BYPASS

    @property
    def waits_for_trigger(self) -> bool:
        return self.mode in (FM_STREAM_TO_FIFO, FM_BYPASS_TO_STREAM) and not self.triggered

    def trigger(self) -> None:
        """An INT1 event (IA rising): stream-to-FIFO becomes FIFO, bypass-to-stream stream."""
        if self.waits_for_trigger:
            self.triggered = True
            self._set_behaviour()

    def push(self, triple: Triple) -> bool:
        """Offer a new sample; return True when it was stored."""
        behaviour = self.behaviour
        entries = self.entries
        if behaviour == FM_BYPASS:
            return False
        if behaviour == FM_FIFO:
            if self.stopped or len(entries) >= FIFO_DEPTH:
                self.stopped = True
                return False
            entries.append(triple)
            self.stopped = len(entries) >= FIFO_DEPTH
            return True
        if len(entries) >= FIFO_DEPTH:
            entries.popleft()
        entries.append(triple)
        return True

    def pop(self) -> bool:
        """Remove the oldest entry (a completed read of the triple); False when empty."""
        if self.entries:
            self.entries.popleft()
            return True
        return False

    @property
    def free(self) -> int:
        """Samples the FIFO will still store before it stops (FIFO behaviour) or wraps."""
        return 0 if self.stopped else FIFO_DEPTH - len(self.entries)

    def source_byte(self) -> int:
        """FIFO_SRC_REG: WTM, OVRN, EMPTY, FSS4:0 (0x20 in bypass, section 3 row 0x2F)."""
        if self.behaviour == FM_BYPASS:
            return 0x20
        count = len(self.entries)
        value = min(count, FIFO_DEPTH - 1)
        if count == 0:
            value |= 0x20
        if count >= FIFO_DEPTH:
            value |= 0x40
        if (count >= self.watermark) if self.at_least else (count > self.watermark):
            value |= 0x80
        return value

    def flags(self) -> tuple[bool, bool, bool]:
        """(WTM, OVRN, EMPTY) as FIFO_SRC shows them."""
        src = self.source_byte()
        return bool(src & 0x80), bool(src & 0x40), bool(src & 0x20)

