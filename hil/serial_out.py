"""Where the ground station's stream leaves the bench: a pseudo-terminal or a real serial port.

:func:`open_output` gives a sink with ``write(data) -> int``, ``dropped_bytes`` and
``close()``, and the line that tells a user where to connect (``pty: /dev/pts/4``, or
``serial: /dev/ttyUSB0 115200 8N1``). A pseudo-terminal is :class:`hil.pc_link.PseudoTerminal`
(raw, 115200 baud). A real port is opened with pyserial in the ground UART's own frame settings;
any pyserial URL works too (``rfc2217://host:port``, ``socket://host:port``, ``loop://``).
"""

from __future__ import annotations

import serial

from emulator.errors import ConfigError
from emulator.uart import UARTFormat

from .pc_link import PseudoTerminal, open_pty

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


def open_output(serial_device: str | None, fmt: UARTFormat) -> tuple[PseudoTerminal | SerialSink,
                                                                      str]:
    """A sink for the stream and the line naming it: ``serial_device``, or a new pty if None."""
    if serial_device is None:
        pty = open_pty()
        return pty, f"pty: {pty.slave_path}"
    sink = SerialSink(serial_device, fmt)
    return sink, f"serial: {serial_device} {fmt}"
