"""Uniform random draws served from pre-drawn blocks: per-packet decisions at plain-float speed.

Every random decision of the radio channel (a fade, a bit error, an interference burst) comes
from one of these streams. Each stream is seeded from its own ``numpy.random.SeedSequence``, so
the same seed gives the same bits, and one link's draws never shift another's.
"""

from __future__ import annotations

import numpy as np

_TWO_POW_32 = 4294967296.0


class UniformDraws:
    """Draws in [0, 1) from a PCG64 generator, fetched a block at a time."""

    __slots__ = ("_block", "_buf", "_i", "_rng")

    def __init__(self, seed: np.random.SeedSequence, block: int = 256) -> None:
        self._rng = np.random.Generator(np.random.PCG64(seed))
        self._block = block
        self._buf: list[float] = []
        self._i = 0

    def uniform(self) -> float:
        """One draw in [0, 1)."""
        i = self._i
        buf = self._buf
        if i >= len(buf):
            buf = self._refill()
            i = 0
        self._i = i + 1
        return buf[i]

    def open_uniform(self) -> float:
        """One draw in (0, 1]: safe to take the logarithm of (1 - :meth:`uniform`)."""
        return 1.0 - self.uniform()

    def _refill(self) -> list[float]:
        self._buf = self._rng.random(self._block).tolist()
        return self._buf

    def bits(self, count: int) -> int:
        """A non-negative integer of ``count`` independent fair random bits."""
        value = 0
        filled = 0
        while filled < count:
            value = (value << 32) | int(self.uniform() * _TWO_POW_32)
            filled += 32
        return value >> (filled - count)
