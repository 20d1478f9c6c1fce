"""The ADXL345's 32-level FIFO in FIFO, stream and trigger modes (adxl345.md section 5).

Entries are the six DATA bytes of one sample, encoded when the sample was taken. The data
registers show the oldest entry; a data read pops it. In FIFO mode (and in trigger mode after
the trigger) a full FIFO stops collecting, but one more sample waits in the output stage and
drops in at the next pop, so 33 samples can be read from a full FIFO (section 5.3).
Overrun: a sample arrived while all 32 levels were full (section 5.4); a pop clears it.
Bypass mode is not handled here: the FIFO is simply empty then (section 5.2).
"""

from __future__ import annotations

from collections import deque

DEPTH = 32
BYPASS, FIFO, STREAM, TRIGGER = 0, 1, 2, 3
MODE_NAMES = ("bypass", "fifo", "stream", "trigger")


class SampleFifo:
    """FIFO contents and flags; the chip decides when samples arrive and reads pop."""

    __slots__ = ("entries", "held", "mode", "overrun", "triggered")

    def __init__(self) -> None:
        self.entries: deque[bytes] = deque()
        self.held: bytes | None = None
        self.mode = BYPASS
        self.overrun = False
        self.triggered = False

    def __len__(self) -> int:
        return len(self.entries)

    def clear(self) -> None:
        """Bypass empties the FIFO and re-arms the trigger (section 5.2)."""
        self.entries.clear()
        self.held = None
        self.overrun = False
        self.triggered = False

    @property
    def stops_when_full(self) -> bool:
        return self.mode == FIFO or (self.mode == TRIGGER and self.triggered)

    def push(self, sample: bytes) -> None:
        """One new sample (FIFO, stream or trigger mode)."""
        entries = self.entries
        if len(entries) < DEPTH:
            entries.append(sample)
            return
        self.overrun = True
        if self.stops_when_full:
            if self.held is None:
                self.held = sample
        else:
            entries.popleft()
            entries.append(sample)

    def stored_indices(self, count: int) -> range:
        """Which of ``count`` samples arriving at once end up stored (0 = the oldest).

        FIFO mode keeps the first ones until full (plus one in the output stage); stream mode
        and an armed trigger mode keep the newest 32. The others need not be built at all.
        """
        free = DEPTH - len(self.entries)
        if self.stops_when_full:
            return range(min(count, free + (1 if self.held is None else 0)))
        return range(max(0, count - DEPTH), count)

    def push_many(self, count: int, stored: list[bytes]) -> None:
        """``count`` samples arrived; ``stored`` are those :meth:`stored_indices` named."""
        free = DEPTH - len(self.entries)
        for sample in stored:
            self.push(sample)
        if count > free:
            self.overrun = True

    def pop(self) -> bytes | None:
        """Remove the oldest entry (a data read); the output stage's sample drops in."""
        entries = self.entries
        if not entries:
            return None
        sample = entries.popleft()
        if self.held is not None:
            entries.append(self.held)
            self.held = None
        self.overrun = False
        return sample

    def head(self) -> bytes | None:
        return self.entries[0] if self.entries else None

    def trigger(self, keep: int) -> None:
        """Trigger event: keep the newest ``keep`` entries, then behave as FIFO mode (5.2)."""
        entries = self.entries
        while len(entries) > keep:
            entries.popleft()
        self.triggered = True
