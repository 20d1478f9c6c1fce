"""The faults installed on a rig, in one place, so a report can account for every one."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

from ..errors import ConfigError
from .base import FAULT_KINDS, Fault


class FaultRegistry:
    """Installed faults by name; ``summary()`` is what a report lists."""

    def __init__(self) -> None:
        self._faults: dict[str, Fault] = {}

    def add(self, fault: Fault) -> Fault:
        if not isinstance(fault, Fault):
            raise ConfigError("fault", fault, "an emulator.faults Fault")
        if fault.name in self._faults:
            raise ConfigError("name", fault.name, "a fault name not yet used in this registry")
        self._faults[fault.name] = fault
        return fault

    def __iter__(self) -> Iterator[Fault]:
        return iter(self._faults.values())

    def __len__(self) -> int:
        return len(self._faults)

    def __getitem__(self, name: str) -> Fault:
        try:
            return self._faults[name]
        except KeyError:
            raise ConfigError("name", name, "one of the registered faults: "
                              + ", ".join(self._faults)) from None

    def __contains__(self, name: object) -> bool:
        return name in self._faults

    def of_kind(self, kind: str) -> list[Fault]:
        if kind not in FAULT_KINDS:
            raise ConfigError("kind", kind, "one of " + ", ".join(sorted(FAULT_KINDS)))
        return [f for f in self._faults.values() if f.kind == kind]

    @property
    def injected(self) -> dict[str, int]:
        """Injection count of each fault, by name."""
        return {name: f.injected for name, f in self._faults.items()}

    @property
    def total_injected(self) -> int:
        return sum(f.injected for f in self._faults.values())

    def summary(self) -> list[dict[str, Any]]:
        """Every fault's description (kind, target, timing, parameters, injected)."""
        return [f.describe() for f in self._faults.values()]

    def remove_all(self) -> None:
        """Take every fault off its hardware (they stay listed, with their counts)."""
        for fault in self._faults.values():
            if fault.installed:
                fault.remove()
