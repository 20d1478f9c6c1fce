"""ADXL345 SPI front end: mode 3, R/W bit 7, MB bit 6 (adxl345.md 1.5), plus the pop spacing.

The command byte and multi-byte rules are the framework's :class:`SPIRegisterPort`. On top of
it this port checks the FIFO rule of section 5.3: the next FIFO data read or FIFO_STATUS read
must start at least 5 us after the end of the previous data read (the pointer leaving 0x37, or
CS going high). The emulated pop completes at once; a read that comes sooner is reported as
misuse, because silicon may return the un-popped entry. On IIC the bus is too slow for this to
happen (section 5.3), so only SPI checks it.

Byte times come from the clock: each exchange is seen when it starts, and the frame's shortest
time per byte (an exchange to the next, or to CS high) is taken as the bus's byte period.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .adxl345_fifo import BYPASS
from .adxl345_map import DATAX0, DATAZ1, FIFO_STATUS
from .base import SPIRegisterPort

if TYPE_CHECKING:
    from .adxl345 import ADXL345

POP_SPACING_NS = 5_000


class ADXL345SPIPort(SPIRegisterPort):
    """SPI port of an ADXL345; attach it with ``bus.attach(cs, port, mode=3)``."""

    __slots__ = ("_exchanges", "_last_pop_ns")

    def __init__(self, chip: ADXL345, wiring: str = "4-wire") -> None:
        super().__init__(chip, wiring)
        self._exchanges: list[tuple[int, int, int, int, bool]] = []
        self._last_pop_ns: float | None = None

    def spi_select(self) -> None:
        super().spi_select()
        self._exchanges = []

    def spi_exchange(self, data: bytes) -> bytes:
        started = self._started
        first = self._addr
        out = super().spi_exchange(data)
        if data:
            skip = 0 if started else 1
            if not started:
                first = data[0] & 0x3F
            reads = len(data) - skip if self._read else 0
            self._exchanges.append((self.chip.clock.now_ns, len(data), skip, first if reads else -1,
                                    self._increment))
        return out

    def spi_deselect(self) -> None:
        chip = self.chip
        if self._exchanges and chip.fifo.mode != BYPASS:
            self._check_pop_spacing(chip.clock.now_ns)
        super().spi_deselect()

    def _check_pop_spacing(self, end_ns: int) -> None:
        exchanges = self._exchanges
        ends = [e[0] for e in exchanges[1:]] + [end_ns]
        byte_ns = min((end - e[0]) / e[1] for e, end in zip(exchanges, ends, strict=True))
        last_pop = self._last_pop_ns
        touched = False
        worst: float | None = None
        for start_ns, length, skip, first, increment in exchanges:
            if first < 0:
                continue
            addr = first
            for index in range(skip, length):
                fifo_read = DATAX0 <= addr <= DATAZ1 or addr == FIFO_STATUS
                if fifo_read and last_pop is not None:
                    gap = start_ns + index * byte_ns - last_pop
                    if gap < POP_SPACING_NS and (worst is None or gap < worst):
                        worst = gap
                if DATAX0 <= addr <= DATAZ1:
                    touched = True
                    if addr == DATAZ1 and increment:
                        last_pop = start_ns + (index + 1) * byte_ns
                        touched = False
                if increment:
                    addr += 1
        if touched:
            last_pop = end_ns
        self._last_pop_ns = last_pop
        if worst is not None:
            self.chip.report(f"FIFO read {worst:.0f} ns after the previous data read ended; "
                             "the next FIFO or FIFO_STATUS read must wait 5 us (adxl345.md 5.3), "
                             "silicon may return the un-popped entry")
