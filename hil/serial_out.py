"""Where the ground station's stream leaves the bench: a pseudo-terminal or a real serial port.

:func:`open_output` gives a sink with ``write(data) -> int``, ``dropped_bytes`` and
``close()``, and the line that tells a user where to connect (``pty: /dev/pts/4``, or
``serial: /dev/ttyUSB0 115200 8N1``). A pseudo-terminal is :class:`hil.pc_link.PseudoTerminal`
(raw, 115200 baud), closed only once its reader has the last bytes. A real port is opened with
pyserial in the ground UART's own frame settings; any pyserial URL works too
(``rfc2217://host:port``, ``socket://host:port``, ``loop://``).
"""

from __future__ import annotations

import fcntl
import os
import struct
import termios
import time

import serial

from emulator.errors import ConfigError
from emulator.uart import UARTFormat

from .pc_link import open_pty

PARITY = {"N": serial.PARITY_NONE, "E": serial.PARITY_EVEN, "O": serial.PARITY_ODD}
STOP_BITS = {1: serial.STOPBITS_ONE, 1.5: serial.STOPBITS_ONE_POINT_FIVE, 2: serial.STOPBITS_TWO}
# A write that a port cannot take within this time is dropped (and counted) rather than left
# to stall the real-time loop: 0.1 s is ten frames, far more than a free-running port needs.
WRITE_TIMEOUT_S = 0.1


class SerialSink:
    """A pyserial port (device path or URL) in the frame settings ``fmt``; never blocks long."""

    def __init__(self, device: str, fmt: UARTFormat) -> None:
        try:
            self.port = serial.serial_for_url(
                device, baudrate=fmt.baud, bytesize=fmt.data_bits, parity=PARITY[fmt.parity],
                stopbits=STOP_BITS[fmt.stop_bits], write_timeout=WRITE_TIMEOUT_S)
        except (serial.SerialException, ValueError, OSError) as exc:
            raise ConfigError("--serial", device,
                              f"a serial port or pyserial URL this host can open ({exc})") from None
        self.device = device
        self.format = fmt
        self.dropped_bytes = 0

    def write(self, data: bytes) -> int:
        try:
            sent = self.port.write(data) or 0
        except serial.SerialTimeoutException:
            sent = 0
        self.dropped_bytes += len(data) - sent
        return sent

    def close(self) -> None:
        self.port.close()


class PtySink:
    """A :class:`PseudoTerminal` that, on closing, first lets the serial program read the rest.

    Closing the master side hangs the line up: Linux discards what the program has not read,
    and pyserial's ``read`` raises, dropping what that call had gathered so far. So
    :meth:`close` waits while the program is still draining the slave's input queue (its size
    comes from FIONREAD on a probe descriptor of the slave), and once the queue is empty it
    waits ``linger_s`` more, for a read call in progress to return with the last bytes. It stops
    waiting when no byte was read for ``idle_s`` (nobody is reading), or after ``limit_s``.
    """

    def __init__(self) -> None:
        self.pty = open_pty()
        self.slave_path = self.pty.slave_path
        self._probe = os.open(self.slave_path, os.O_RDONLY | os.O_NOCTTY | os.O_NONBLOCK)

    @property
    def dropped_bytes(self) -> int:
        return self.pty.dropped_bytes

    def write(self, data: bytes) -> int:
        return self.pty.write(data)

    def unread_bytes(self) -> int:
        """Bytes sent that the serial program has not read yet."""
        raw = fcntl.ioctl(self._probe, termios.FIONREAD, b"\0\0\0\0")
        return struct.unpack("i", raw)[0]

    def close(self, idle_s: float = 0.2, linger_s: float = 0.5, limit_s: float = 2.0) -> None:
        now = time.monotonic()
        end = now + limit_s
        unread = None
        changed_at = now
        while now < end:
            queued = self.unread_bytes()
            if queued == 0 and unread is not None:  # empty twice: nothing still in transit
                time.sleep(linger_s)
                break
            if queued != unread:
                unread, changed_at = queued, now
            elif now - changed_at >= idle_s:
                break
            time.sleep(0.01)
            now = time.monotonic()
        os.close(self._probe)
        self.pty.close()


def open_output(serial_device: str | None, fmt: UARTFormat) -> tuple[PtySink | SerialSink, str]:
    """A sink for the stream and the line naming it: ``serial_device``, or a new pty if None."""
    if serial_device is None:
        pty = PtySink()
        return pty, f"pty: {pty.slave_path}"
    sink = SerialSink(serial_device, fmt)
    return sink, f"serial: {serial_device} {fmt}"
