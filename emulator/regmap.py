"""Registers declared as data, and the register file that enforces them.

A chip's register map is a tuple of :class:`Register` entries, written like its datasheet table:
address, name, reset value, access, writable bits, write-1-to-clear bits, clear-on-read bits and
the datasheet section. :class:`RegisterFile` holds the values and applies those rules to every
read and write; side effects are methods of the owning chip named after the register
(``on_read_<name>`` returning the value read, ``on_write_<name>(old, new)`` after a write), found
once when the file is built. The same declarations generate the docs' coverage tables and drive
the property tests.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass
from enum import StrEnum
from typing import Any

from .errors import ConfigError, MisuseLog


class Access(StrEnum):
    """How a register answers reads and writes."""

    RO = "R"
    RW = "R/W"
    WO = "W"
    W1C = "R/W1C"
    RSVD = "reserved"


@dataclass(frozen=True)
class Register:
    """One register of a chip's map (one byte wide unless ``width`` says otherwise)."""

    addr: int
    name: str
    reset: int = 0
    access: Access = Access.RW
    writable: int | None = None
    w1c: int = 0
    clear_on_read: int = 0
    width: int = 1
    section: str = ""
    description: str = ""

    @property
    def mask(self) -> int:
        """Bits a write changes (besides write-1-to-clear bits)."""
        if self.writable is not None:
            return self.writable
        full = (1 << (8 * self.width)) - 1
        return full if self.access in (Access.RW, Access.WO) else 0

    @property
    def read_only(self) -> bool:
        return self.mask == 0 and self.w1c == 0

    @property
    def key(self) -> str:
        return self.name.lower()


class RegisterMap:
    """The declared registers of one chip, addressable by address and by name."""

    def __init__(self, chip: str, registers: Iterable[Register], size: int,
                 reserved_value: int = 0x00) -> None:
        self.chip = chip
        self.registers = tuple(sorted(registers, key=lambda r: r.addr))
        self.size = size
        self.reserved_value = reserved_value
        self.by_addr: list[Register | None] = [None] * size
        self.by_name: dict[str, Register] = {}
        for reg in self.registers:
            if not 0 <= reg.addr < size:
                raise ValueError(f"{chip}: {reg.name} at 0x{reg.addr:02X} outside the map")
            if self.by_addr[reg.addr] is not None:
                raise ValueError(f"{chip}: two registers at 0x{reg.addr:02X}")
            if reg.name in self.by_name:
                raise ValueError(f"{chip}: register name {reg.name} declared twice")
            full = (1 << (8 * reg.width)) - 1
            if reg.reset & ~full or reg.mask & ~full or reg.w1c & ~full:
                raise ValueError(f"{chip}: {reg.name} reset or masks wider than the register")
            self.by_addr[reg.addr] = reg
            self.by_name[reg.name] = reg

    def __getitem__(self, name: str) -> Register:
        try:
            return self.by_name[name]
        except KeyError:
            raise ConfigError("register", name,
                              f"a register of the {self.chip}: {', '.join(self.by_name)}") from None

    def __iter__(self):
        return iter(self.registers)

    def __len__(self) -> int:
        return len(self.registers)

    def addr(self, name: str) -> int:
        return self[name].addr

    def markdown_table(self, collapse_reserved: bool = False) -> str:
        """The map as a Markdown table (address, name, access, reset, writable, section).

        ``collapse_reserved`` shows each run of consecutive reserved registers as one row.
        """
        rows = ["| addr | name | access | reset | writable | W1C | clear on read | section |",
                "| --- | --- | --- | --- | --- | --- | --- | --- |"]
        registers = list(self.registers)
        while registers:
            r = registers.pop(0)
            if collapse_reserved and r.access is Access.RSVD:
                last = r
                while (registers and registers[0].access is Access.RSVD
                       and registers[0].addr == last.addr + last.width):
                    last = registers.pop(0)
                if last is not r:
                    rows.append(f"| 0x{r.addr:02X}-0x{last.addr:02X} | reserved | "
                                f"{r.access.value} | - | - | - | - | {r.section} |")
                    continue
            digits = 2 * r.width
            rows.append(
                f"| 0x{r.addr:02X} | {r.name} | {r.access.value} | 0x{r.reset:0{digits}X} | "
                f"0x{r.mask:0{digits}X} | 0x{r.w1c:02X} | 0x{r.clear_on_read:02X} | {r.section} |")
        return "\n".join(rows)


class RegisterFile:
    """Register values of one chip instance, with the map's access rules applied."""

    def __init__(self, regmap: RegisterMap, owner: Any = None, misuse: MisuseLog | None = None,
                 source: str = "", now: Callable[[], int] | None = None) -> None:
        self.map = regmap
        self.misuse = misuse or MisuseLog()
        self.source = source or regmap.chip
        self._now = now or (lambda: 0)
        size = regmap.size
        self.values: list[int] = [0] * size
        self._read_hooks: list[Callable[[], int] | None] = [None] * size
        self._write_hooks: list[Callable[[int, int], None] | None] = [None] * size
        self._masks = [0] * size
        self._w1c = [0] * size
        self._cor = [0] * size
        self._kind: list[int] = [0] * size  # 0 reserved, 1 readable, 2 write-only
        for reg in regmap.registers:
            a = reg.addr
            self._masks[a] = reg.mask
            self._w1c[a] = reg.w1c
            self._cor[a] = reg.clear_on_read
            self._kind[a] = 0 if reg.access is Access.RSVD else 2 if reg.access is Access.WO else 1
            if owner is not None:
                self._read_hooks[a] = getattr(owner, f"on_read_{reg.key}", None)
                self._write_hooks[a] = getattr(owner, f"on_write_{reg.key}", None)
        self.reset()

    def reset(self) -> None:
        """Every register to its reset value (no side effects run)."""
        values = self.values
        for i in range(len(values)):
            values[i] = 0
        for reg in self.map.registers:
            values[reg.addr] = reg.reset

    def read(self, addr: int) -> int:
        """A bus read of ``addr``: hooks and clear-on-read applied."""
        kind = self._kind[addr] if 0 <= addr < self.map.size else 0
        if kind != 1:
            return self.map.reserved_value if kind == 0 else 0
        hook = self._read_hooks[addr]
        value = hook() if hook is not None else self.values[addr]
        cor = self._cor[addr]
        if cor:
            self.values[addr] &= ~cor
        return value

    def write(self, addr: int, value: int) -> None:
        """A bus write of ``value`` to ``addr``: masks, W1C and hooks applied."""
        if not 0 <= addr < self.map.size or self._kind[addr] == 0:
            self.misuse.report(self._now(), self.source,
                               f"write 0x{value:02X} to reserved address 0x{addr:02X} ignored")
            return
        mask = self._masks[addr]
        w1c = self._w1c[addr]
        if not mask and not w1c:
            self.misuse.report(self._now(), self.source,
                               f"write 0x{value:02X} to read-only {self.map.by_addr[addr].name} "
                               "ignored")
            return
        old = self.values[addr]
        new = ((old & ~mask) | (value & mask)) & ~(value & w1c)
        self.values[addr] = new
        hook = self._write_hooks[addr]
        if hook is not None:
            hook(old, new)

    def peek(self, addr: int) -> int:
        """The stored value, without side effects."""
        return self.values[addr]

    def poke(self, addr: int, value: int) -> None:
        """Store a value directly (for the chip's own state changes), without rules or hooks."""
        self.values[addr] = value

    def __getitem__(self, name: str) -> int:
        return self.values[self.map[name].addr]

    def __setitem__(self, name: str, value: int) -> None:
        self.values[self.map[name].addr] = value
