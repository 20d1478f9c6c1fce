"""The nRF24L01(+) SPI command front end (nrf24l01.md §1.2-§1.5).

Every frame (CSN low to CSN high) is one command byte and its data bytes. While the command byte
is shifted in, STATUS -- as it was when the frame began -- is shifted out. Register reads and
payload reads shift out LSByte first. What a write or a command does takes effect once its bytes
have been clocked in (at the end of the exchange that carried them); payload writes are taken
when CSN rises; a payload read removes the payload from the RX FIFO when CSN rises. Undocumented
corners follow the reference's recommendations (§1.5): unknown opcodes act as NOP, over-long
reads give 0x00, over-long register writes are ignored, MISO during written data bytes is 0x00.

The chip cannot see the SPI clock, but it sees how long each exchange takes on the virtual clock;
an exchange faster than the part's maximum SCK (10 MHz for the +, 8 MHz for the original, §1.2)
is reported as misuse once.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from . import nrf24l01_regs as r
from .nrf24l01_regs import REGISTER_MASK, STATUS

if TYPE_CHECKING:
    from ..clock import VirtualClock
    from .nrf24l01 import NRF24L01

# the kinds a one-call frame carries out in line (NRF24L01Port.spi_frame) come first, reads
# before writes, so that ``spi_frame`` tells them apart by comparing with ``_LAST_READ`` and
# ``_LAST_FRAME_KIND``
_READ, _READ_PAYLOAD, _WRITE_REG, _WRITE_PAYLOAD, _WIDTH, _ACTIVATE, _IGNORE, _IDLE = range(8)
_LAST_READ, _LAST_FRAME_KIND = _READ_PAYLOAD, _WRITE_PAYLOAD
_READ_KINDS = (_READ, _READ_PAYLOAD, _WIDTH)
_ZEROS_LEN = 64
_ZERO_RUNS = tuple(bytes(n) for n in range(_ZEROS_LEN + 1))  # MISO of n written data bytes
_BYTES = tuple(bytes((value,)) for value in range(256))


def _kind(cmd: int) -> int:
    """How a command byte's frame goes on (§1.3)."""
    if cmd < r.W_REGISTER:
        return _READ
    if cmd < 0x40:
        return _WRITE_REG
    if cmd == r.R_RX_PAYLOAD:
        return _READ_PAYLOAD
    if cmd in (r.W_TX_PAYLOAD, r.W_TX_PAYLOAD_NOACK) or 0xA8 <= cmd <= 0xAF:
        return _WRITE_PAYLOAD
    if cmd == r.R_RX_PL_WID:
        return _WIDTH
    if cmd == r.ACTIVATE:
        return _ACTIVATE
    return _IGNORE


_KIND_OF = tuple(_kind(cmd) for cmd in range(256))


def _zeros(n: int) -> bytes:
    return _ZERO_RUNS[n] if n <= _ZEROS_LEN else bytes(n)


class NRF24L01Port:
    """What the SPI bus talks to: ``bus.attach(cs, radio.port, mode=0)``."""

    __slots__ = ("_cmd", "_fast_reported", "_kind", "_min_byte_ps", "_out", "_pending", "_pos",
                 "_reg", "_values", "_wbuf", "_x_bytes", "_x_start", "chip")

    def __init__(self, chip: NRF24L01) -> None:
        self.chip = chip
        self._values = chip.regs.values  # the register file's own list, never replaced
        self._min_byte_ps = 8 * 10**12 // chip.spi_max_hz
        self._fast_reported = False
        self._kind = _IDLE
        self._cmd = 0
        self._reg = 0
        self._pos = 0
        self._out = b""
        self._wbuf = bytearray()
        self._x_start: int | None = None
        self._x_bytes = 0
        self._pending: tuple | None = None

    # -- bus side ---------------------------------------------------------------------------------
    def spi_select(self) -> None:
        self._kind = _IDLE
        self._x_start = None

    def spi_exchange(self, data: bytes) -> bytes:
        now = self.chip.clock.now_ns
        start = self._x_start
        if start is not None and (now - start) * 1000 + 1000 < self._x_bytes * self._min_byte_ps:
            self._too_fast(now)
        if self._pending is not None:
            self._apply()
        n = len(data)
        self._x_start = now
        self._x_bytes = n
        if not n:
            return b""
        if self._kind == _IDLE:
            status = _BYTES[self._values[r.STATUS]]
            self._begin(data[0])
            if n == 1:
                return status
            return status + self._data(data[1:])
        return self._data(data)

    def spi_deselect(self) -> None:
        start = self._x_start
        if start is not None:
            now = self.chip.clock.now_ns
            if (now - start) * 1000 + 1000 < self._x_bytes * self._min_byte_ps:
                self._too_fast(now)
            self._x_start = None
        if self._pending is not None:
            self._apply()
        kind = self._kind
        if kind == _IDLE:
            return
        self._kind = _IDLE
        if kind == _WRITE_PAYLOAD:
            self.chip.load_payload(self._cmd, bytes(self._wbuf))
        elif kind == _READ_PAYLOAD and self._pos:
            self.chip.pop_rx_payload()

    def spi_frame(self, data: bytes, clock: VirtualClock, start_ns: int, end_ns: int) -> bytes:
        """A whole one-exchange frame in one call (``emulator.spi``): what :meth:`spi_select`,
        :meth:`spi_exchange` at ``start_ns``, the bus's step of ``clock.now_ns`` to ``end_ns``
        and :meth:`spi_deselect` do, for a bus that has checked that no clock event falls due
        before ``end_ns``. An exchange only reads (what it clocks in waits for the next
        exchange or for CSN), so nothing can fall due inside the frame either.

        Register writes and reads, payload writes and payload reads with data bytes -- every
        command a packet needs -- run here in line, in the general path's order; the other
        commands, a chip on another clock, and a frame without data bytes take the three calls.
        The per-frame scratch (``_cmd``, ``_reg``, ``_pos``, ``_out``, ``_wbuf``, ``_x_bytes``)
        is not kept: each frame sets it afresh before reading it. The bus starts a frame only
        while CSN is high, where the port is idle (``_kind`` is ``_IDLE``, ``_x_start`` None, as
        :meth:`spi_deselect` leaves them), and a frame here leaves it so.
        """
        chip = self.chip
        n = len(data)
        kind = _KIND_OF[data[0]] if n > 1 else _IDLE
        if kind > _LAST_FRAME_KIND or clock is not chip.clock or self._pending is not None:
            self.spi_select()
            miso = self.spi_exchange(data)
            clock.now_ns = end_ns
            self.spi_deselect()
            return miso
        cmd = data[0]
        status = _BYTES[self._values[STATUS]]
        if kind <= _LAST_READ:  # the register or the payload, 0x00 past its end
            out = (chip.register_bytes(cmd & REGISTER_MASK) if kind == _READ
                   else chip.rx_head_payload())
            missing = n - 1 - len(out)
            miso = (status + out + _zeros(missing) if missing > 0
                    else status + out[:n - 1] if missing else status + out)
        else:  # MISO is 0x00 during written data bytes
            miso = status + (_ZERO_RUNS[n - 1] if n <= _ZEROS_LEN else bytes(n - 1))
        clock.now_ns = end_ns
        if (end_ns - start_ns) * 1000 + 1000 < n * self._min_byte_ps:
            self._x_start = start_ns
            self._x_bytes = n
            self._too_fast(end_ns)
            self._x_start = None
        if kind == _WRITE_REG:
            chip.write_register_bytes(cmd & REGISTER_MASK, 0, data[1:])
        elif kind == _WRITE_PAYLOAD:
            chip.load_payload(cmd, data[1:])
        elif kind == _READ_PAYLOAD:
            chip.pop_rx_payload()
        return miso

    # -- commands ---------------------------------------------------------------------------------
    def _begin(self, cmd: int) -> None:
        chip = self.chip
        self._cmd = cmd
        self._pos = 0
        kind = self._kind = _KIND_OF[cmd]
        if kind == _READ:
            self._out = chip.register_bytes(cmd & r.REGISTER_MASK)
        elif kind == _WRITE_REG:
            self._reg = cmd & r.REGISTER_MASK
        elif kind == _WRITE_PAYLOAD:
            self._wbuf = bytearray()
        elif kind == _READ_PAYLOAD:
            self._out = chip.rx_head_payload()
        elif kind == _WIDTH:
            self._out = _BYTES[chip.rx_payload_width()]
        elif kind == _IGNORE:
            if cmd == r.FLUSH_TX:
                self._pending = (chip.flush_tx, ())
            elif cmd == r.FLUSH_RX:
                self._pending = (chip.flush_rx, ())
            elif cmd == r.REUSE_TX_PL:
                self._pending = (chip.reuse_tx_payload, ())
            elif cmd != r.NOP:
                chip.report(f"unknown SPI command 0x{cmd:02X} treated as NOP")

    def _data(self, data: bytes) -> bytes:
        kind = self._kind
        n = len(data)
        pos = self._pos
        self._pos = pos + n
        if kind in _READ_KINDS:
            out = self._out[pos:pos + n]
            return out + _zeros(n - len(out)) if len(out) < n else out
        if kind == _WRITE_REG:
            self._pending = (self.chip.write_register_bytes, (self._reg, pos, data))
        elif kind == _WRITE_PAYLOAD:
            self._wbuf += data
        elif kind == _ACTIVATE and pos == 0:
            self._pending = (self.chip.activate, (data[0],))
        return _zeros(n)

    def _apply(self) -> None:
        """Carry out what the previous exchange clocked in (its last bit has arrived now)."""
        action, args = self._pending
        self._pending = None
        action(*args)

    def _too_fast(self, now: int) -> None:
        """The last exchange took less than its bytes need at the maximum SCK (the bus rounds
        each exchange down to whole nanoseconds: one is allowed). Reported once."""
        elapsed_ps = (now - self._x_start) * 1000
        if not self._fast_reported:
            self._fast_reported = True
            limit = f"the {self.chip.spi_max_hz / 1e6:g} MHz maximum of the {self.chip.part}"
            if elapsed_ps <= 0:
                self.chip.report(f"SPI exchange took no time: faster than {limit}")
                return
            hz = 8 * self._x_bytes * 10**12 // elapsed_ps
            self.chip.report(f"SPI clock of about {hz / 1e6:.1f} MHz exceeds {limit}")
