"""What every emulated chip shares: a register file, lazy time, and its bus front ends.

A chip brings itself up to the current virtual time on each access (:meth:`RegisterChip.sync`
calls :meth:`RegisterChip._advance` with the time span since the last access), so no event per
sample is needed. Most accesses come between two samples: a chip that knows when its state next
changes says so in ``_quiet_until_ns``, and sync does not call ``_advance`` for a span that ends
before then (it would change nothing). The protocol front ends are separate from the register file:
:class:`I2CRegisterPort` implements the IIC sub-address pointer, :class:`SPIRegisterPort` the
"R/W bit 7, multi-byte bit 6" command byte shared by the ADXL345 and the L3G4200D. Chip-specific
pointer rules are methods of the chip (:meth:`i2c_subaddress`, :meth:`next_address`,
:meth:`read_block`), and :meth:`end_access` marks the end of each IIC transaction or SPI frame.

Faults (:mod:`emulator.faults.sensor`) reach a chip through ``time_filter`` (when set, it gets
each synced span instead of :meth:`RegisterChip._advance` and hands the chip back the parts it
lets through, and :meth:`RegisterChip._drop_samples` the parts in which the chip makes no data),
``responding``, and the input source of a :class:`SensorChip`.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass
from itertools import islice
from operator import length_hint
from typing import ClassVar

import numpy as np

from ..clock import VirtualClock
from ..errors import ConfigError, MisuseLog
from ..regmap import RegisterFile, RegisterMap
from ..world import WorldInput

Vector = tuple[float, float, float]
InputSource = Callable[[int], Vector]
ONE_BYTE = tuple(bytes((value,)) for value in range(256))  # a one-register read's result, made once


def check_rng(rng: object) -> None:
    """Refuse a chip's ``rng`` argument unless it is a numpy Generator or None."""
    if rng is not None and not isinstance(rng, np.random.Generator):
        raise ConfigError("rng", rng, "a numpy.random.Generator or None")


def power_on_time(power_on_ns: object, clock: VirtualClock) -> int:
    """When a chip's supply came up: ``power_on_ns`` (an integer time not later than now), or
    now when it is None."""
    if power_on_ns is None:
        return clock.now_ns
    if not isinstance(power_on_ns, int) or isinstance(power_on_ns, bool) \
            or power_on_ns > clock.now_ns:
        raise ConfigError("power_on_ns", power_on_ns,
                          f"an integer time in ns not later than now ({clock.now_ns})")
    return power_on_ns


@dataclass(frozen=True)
class ChannelSpec:
    """One measurable channel of a chip, as configured now: what it measures and how finely.

    ``minimum``/``maximum`` bound what the chip can represent; ``resolution`` is one LSB; all in
    SI units (m/s^2, rad/s) or gauss for magnetic field and degC for temperature.
    """

    name: str
    quantity: str
    unit: str
    minimum: float
    maximum: float
    resolution: float


class NoiseStream:
    """Standard-normal draws in threes, served from pre-drawn blocks (fast per sample,
    deterministic).

    Each block of ``block`` draws gives ``block // 3`` triples in draw order (a remainder of
    one or two draws is left unused); a sample takes the next triple, already made, from the
    block's iterator.
    """

    __slots__ = ("_block", "_rng", "_triples")

    def __init__(self, rng: np.random.Generator, block: int = 4096) -> None:
        if not isinstance(block, int) or block < 3:
            raise ConfigError("block", block, "an integer of at least 3 draws")
        self._rng = rng
        self._block = block
        self._new_block(iter(()))

    def _new_block(self, draws: Iterator[float]) -> None:
        """Serve the triples of ``draws`` from now on."""
        self._triples = iter(list(zip(draws, draws, draws, strict=False)))  # the rest unused

    def _draw_block(self) -> None:
        self._new_block(iter(self._rng.standard_normal(self._block).tolist()))

    def next3(self) -> Vector:
        try:
            return next(self._triples)
        except StopIteration:  # the block is used up
            self._draw_block()
            return next(self._triples)

    def skip3(self, count: int) -> None:
        """Advance the stream exactly as ``count`` calls of :meth:`next3` would.

        A lazy chip that does not compute samples nobody can observe skips their noise this
        way, so every later sample gets the same noise however often the chip was synced.
        """
        if count <= 0:
            return
        available = length_hint(self._triples)  # exact: the triples left in the block's list
        if count <= available:
            next(islice(self._triples, count, count), None)  # take ``count`` triples, drop them
            return
        per_block = self._block // 3
        full, rest = divmod(count - available, per_block)
        if rest == 0:
            full, rest = full - 1, per_block
        discard = full * self._block
        while discard:
            chunk = min(discard, 1 << 20)
            self._rng.standard_normal(chunk)
            discard -= chunk
        self._draw_block()
        next(islice(self._triples, rest, rest), None)


class RegisterChip:
    """Base of the emulated chips: a declared register map, a clock, misuse reports."""

    register_map: ClassVar[RegisterMap]
    part: ClassVar[str] = "chip"
    output_registers: ClassVar[tuple[int, ...]] = ()  # the measurement's data registers
    identity_registers: ClassVar[tuple[int, ...]] = ()  # the fixed ID the firmware checks
    # True for a chip whose ACK only a clock event or a register write can turn into a NACK
    # (no register read does, nor time): once it ACKs the first address of a run of reads with
    # no event due inside, it ACKs every one, and the IIC port asks it once per run
    # (I2CRegisterPort.i2c_read_registers_singly). False: asked at every address. (A pin edge
    # listener called from inside a read must not change it either; none does.)
    ack_holds_through_reads: ClassVar[bool] = False

    def __init__(self, clock: VirtualClock, *, name: str | None = None,
                 misuse: MisuseLog | None = None) -> None:
        self.clock = clock
        self.name = name or self.part
        self.misuse = misuse if misuse is not None else MisuseLog()
        self.regs = RegisterFile(self.register_map, self, self.misuse, self.name,
                                 lambda: clock.now_ns)
        self._synced_ns = clock.now_ns
        # _advance over a span that ends before this time changes nothing. A chip sets it at
        # the end of its _advance (then its _advance must not depend on where a span starts),
        # and back to 0 wherever its schedule may move earlier; 0 means: always call _advance.
        self._quiet_until_ns = 0
        self.responding = True
        self.time_filter: Callable[[int, int], None] | None = None

    # -- time -----------------------------------------------------------------------------------
    def sync(self) -> None:
        """Bring the chip's state up to the clock's current time."""
        now = self.clock.now_ns
        if now != self._synced_ns:
            then = self._synced_ns
            self._synced_ns = now
            if self.time_filter is None:
                if now >= self._quiet_until_ns:
                    self._advance(then, now)
            else:
                self.time_filter(then, now)

    def _advance(self, t0_ns: int, t1_ns: int) -> None:
        """Update internal state for the time span (t0, t1]. Subclasses with dynamics override."""

    def _drop_samples(self, t0_ns: int, t1_ns: int) -> None:
        """Let the span (t0, t1] pass with the measurement stopped: no sample is made, nothing
        becomes ready, the schedule moves on. Subclasses with dynamics override."""

    # -- register access ------------------------------------------------------------------------
    def read_register(self, addr: int) -> int:
        self.sync()
        return self.regs.read(addr)

    def write_register(self, addr: int, value: int) -> None:
        self.sync()
        self.regs.write(addr, value & 0xFF)

    def next_address(self, addr: int, increment: bool) -> int:
        """Register pointer after accessing ``addr``. Default: +1, wrapping at the map's end."""
        if not increment:
            return addr
        nxt = addr + 1
        return 0 if nxt >= self.register_map.size else nxt

    def read_block(self, addr: int, length: int, increment: bool) -> tuple[bytes, int]:
        """Read ``length`` bytes from ``addr`` on; return them and the pointer afterwards."""
        self.sync()
        if length == 1:  # one register (a per-register read): the loop below, unrolled
            return ONE_BYTE[self.regs.read(addr)], self.next_address(addr, increment)
        out = bytearray(length)
        read = self.regs.read
        nxt = self.next_address
        for i in range(length):
            out[i] = read(addr)
            addr = nxt(addr, increment)
        return bytes(out), addr

    def read_single(self, addr: int, increment: bool) -> tuple[bytes, int]:
        """A one-register read that is an access of its own (an IIC transaction reading one
        byte): :meth:`read_block` of the one byte, then :meth:`end_access`. (The sensor chips take
        their data registers cheaper inside a run of them, in :meth:`read_singles`.)"""
        data = self.read_block(addr, 1, increment)
        self.end_access()
        return data

    def read_singles(self, registers: tuple[tuple[int, bool], ...], clock: VirtualClock,
                     start_ns: int, instants: tuple[tuple[int, int], ...], horizon_ns: int
                     ) -> tuple[bytes, int]:
        """A run of :meth:`read_single` calls, one per (register, auto-increment) of
        ``registers``, read ``i`` at ``start_ns + instants[i][1]`` (the chip sets the clock
        there first). Stops after a read that scheduled a clock event before ``horizon_ns``.
        Returns the bytes read and the pointer after the last read. Chips override it to take
        their data registers in line; any other register goes through :meth:`read_single`."""
        out = bytearray()
        read_single = self.read_single
        after = 0
        for (register, increment), (_, read_ns) in zip(registers, instants, strict=True):
            clock.now_ns = start_ns + read_ns
            byte, after = read_single(register, increment)
            out += byte
            if clock.horizon_ns <= horizon_ns:
                break
        return bytes(out), after

    def write_block(self, addr: int, data: bytes, increment: bool) -> tuple[int, int]:
        """Write ``data`` from ``addr`` on; return the bytes ACKed and the pointer afterwards."""
        self.sync()
        write = self.regs.write
        for value in data:
            write(addr, value)
            addr = self.next_address(addr, increment)
        return len(data), addr

    def end_access(self) -> None:
        """An IIC transaction or SPI frame ended (chips with block rules override)."""

    # -- IIC addressing -------------------------------------------------------------------------
    def i2c_subaddress(self, byte: int) -> tuple[int, bool]:
        """Decode the sub-address byte into (register pointer, auto-increment).

        A function of the byte alone (the IIC port tabulates it for all 256 values)."""
        return byte, True

    def i2c_acknowledges(self) -> bool:
        """Whether the chip ACKs its address now (a chip that stopped answering does not).

        Time alone may only turn a NACK into an ACK (a chip that has finished powering up);
        any other change comes from a clock event or an access. Answering schedules nothing
        (the IIC port's one-call register read steps the clock past the answer)."""
        return self.responding

    def three_wire(self) -> bool:
        """Whether the chip is set to 3-wire SPI (SDIO only). Chips with that option override."""
        return False

    def report(self, message: str) -> None:
        """Record a hardware misuse of this chip."""
        self.misuse.report(self.clock.now_ns, self.name, message)

    def channels(self) -> tuple[ChannelSpec, ...]:
        """The chip's measurable channels as currently configured."""
        return ()


class SensorChip(RegisterChip):
    """A chip with a physical 3-axis input in its own axes, read from a source at any time."""

    quantity: ClassVar[str] = ""

    def __init__(self, clock: VirtualClock, *, rng: np.random.Generator | None = None,
                 name: str | None = None, misuse: MisuseLog | None = None) -> None:
        super().__init__(clock, name=name, misuse=misuse)
        self.rng = rng if rng is not None else np.random.default_rng(0)
        self.noise = NoiseStream(self.rng)
        self._set_source(_zero)
        self.temperature_c: float = 25.0

    def connect_input(self, source: InputSource) -> None:
        """``source(t_ns)`` gives the physical input in chip axes (SI units, field in gauss)."""
        if not callable(source):
            raise ConfigError("source", source, "a callable taking virtual time in ns")
        self._set_source(source)

    def set_constant_input(self, value: Vector) -> None:
        """Hold the physical input at ``value`` (chip axes, SI units, field in gauss)."""
        vec = tuple(float(v) for v in value)
        if len(vec) != 3:
            raise ConfigError("value", value, "three components (x, y, z)")
        self._set_source(lambda _t, v=vec: v)

    def _set_source(self, source: InputSource) -> None:
        """Connect ``source``. Samples are evaluated with ``self._input.at``: for a world input
        the function the world keeps made for itself as it is now (it makes it again when it
        changes, so read ``at`` where the sampling starts, never keep it across a callback),
        for any other source the source itself."""
        self._source = source
        self._input = source if isinstance(source, WorldInput) else _Fixed(source)

    def physical_input(self, t_ns: int) -> Vector:
        return self._source(t_ns)

    @property
    def input_source(self) -> InputSource:
        """The source connected now (faults wrap it and connect the wrapper)."""
        return self._source


def _zero(_t: int) -> Vector:
    return (0.0, 0.0, 0.0)


class _Fixed:
    """A source that is its own sampling function (``at``)."""

    __slots__ = ("at",)

    def __init__(self, source: InputSource) -> None:
        self.at = source


class I2CRegisterPort:
    """IIC front end of a register chip: the first written byte sets the register pointer.

    Besides the per-phase calls of :class:`~emulator.i2c.I2CTarget` it takes the one-byte
    pointer read in one call (:class:`~emulator.i2c.RegisterReadTarget`), which is how the
    firmware reads registers. The chip's sub-address decoding is a function of the byte alone,
    so the port decodes every byte value once, here.
    """

    __slots__ = ("_decoded_runs", "_expect_pointer", "_subaddresses", "address", "chip",
                 "increment", "pointer")

    def __init__(self, chip: RegisterChip, address: int) -> None:
        self.chip = chip
        self.address = address
        self.pointer = 0
        self.increment = True
        self._expect_pointer = False
        self._subaddresses = tuple(chip.i2c_subaddress(byte) for byte in range(256))
        self._decoded_runs: dict[bytes, tuple[tuple[int, bool], ...]] = {}

    def i2c_start(self, read: bool) -> bool:
        if not self.chip.i2c_acknowledges():
            return False
        self._expect_pointer = not read
        return True

    def i2c_write(self, data: bytes) -> int:
        chip = self.chip
        if self._expect_pointer:
            self._expect_pointer = False
            self.pointer, self.increment = self._subaddresses[data[0]]
            if len(data) == 1:  # the pointer alone (a register read follows)
                return 1
            acked, self.pointer = chip.write_block(self.pointer, data[1:], self.increment)
            return 1 + acked
        acked, self.pointer = chip.write_block(self.pointer, data, self.increment)
        return acked

    def i2c_read(self, length: int) -> bytes:
        data, self.pointer = self.chip.read_block(self.pointer, length, self.increment)
        return data

    def i2c_stop(self) -> None:
        self.chip.end_access()

    # -- the register read in one call (I2CBus.write_read) ----------------------------------------
    def i2c_read_register(self, pointer: int, length: int, clock: VirtualClock,
                          read_ns: int) -> bytes | None:
        """A whole one-byte-pointer register read in a transaction in which no clock event
        falls due (:class:`~emulator.i2c.RegisterReadTarget`): the address ACK now, the pointer,
        then at ``read_ns`` the read and STOP. Sr's address needs no second ACK: with no event
        between the two addresses the chip is as it was, and time alone only ever turns a NACK
        into an ACK (:meth:`RegisterChip.i2c_acknowledges`)."""
        chip = self.chip
        if not chip.i2c_acknowledges():
            return None
        self._expect_pointer = False
        register, increment = self._subaddresses[pointer]
        self.increment = increment
        clock.now_ns = read_ns
        if length == 1:
            data, self.pointer = chip.read_single(register, increment)
            return data
        data, self.pointer = chip.read_block(register, length, increment)
        chip.end_access()
        return data

    def i2c_read_registers_singly(self, pointers: bytes, clock: VirtualClock, start_ns: int,
                                  instants: tuple[tuple[int, int], ...], horizon_ns: int
                                  ) -> tuple[bytes, bool]:
        """:meth:`i2c_read_register` of one byte for each pointer, at the given instants
        (:class:`~emulator.i2c.RegisterReadTarget`): stops at a NACKed address, or after a
        read that scheduled a clock event before ``horizon_ns``. The port's state is set once,
        at the end: nothing reads it between the transactions of the run.

        A chip whose ACK holds through reads (``ack_holds_through_reads``) is asked once, at
        the first address: with no event due inside the run and only reads in it, it gives
        every later address the same answer. It then takes the reads in one call
        (:meth:`RegisterChip.read_singles`)."""
        chip = self.chip
        if not chip.ack_holds_through_reads:
            return self._read_each_single(pointers, clock, start_ns, instants, horizon_ns)
        clock.now_ns = start_ns + instants[0][0]
        if not chip.i2c_acknowledges():
            return b"", True
        registers = self._decoded_runs.get(pointers)
        if registers is None:
            registers = self._decode_run(pointers)
        data, register_after = chip.read_singles(registers, clock, start_ns, instants,
                                                 horizon_ns)
        self._expect_pointer = False
        self.increment = registers[len(data) - 1][1]
        self.pointer = register_after
        return data, False

    def _decode_run(self, pointers: bytes) -> tuple[tuple[int, bool], ...]:
        """The (register, auto-increment) of each pointer byte, kept per run of pointers (a
        function of the bytes alone: it never goes stale; a few kinds of run are made, the
        store is emptied should many different ones come)."""
        if len(self._decoded_runs) >= 64:
            self._decoded_runs.clear()
        subaddresses = self._subaddresses
        registers = self._decoded_runs[pointers] = tuple(subaddresses[p] for p in pointers)
        return registers

    def _read_each_single(self, pointers: bytes, clock: VirtualClock, start_ns: int,
                          instants: tuple[tuple[int, int], ...], horizon_ns: int
                          ) -> tuple[bytes, bool]:
        """The run with the chip asked for its ACK at each address."""
        chip = self.chip
        acknowledges = chip.i2c_acknowledges
        read_single = chip.read_single
        subaddresses = self._subaddresses
        data = []
        nacked = False
        register_after = increment = None
        for pointer, (address_ns, read_ns) in zip(pointers, instants, strict=True):
            clock.now_ns = start_ns + address_ns
            if not acknowledges():
                nacked = True
                break
            register, increment = subaddresses[pointer]
            clock.now_ns = start_ns + read_ns
            byte, register_after = read_single(register, increment)
            data.append(byte)
            if clock.horizon_ns <= horizon_ns:
                break
        if data:
            self._expect_pointer = False
            self.increment = increment
            self.pointer = register_after
        return b"".join(data), nacked


class SPIRegisterPort:
    """SPI front end: command byte = R/W (bit 7), multi-byte (bit 6), address (bits 5..0).

    ``wiring`` is how the board connects the chip: '4-wire' (SDO to MISO) or '3-wire' (SDIO
    only). ``chip_three_wire()`` says which the chip is set to; when they disagree, the chip's
    output never reaches the master, which reads the idle line (0xFF).
    """

    __slots__ = ("_addr", "_increment", "_read", "_started", "chip", "wiring")

    def __init__(self, chip: RegisterChip, wiring: str = "4-wire") -> None:
        if wiring not in ("4-wire", "3-wire"):
            raise ConfigError("wiring", wiring, "'4-wire' or '3-wire'")
        self.chip = chip
        self.wiring = wiring
        self._started = False
        self._addr = 0
        self._read = False
        self._increment = False

    def spi_select(self) -> None:
        self._started = False

    def spi_exchange(self, data: bytes) -> bytes:
        chip = self.chip
        out = bytearray(len(data))
        i = 0
        if not self._started and data:
            cmd = data[0]
            self._read = bool(cmd & 0x80)
            self._increment = bool(cmd & 0x40)
            self._addr = cmd & 0x3F
            self._started = True
            out[0] = 0xFF
            i = 1
        rest = data[i:]
        if rest:
            if self._read:
                values, self._addr = chip.read_block(self._addr, len(rest), self._increment)
                if (self.wiring == "3-wire") != chip.three_wire():
                    values = b"\xff" * len(rest)
                out[i:] = values
            else:
                _, self._addr = chip.write_block(self._addr, rest, self._increment)
                out[i:] = b"\xff" * len(rest)
        return bytes(out)

    def spi_deselect(self) -> None:
        self._started = False
        self.chip.end_access()
