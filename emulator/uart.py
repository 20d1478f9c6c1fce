"""UART: asynchronous serial with real byte times on the virtual clock.

Each byte occupies the line for (1 start + data + parity + stop) bits at the baud rate, one after
another. Transmission is lazy: :meth:`UART.write` queues the bytes with their completion times, and
the receiving side sees each byte once virtual time has passed its last stop bit. A receiver with
a bounded FIFO that is not read in time loses the newest bytes and counts an overrun, as a UART's
ORE flag does. Two ends whose frame settings differ cannot decode each other: every byte becomes
a framing error, counted and reported. Line faults (:mod:`emulator.faults.uart`) sit in a
receiving port's ``rx_faults`` and see each written chunk as (index, byte) pairs before it is
queued.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from functools import cached_property
from typing import Protocol

from .clock import VirtualClock
from .errors import ConfigError, MisuseLog, check_choice


@dataclass(frozen=True)
class UARTFormat:
    """Frame settings: baud, data bits, parity ('N', 'E', 'O') and stop bits (1, 1.5, 2)."""

    baud: int = 115_200
    data_bits: int = 8
    parity: str = "N"
    stop_bits: float = 1

    def __post_init__(self) -> None:
        if not isinstance(self.baud, int) or not 50 <= self.baud <= 12_000_000:
            raise ConfigError("baud", self.baud, "an integer from 50 to 12000000")
        check_choice("data_bits", self.data_bits, (5, 6, 7, 8, 9))
        check_choice("parity", self.parity, ("N", "E", "O"))
        check_choice("stop_bits", self.stop_bits, (1, 1.5, 2))

    @property
    def frame_bits(self) -> float:
        return 1 + self.data_bits + (self.parity != "N") + self.stop_bits

    @cached_property
    def byte_ps(self) -> int:
        """One byte's time on the line, in picoseconds (worked out once per format)."""
        return round(self.frame_bits * 10**12 / self.baud)

    def __str__(self) -> str:
        stop = int(self.stop_bits) if self.stop_bits != 1.5 else 1.5
        return f"{self.baud} {self.data_bits}{self.parity}{stop}"


class UARTLineFault(Protocol):
    """A fault on the line into a port: it may drop, change or mark the arriving bytes."""

    def on_receive(self, uart: UART, start_ps: int, step_ps: int,
                   arriving: list[tuple[int, int]]) -> list[tuple[int, int]]:
        """``arriving`` holds (position in the chunk, byte); byte i ends at
        ``start_ps + (i + 1) * step_ps``. Return what reaches the receiver."""


class UART:
    """One UART port. Connect two with :meth:`connect`; bytes written on one arrive at the other."""

    def __init__(self, clock: VirtualClock, name: str = "uart", fmt: UARTFormat | None = None,
                 rx_fifo_size: int | None = None, misuse: MisuseLog | None = None) -> None:
        if rx_fifo_size is not None and (not isinstance(rx_fifo_size, int) or rx_fifo_size < 1):
            raise ConfigError("rx_fifo_size", rx_fifo_size, "None (unbounded) or an integer >= 1")
        self.clock = clock
        self.name = name
        self.format = fmt or UARTFormat()
        self.rx_fifo_size = rx_fifo_size
        self.misuse = misuse or MisuseLog()
        self.peer: UART | None = None
        self._line_free_ps = 0
        # chunks on their way in: [end of the first byte (ps), byte time (ps), bytes, how many
        # of them have been collected]; byte i of a chunk is complete at end + i * byte time
        self._incoming: deque[list] = deque()
        self._rx = bytearray()
        self.bytes_sent = 0
        self.bytes_received = 0
        self.overruns = 0
        self.framing_errors = 0
        self._listeners: list[Callable[[UART], None]] = []
        self.rx_faults: list[UARTLineFault] | None = None

    def connect(self, peer: UART) -> None:
        """Cross-connect TX and RX of two ports."""
        self.peer = peer
        peer.peer = self

    def configure(self, fmt: UARTFormat) -> None:
        self.format = fmt

    def add_rx_fault(self, fault: UARTLineFault) -> None:
        self.rx_faults = [*(self.rx_faults or ()), fault]

    def remove_rx_fault(self, fault: UARTLineFault) -> None:
        remaining = [f for f in self.rx_faults or () if f is not fault]
        self.rx_faults = remaining or None

    # -- transmit -------------------------------------------------------------------------------
    def write(self, data: bytes) -> int:
        """Queue ``data`` for transmission; returns the number of bytes queued."""
        if type(data) is not bytes:
            data = bytes(data)
        count = len(data)
        if not count:
            return 0
        now_ps = self.clock.now_ns * 1000
        free_ps = self._line_free_ps
        start = now_ps if now_ps > free_ps else free_ps
        step = self.format.byte_ps
        self._line_free_ps = start + step * count
        self.bytes_sent += count
        peer = self.peer
        if peer is not None:
            peer._arrive(self, start, step, data)
        return count

    @property
    def tx_done_ns(self) -> int:
        """When the last queued byte has left the line."""
        return -(-self._line_free_ps // 1000)

    def flush(self) -> None:
        """Wait (advance the clock) until every queued byte has been sent."""
        if self.tx_done_ns > self.clock.now_ns:
            self.clock.advance_to(self.tx_done_ns)

    # -- receive --------------------------------------------------------------------------------
    def _arrive(self, sender: UART, start_ps: int, step_ps: int, data: bytes) -> None:
        if sender.format is not self.format and sender.format != self.format:
            self.framing_errors += len(data)
            self.misuse.report(self.clock.now_ns, self.name,
                               f"{len(data)} byte(s) at {sender.format} on a port set to "
                               f"{self.format}: framing errors")
            return
        incoming = self._incoming
        if self.rx_faults is None:
            incoming.append([start_ps + step_ps, step_ps, data, 0])
        else:  # what the faults let through, byte by byte
            arriving: Iterable[tuple[int, int]] = enumerate(data)
            for fault in self.rx_faults:
                arriving = fault.on_receive(self, start_ps, step_ps, list(arriving))
            for i, byte in arriving:
                incoming.append([start_ps + (i + 1) * step_ps, step_ps, bytes((byte,)), 0])
        if self._listeners:
            done_ns = -(-(start_ps + len(data) * step_ps) // 1000)
            self.clock.call_at(max(done_ns, self.clock.now_ns), self._notify)

    def _notify(self) -> None:
        for listener in tuple(self._listeners):
            listener(self)

    def on_receive(self, listener: Callable[[UART], None]) -> None:
        """Call ``listener(uart)`` when a written chunk has completely arrived."""
        self._listeners.append(listener)

    def _collect(self) -> None:
        incoming = self._incoming
        if not incoming:
            return
        now_ps = self.clock.now_ns * 1000
        rx = self._rx
        limit = self.rx_fifo_size
        while incoming:
            chunk = incoming[0]
            first_end_ps, step_ps, data, done = chunk
            if now_ps < first_end_ps + done * step_ps:
                return  # its next byte is still on the line
            complete = (now_ps - first_end_ps) // step_ps + 1
            if complete > len(data):
                complete = len(data)
            new = data[done:complete]
            if limit is not None and len(rx) + len(new) > limit:  # the FIFO fills up: ORE
                room = max(0, limit - len(rx))
                self.overruns += len(new) - room
                new = new[:room]
            rx += new
            self.bytes_received += len(new)
            if complete < len(data):
                chunk[3] = complete
                return
            incoming.popleft()

    @property
    def in_waiting(self) -> int:
        """Bytes received and not yet read."""
        self._collect()
        return len(self._rx)

    def read(self, size: int = -1) -> bytes:
        """Return up to ``size`` received bytes (all with -1) without waiting."""
        self._collect()
        rx = self._rx
        if size < 0 or size >= len(rx):
            out = bytes(rx)
            rx.clear()
            return out
        out = bytes(rx[:size])
        del rx[:size]
        return out
