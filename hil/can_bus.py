"""Where CAN frames go: a python-can bus named ``INTERFACE:CHANNEL``, and a log file.

``open_can_bus("virtual:uavhil")`` opens python-can's in-process virtual bus (the default: every
bus opened on the same channel in this process hears the frames), ``"socketcan:can0"`` a Linux
SocketCAN interface, and so on for every interface python-can knows. On the virtual interface
frames keep the timestamp the sender gave them, so listeners see virtual time.

:class:`CANLog` writes every frame it is given with python-can's own writers, the format chosen
by the file's extension; the timestamps are whatever the frames carry (virtual time here).
"""

from __future__ import annotations

import pathlib
from dataclasses import dataclass
from types import TracebackType

import can

from emulator.errors import ConfigError

DEFAULT_CAN_SPEC = "virtual:uavhil"
LOG_FORMATS = {
    ".asc": "Vector ASCII",
    ".blf": "Vector binary logging format",
    ".log": "Linux can-utils candump log",
    ".csv": "python-can CSV",
}


@dataclass(frozen=True)
class CANSpec:
    """A python-can interface name and the channel to open on it."""

    interface: str
    channel: str

    def __str__(self) -> str:
        return f"{self.interface}:{self.channel}"


def _interfaces() -> str:
    return ", ".join(sorted(can.VALID_INTERFACES))


def parse_can_spec(spec: str, option: str = "--can") -> CANSpec:
    """Split ``INTERFACE:CHANNEL`` at its first colon (channels may hold colons themselves)."""
    allowed = (f"INTERFACE:CHANNEL, e.g. {DEFAULT_CAN_SPEC} or socketcan:can0, with INTERFACE "
               f"one of python-can's interfaces: {_interfaces()}")
    if not isinstance(spec, str) or ":" not in spec:
        raise ConfigError(option, spec, allowed)
    interface, channel = spec.split(":", 1)
    interface = interface.strip().lower()
    channel = channel.strip()
    if interface not in can.VALID_INTERFACES or not channel:
        raise ConfigError(option, spec, allowed)
    return CANSpec(interface, channel)


def open_can_bus(spec: str = DEFAULT_CAN_SPEC, *, bitrate: int | None = None,
                 option: str = "--can") -> can.BusABC:
    """Open the python-can bus ``spec`` names; ``bitrate`` for interfaces that set it.

    A malformed ``spec`` or an unknown interface raises :class:`ConfigError` naming ``option``;
    so does an interface this host cannot open (no such device, driver missing), with the
    reason python-can gave.
    """
    parsed = parse_can_spec(spec, option)
    kwargs: dict[str, object] = {}
    if bitrate is not None:
        if not isinstance(bitrate, int) or isinstance(bitrate, bool) or bitrate <= 0:
            raise ConfigError("bitrate", bitrate, "a positive integer in bit/s, e.g. 1000000")
        kwargs["bitrate"] = bitrate
    if parsed.interface == "virtual":
        kwargs["preserve_timestamps"] = True
    try:
        return can.Bus(interface=parsed.interface, channel=parsed.channel, **kwargs)
    except Exception as exc:  # third-party drivers fail in their own ways (NameError included)
        raise ConfigError(option, spec, f"a CAN interface this host can open ({parsed} could "
                                        f"not be opened: {exc})") from exc


class CANLog:
    """A CAN log file in the format its extension names (.asc, .blf, .log, .csv).

    ``write(msg)`` records one frame with the timestamp it carries; ``close()`` (or leaving a
    ``with`` block) finishes the file, which python-can's ``LogReader`` then reads back.
    """

    def __init__(self, path: str | pathlib.Path, option: str = "--can-log") -> None:
        self.path = pathlib.Path(path)
        suffix = self.path.suffix.lower()
        if suffix not in LOG_FORMATS:
            shown = ", ".join(f"{ext} ({name})" for ext, name in LOG_FORMATS.items())
            raise ConfigError(option, str(path), f"a file name ending in one of {shown}")
        try:
            self._writer = can.Logger(self.path)
        except OSError as exc:
            raise ConfigError(option, str(path), f"a file that can be written ({exc})") from exc
        self.frames = 0

    def write(self, msg: can.Message) -> None:
        self._writer.on_message_received(msg)
        self.frames += 1

    def close(self) -> None:
        self._writer.stop()

    def __enter__(self) -> CANLog:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()
