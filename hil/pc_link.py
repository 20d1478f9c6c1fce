"""The PC end of the ground link: decode the ground station's UART stream, count what was lost.

:class:`FrameDecoder` turns an arbitrary byte stream into frames (format in
:mod:`drivers.telemetry` and docs/ground-link.md). It never raises on any input: it looks for
the sync bytes, checks the length, waits for the whole frame, checks the CRC, and on any failure
moves one byte past the false sync and searches again, so a good frame right after garbage or
after a corrupted frame is still found. Every byte fed is accounted for: in a good frame,
skipped, or (at :meth:`FrameDecoder.flush`) truncated. :class:`SequenceTracker` counts gaps in
16-bit sequence numbers across the wrap; the decoder applies it to the frame numbers (losses on
the serial line), :class:`TelemetryMonitor` also to the UAV's telemetry numbers (losses on the
air). :func:`read_port` reads any pyserial port; :func:`open_pty` makes a pseudo-terminal whose
path any serial program can open.
"""

from __future__ import annotations

import contextlib
import errno
import os
import termios
import tty
from collections.abc import Iterator
from typing import NamedTuple, Protocol

from drivers.telemetry import (
    FRAME_CRC,
    FRAME_HEADER,
    FRAME_OVERHEAD,
    FRAME_SYNC,
    MAX_FRAME_PAYLOAD,
    SEQ_MODULUS,
    Telemetry,
    frame_crc,
    unpack_telemetry,
)
from emulator.errors import ConfigError
from emulator.uart import UART

_HEADER = FRAME_HEADER.size
_CRC_SIZE = FRAME_CRC.size
_FIRST_SYNC = FRAME_SYNC[0]
_BYTES_LIKE = (bytes, bytearray, memoryview)
# a named tuple built from its fields' tuple in C (its own constructor is a Python function)
_new_tuple = tuple.__new__


class Frame(NamedTuple):
    """One good UART frame: the ground station's frame number and the payload it carried
    (immutable: a named tuple, one is made per frame)."""

    seq: int
    payload: bytes


class SequenceTracker:
    """Losses, duplicates and restarts in a stream of sequence numbers modulo ``modulus``.

    A step forward of d (mod m) counts d - 1 lost; 0 is a duplicate; a step of more than m / 2
    is read as going backwards, i.e. the sender restarted its count (links here never reorder),
    and counting resumes from there. More than m / 2 consecutive losses cannot be told apart
    from a restart.
    """

    __slots__ = ("duplicates", "last", "lost", "modulus", "received", "restarts")

    def __init__(self, modulus: int = SEQ_MODULUS) -> None:
        if not isinstance(modulus, int) or modulus < 2:
            raise ConfigError("modulus", modulus, "an integer >= 2")
        self.modulus = modulus
        self.last: int | None = None
        self.received = 0
        self.lost = 0
        self.duplicates = 0
        self.restarts = 0

    def update(self, seq: int) -> int:
        """Record ``seq``; returns how many numbers were lost just before it."""
        self.received += 1
        last = self.last
        if last is None:
            self.last = seq
            return 0
        step = (seq - last) % self.modulus
        if step == 0:
            self.duplicates += 1
            return 0
        self.last = seq
        if step > self.modulus // 2:
            self.restarts += 1
            return 0
        self.lost += step - 1
        return step - 1

    @property
    def loss_ratio(self) -> float:
        """Lost / (lost + distinct received); 0 before anything arrived."""
        expected = self.lost + self.received - self.duplicates
        return self.lost / expected if expected else 0.0


class FrameDecoder:
    """Streaming decoder of ground-station frames (see the module docstring).

    Counters: ``frames`` good frames (``frame_bytes`` their bytes); ``corrupt`` headers whose
    CRC failed; ``bad_length`` sync bytes followed by a length above ``max_payload``;
    ``unfinished`` headers whose frame the stream ended before; ``skipped_bytes`` and
    ``truncated_bytes`` bytes outside good frames; ``sequence`` the frame-number losses.
    """

    def __init__(self, max_payload: int = MAX_FRAME_PAYLOAD) -> None:
        if not isinstance(max_payload, int) or not 0 <= max_payload <= 255:
            raise ConfigError("max_payload", max_payload, "an integer from 0 to 255")
        self.max_payload = max_payload
        self._buf = bytearray()
        self.frames = 0
        self.frame_bytes = 0
        self.corrupt = 0
        self.bad_length = 0
        self.unfinished = 0
        self.skipped_bytes = 0
        self.truncated_bytes = 0
        self.sequence = SequenceTracker()

    @property
    def pending_bytes(self) -> int:
        """Bytes held back until the rest of a possible frame arrives."""
        return len(self._buf)

    def feed(self, data: bytes | bytearray | memoryview) -> list[Frame]:
        """Add received bytes; returns the frames they completed, in order."""
        if not isinstance(data, _BYTES_LIKE):
            raise ConfigError("data", type(data).__name__, "bytes, bytearray or memoryview")
        if not data and not self._buf:
            return []  # nothing held back and nothing new: no frame can complete
        self._buf += data
        return self._scan(final=False)

    def flush(self) -> list[Frame]:
        """End of the stream: settle what is held back (an unfinished frame counts as broken)."""
        frames = self._scan(final=True)
        self.truncated_bytes += len(self._buf)
        self._buf.clear()
        return frames

    def _scan(self, final: bool) -> list[Frame]:
        buf = self._buf
        size = len(buf)
        frames: list[Frame] = []
        max_payload = self.max_payload
        sequence = self.sequence
        pos = 0
        skipped = 0
        good_bytes = 0
        while pos < size:  # (from the end of the buffer the search finds nothing to skip)
            start = buf.find(FRAME_SYNC, pos)
            if start < 0:
                keep = size - 1 if buf[-1] == _FIRST_SYNC else size
                skipped += keep - pos
                pos = keep
                break
            skipped += start - pos
            pos = start
            if size - start < _HEADER:
                break
            length = buf[start + 2]
            if length > max_payload:
                self.bad_length += 1
                skipped += 1
                pos = start + 1
                continue
            end = start + length + FRAME_OVERHEAD
            if end > size:
                if not final:
                    break
                self.unfinished += 1
                skipped += 1
                pos = start + 1
                continue
            body_end = end - _CRC_SIZE
            if frame_crc(buf[start + 2:body_end]) != FRAME_CRC.unpack_from(buf, body_end)[0]:
                self.corrupt += 1
                skipped += 1
                pos = start + 1
                continue
            seq = FRAME_HEADER.unpack_from(buf, start)[2]
            frames.append(_new_tuple(Frame, (seq, bytes(buf[start + _HEADER:body_end]))))
            sequence.update(seq)
            good_bytes += end - start
            pos = end
        if skipped:
            self.skipped_bytes += skipped
        if frames:
            self.frames += len(frames)
            self.frame_bytes += good_bytes
        if pos == size:
            buf.clear()
        else:
            del buf[:pos]
        return frames


class TelemetryMonitor:
    """Frames to telemetry, counting losses on the serial line and on the air separately."""

    def __init__(self) -> None:
        self.decoder = FrameDecoder()
        self.air = SequenceTracker()
        self.bad_payloads = 0

    def decode(self, frames: list[Frame]) -> list[Telemetry]:
        """Telemetry samples of ``frames`` (a payload that is not telemetry is counted)."""
        samples = []
        air = self.air
        for _, payload in frames:
            try:
                sample = unpack_telemetry(payload)
            except ValueError:
                self.bad_payloads += 1
                continue
            air.update(sample.seq)
            samples.append(sample)
        return samples

    def feed(self, data: bytes | bytearray | memoryview) -> list[Telemetry]:
        return self.decode(self.decoder.feed(data))

    def flush(self) -> list[Telemetry]:
        return self.decode(self.decoder.flush())


class SerialPort(Protocol):
    """What :func:`read_port` needs of a pyserial port."""

    @property
    def in_waiting(self) -> int: ...

    def read(self, size: int = 1) -> bytes: ...


def read_port(port: SerialPort, decoder: FrameDecoder | None = None, *,
              stop_when_idle: bool = True) -> Iterator[Frame]:
    """Frames from ``port`` as they arrive.

    A read that returns nothing (the port's timeout passed without a byte) ends the stream when
    ``stop_when_idle``: the decoder is flushed and the iteration stops. Otherwise reading goes on.
    """
    decoder = decoder if decoder is not None else FrameDecoder()
    while True:
        data = port.read(max(1, port.in_waiting))
        if data:
            yield from decoder.feed(data)
        elif stop_when_idle:
            yield from decoder.flush()
            return


class PseudoTerminal:
    """A pseudo-terminal pair: the emulator writes the master, a serial program opens the path.

    The slave side is set raw (8 data bits, no echo, no line editing or newline translation) at
    115200 baud and kept open here, so its settings hold before any client opens the path and
    the master never sees a hang-up between clients. Writes never block: bytes that do not fit
    the kernel's buffer (no program reading) are dropped and counted, as a serial line would
    lose them.
    """

    def __init__(self) -> None:
        self.master_fd, self._slave_fd = os.openpty()
        tty.setraw(self._slave_fd)
        attributes = termios.tcgetattr(self._slave_fd)
        attributes[4] = attributes[5] = termios.B115200
        termios.tcsetattr(self._slave_fd, termios.TCSANOW, attributes)
        os.set_blocking(self.master_fd, False)
        self.slave_path = os.ttyname(self._slave_fd)
        self.dropped_bytes = 0

    def write(self, data: bytes) -> int:
        """Send ``data`` towards the serial program; returns the number of bytes accepted."""
        view = memoryview(data)
        sent = 0
        while sent < len(view):
            try:
                sent += os.write(self.master_fd, view[sent:])
            except BlockingIOError:
                break
        self.dropped_bytes += len(view) - sent
        return sent

    def read(self, size: int = 4096) -> bytes:
        """Bytes the serial program wrote (empty when there are none)."""
        try:
            return os.read(self.master_fd, size)
        except BlockingIOError:
            return b""
        except OSError as error:
            if error.errno == errno.EIO:
                return b""
            raise

    def close(self) -> None:
        for fd in (self.master_fd, self._slave_fd):
            with contextlib.suppress(OSError):
                os.close(fd)

    def __enter__(self) -> PseudoTerminal:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def open_pty() -> PseudoTerminal:
    """A new raw pseudo-terminal; ``slave_path`` is what a serial program opens (Linux, macOS)."""
    return PseudoTerminal()


def forward_uart(uart: UART, pty: PseudoTerminal) -> None:
    """Pass every byte that arrives at ``uart`` (the PC's end of the line) on to ``pty``."""
    uart.on_receive(lambda port: pty.write(port.read()))
