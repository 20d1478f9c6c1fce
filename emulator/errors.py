"""Errors and misuse reports shared by every layer of the emulator.

Two kinds of wrong use are kept apart, as on a real bench:

* API or configuration misuse (an unknown pin name, an impossible bus rate) raises
  :class:`ConfigError`, whose message names the argument, the bad value and what is allowed.
* Hardware misuse (a write to a read-only register, a read of an absent address) behaves as the
  silicon would -- the write is ignored, the address is NACKed -- and is recorded in a
  :class:`MisuseLog`, which can also emit a :class:`HardwareMisuseWarning`.
"""

from __future__ import annotations

import errno
import warnings
from dataclasses import dataclass, field


class ConfigError(ValueError):
    """A configuration or API argument is not allowed.

    The message reads ``<argument>=<value!r> is not allowed: <allowed>``.
    """

    def __init__(self, argument: str, value: object, allowed: str) -> None:
        self.argument = argument
        self.value = value
        self.allowed = allowed
        super().__init__(f"{argument}={value!r} is not allowed: {allowed}")


class NackError(OSError):
    """An IIC byte or address was not acknowledged.

    It is an :class:`OSError` with errno EREMOTEIO (121), exactly what Linux's i2c-dev raises, so
    drivers written for either catch the same exception.
    """

    def __init__(self, address: int, phase: str) -> None:
        self.address = address
        self.phase = phase
        super().__init__(errno.EREMOTEIO, f"no ACK from 0x{address:02X} ({phase})")


class HardwareMisuseWarning(UserWarning):
    """The emulated hardware was used in a way the datasheet does not allow."""


@dataclass(frozen=True)
class MisuseRecord:
    """One recorded hardware misuse: when, where, and what."""

    time_ns: int
    source: str
    message: str


@dataclass
class MisuseLog:
    """Collects hardware misuse of one rig. ``warn=True`` also emits warnings."""

    warn: bool = False
    records: list[MisuseRecord] = field(default_factory=list)

    def report(self, time_ns: int, source: str, message: str) -> None:
        self.records.append(MisuseRecord(time_ns, source, message))
        if self.warn:
            warnings.warn(f"{source}: {message}", HardwareMisuseWarning, stacklevel=3)

    def messages(self) -> list[str]:
        return [f"{r.source}: {r.message}" for r in self.records]

    def clear(self) -> None:
        self.records.clear()


def check_choice(argument: str, value: object, allowed: tuple | list | set | dict) -> None:
    """Raise :class:`ConfigError` unless ``value`` is one of ``allowed``."""
    if value not in allowed:
        items = sorted(allowed) if isinstance(allowed, set) else allowed
        shown = ", ".join(repr(a) for a in items)
        raise ConfigError(argument, value, f"one of {shown}")


def check_range(argument: str, value: float, low: float, high: float, unit: str = "") -> None:
    """Raise :class:`ConfigError` unless ``low <= value <= high`` (and it is a real number)."""
    ok = isinstance(value, int | float) and not isinstance(value, bool) and low <= value <= high
    if not ok:
        u = f" {unit}" if unit else ""
        raise ConfigError(argument, value, f"a number from {low}{u} to {high}{u}")
