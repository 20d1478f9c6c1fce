"""The IIC bus: 7-bit addresses, START / repeated START / STOP, per-byte ACK, and exact timing.

A transaction is a list of messages joined by repeated STARTs and ended by one STOP, like Linux's
``i2c_rdwr``: each message addresses one device for writing some bytes or for reading some bytes.
The addressed device decides every ACK of what the master writes; the master ACKs every byte it
reads except the last, which it NACKs (the IIC specification's rule for ending a read).

Timing: the bus spends, on the rig's clock, the duration of each phase as the master's
:class:`I2CTiming` gives it. For a hardware master that is the transaction's SCL clock count
(9 per byte) plus one bit time for each START, repeated START and STOP, times the bit period.

Faults (:mod:`emulator.faults`) reach the bus through three doors, none of them on the fast
path: a device that holds SCL low calls :meth:`I2CBus.stretch` (the master gives up after its
``timeout_us``: :class:`BusTimeoutError`); a device or fault holding SDA low
(:meth:`I2CBus.hold_sda`) makes every transaction lose arbitration (:class:`ArbitrationLostError`)
until :meth:`I2CBus.recover` clocks it free; and ``faults`` lists what is installed, so that
:meth:`I2CBus.write_read` takes the full path while any is.
"""

from __future__ import annotations

import errno
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

from .clock import VirtualClock
from .errors import ConfigError, NackError

ADDRESS_MIN = 0x08
ADDRESS_MAX = 0x77


class ArbitrationLostError(OSError):
    """The master lost arbitration: SDA read low while it sent a 1 (errno EAGAIN, as Linux's
    i2c adapters report it; Documentation/i2c/fault-codes)."""

    def __init__(self, bus: str, address: int) -> None:
        self.bus = bus
        self.address = address
        super().__init__(errno.EAGAIN, f"{bus}: arbitration lost addressing 0x{address:02X} "
                                       "(SDA held low)")


class BusTimeoutError(OSError):
    """The master gave up on a transaction after its timeout (errno ETIMEDOUT, as Linux)."""

    def __init__(self, bus: str, address: int, timeout_us: float) -> None:
        self.bus = bus
        self.address = address
        self.timeout_us = timeout_us
        super().__init__(errno.ETIMEDOUT, f"{bus}: SCL held low by 0x{address:02X} for more "
                                          f"than the master's {timeout_us:g} us timeout")


class SDAHolder(Protocol):
    """Whatever holds SDA low (a fault); asked whether it lets go when the bus is recovered."""

    def releases_sda(self, bus: I2CBus) -> bool: ...


class BusFault(Protocol):
    """An installed fault as the bus sees it: told of every transaction before it starts."""

    def on_transaction(self, bus: I2CBus) -> None: ...


class I2CTarget(Protocol):
    """What a device on the bus implements (one call per phase of the transaction)."""

    def i2c_start(self, read: bool) -> bool:
        """Addressed after START or repeated START; return True to ACK the address."""

    def i2c_write(self, data: bytes) -> int:
        """Bytes written by the master; return how many were ACKed before the first NACK."""

    def i2c_read(self, length: int) -> bytes:
        """Return ``length`` bytes for the master to read."""

    def i2c_stop(self) -> None:
        """The transaction ended (STOP, or a repeated START to another message)."""


class RegisterReadTarget(I2CTarget, Protocol):
    """A device that also takes a whole one-byte-pointer register read in one call (the fast
    path of :meth:`I2CBus.write_read`)."""

    def i2c_read_register(self, pointer: int, length: int, clock: VirtualClock,
                          read_ns: int) -> bytes | None:
        """What ``i2c_start(False)``, ``i2c_write`` of the pointer byte alone, ``i2c_start(True)``,
        ``i2c_read(length)`` and ``i2c_stop()`` do, for a transaction in which no clock event
        falls due. Called at the instant the address is ACKed; the device sets
        ``clock.now_ns`` to ``read_ns``, Sr's address ACK, before it reads. Returns the bytes
        read, or None when the address is NACKed (and then does nothing else)."""

    def i2c_read_registers_singly(self, pointers: bytes, clock: VirtualClock, start_ns: int,
                                  instants: tuple[tuple[int, int], ...], horizon_ns: int
                                  ) -> tuple[bytes, bool]:
        """A run of :meth:`i2c_read_register` calls, one one-byte read per pointer, in
        transactions in which no clock event falls due before ``horizon_ns``: transaction
        ``i`` has its address ACK at ``start_ns + instants[i][0]`` and its read at
        ``start_ns + instants[i][1]``, where the device sets ``clock.now_ns`` before each.
        Returns the bytes read and whether the run ended at a NACKed address (that of the
        transaction after the last byte, with the clock at its ACK instant). It ends early,
        without a NACK and with the clock at the last read's instant, when a read schedules a
        clock event before ``horizon_ns``."""


@dataclass(frozen=True)
class I2CTiming:
    """Durations of the phases of an IIC transaction, in integer picoseconds.

    ``write_byte_ps`` is one byte driven by the master (8 data clocks and the clock on which it
    reads the ACK); ``read_byte_ps`` one byte read by it (8 data clocks and the clock on which it
    drives ACK or NACK). ``bit_period_ps`` is set for a master with a uniform SCL period.
    """

    name: str
    start_ps: int
    restart_ps: int
    stop_ps: int
    write_byte_ps: int
    read_byte_ps: int
    bit_period_ps: int | None = None

    HARDWARE_MAX_HZ = 1_000_000

    @classmethod
    def hardware(cls, hz: int = 100_000) -> I2CTiming:
        """A hardware master with SCL at ``hz``: every clock, START, Sr and STOP one bit time."""
        integer = isinstance(hz, int) and not isinstance(hz, bool)
        if not integer or not 1_000 <= hz <= cls.HARDWARE_MAX_HZ:
            raise ConfigError(
                "hz", hz, f"an integer SCL rate from 1000 to {cls.HARDWARE_MAX_HZ} Hz "
                "(standard mode 100000, fast mode 400000, fast mode plus 1000000)"
            )
        period = 10**12 // hz
        return cls(f"hw-{hz // 1000}k" if hz % 1000 == 0 else f"hw-{hz}", period, period,
                   period, 9 * period, 9 * period, period)

    @classmethod
    def bitbang(cls, half_bit_cycles: int, cpu_hz: int = 72_000_000,
                overhead_cycles_per_bit: int = 0) -> I2CTiming:
        """A bit-banged master whose SCL low and high halves are each ``half_bit_cycles`` long.

        ``overhead_cycles_per_bit`` adds the GPIO writes and loop control of one clock.
        START and STOP each take two half-bit delays, like one clock.
        """
        if not isinstance(half_bit_cycles, int) or half_bit_cycles < 1:
            raise ConfigError("half_bit_cycles", half_bit_cycles, "an integer >= 1 MCU cycle")
        if not isinstance(cpu_hz, int) or not 1_000_000 <= cpu_hz <= 1_000_000_000:
            raise ConfigError("cpu_hz", cpu_hz, "an integer from 1 MHz to 1 GHz")
        if not isinstance(overhead_cycles_per_bit, int) or overhead_cycles_per_bit < 0:
            raise ConfigError("overhead_cycles_per_bit", overhead_cycles_per_bit, "an integer >= 0")
        bit_cycles = 2 * half_bit_cycles + overhead_cycles_per_bit
        period = bit_cycles * 10**12 // cpu_hz
        if 10**12 // period > cls.HARDWARE_MAX_HZ * 5:
            raise ConfigError("half_bit_cycles", half_bit_cycles,
                              "a delay giving SCL <= 5 MHz at this CPU clock")
        return cls(f"bitbang-{half_bit_cycles}cyc", period, period, period,
                   9 * period, 9 * period, period)

    def transaction_ps(self, segments: int, written: int, read: int) -> int:
        """Duration of a complete transaction of ``segments`` messages and the given bytes.

        ``written`` counts every byte the master drives, address bytes included.
        """
        return (self.start_ps + (segments - 1) * self.restart_ps + self.stop_ps
                + written * self.write_byte_ps + read * self.read_byte_ps)

    @staticmethod
    def scl_clocks(written: int, read: int) -> int:
        """SCL clocks of the byte phases: 9 for each byte."""
        return 9 * (written + read)

    @property
    def scl_hz(self) -> float | None:
        return None if self.bit_period_ps is None else 1e12 / self.bit_period_ps


@dataclass(frozen=True)
class I2CMessage:
    """One message of a logged transaction."""

    address: int
    read: bool
    data: bytes
    acked: int


@dataclass(frozen=True)
class I2CTransaction:
    """One logged transaction: its messages, its time span and its clock count."""

    bus: str
    start_ns: int
    end_ns: int
    messages: tuple[I2CMessage, ...]
    scl_clocks: int
    nack: bool
    error: str = ""

    @property
    def duration_ns(self) -> int:
        return self.end_ns - self.start_ns


def check_address(address: int) -> None:
    if not isinstance(address, int) or isinstance(address, bool) \
            or not ADDRESS_MIN <= address <= ADDRESS_MAX:
        raise ConfigError("address", address,
                          f"a 7-bit IIC address from 0x{ADDRESS_MIN:02X} to 0x{ADDRESS_MAX:02X}")


class I2CBus:
    """One IIC bus of a board, mastered by the MCU; devices attach at 7-bit addresses."""

    def __init__(self, clock: VirtualClock, timing: I2CTiming | None = None,
                 name: str = "i2c") -> None:
        self.clock = clock
        self.name = name
        # (read length, ps carried in) -> the one-call read's instants; see write_read
        self._register_read_instants: dict[int, tuple[int, int, int, int]] = {}
        # (run length, ps carried in) -> the instants of a run of one-byte reads; see
        # read_registers_singly. Both caches depend on the timing alone: setting it clears them
        self._single_reads_spans: dict[int, tuple[tuple[tuple[int, int], ...],
                                                  tuple[tuple[int, int], ...], int, int]] = {}
        self.timing = timing or I2CTiming.hardware(100_000)
        self.devices: dict[int, I2CTarget] = {}
        self.log: list[I2CTransaction] | None = None
        self.transactions = 0
        self._carry_ps = 0
        self.timeout_us: float | None = None
        self.faults: list[BusFault] | None = None
        self.recoveries = 0
        self._sda_holder: SDAHolder | None = None
        self._addressed = 0

    # -- wiring ---------------------------------------------------------------------------------
    def attach(self, address: int, device: I2CTarget) -> None:
        check_address(address)
        if address in self.devices:
            raise ConfigError("address", address,
                              f"a free address on {self.name}; 0x{address:02X} already has "
                              f"{type(self.devices[address]).__name__}")
        self.devices[address] = device

    def detach(self, address: int) -> None:
        self.devices.pop(address, None)

    @property
    def timing(self) -> I2CTiming:
        """The master's phase durations."""
        return self._timing

    @timing.setter
    def timing(self, timing: I2CTiming) -> None:
        self._timing = timing
        self._register_read_instants = {}
        self._single_reads_spans = {}

    def set_timing(self, timing: I2CTiming) -> None:
        self.timing = timing

    def enable_log(self, enabled: bool = True) -> None:
        """Record every transaction in ``self.log`` (off by default)."""
        self.log = [] if enabled else None

    def set_timeout(self, timeout_us: float | None) -> None:
        """How long the master waits for a device holding SCL low (None: for ever, as the IIC
        specification allows); past it the transaction is abandoned with BusTimeoutError."""
        if timeout_us is not None and not (isinstance(timeout_us, int | float)
                                           and not isinstance(timeout_us, bool)
                                           and 0 < timeout_us < 1e9):
            raise ConfigError("timeout_us", timeout_us, "None or a number of microseconds > 0")
        self.timeout_us = timeout_us

    # -- faults ---------------------------------------------------------------------------------
    def add_fault(self, fault: BusFault) -> None:
        """Tell the bus of an installed fault (it is called before every transaction)."""
        self.faults = [*(self.faults or ()), fault]

    def remove_fault(self, fault: BusFault) -> None:
        remaining = [f for f in self.faults or () if f is not fault]
        self.faults = remaining or None

    def hold_sda(self, holder: SDAHolder) -> None:
        """SDA is held low by ``holder`` from now on: every transaction loses arbitration."""
        self._sda_holder = holder

    def release_sda(self) -> None:
        """Whatever held SDA lets go (a fault taken off)."""
        self._sda_holder = None

    @property
    def sda_holder(self) -> SDAHolder | None:
        return self._sda_holder

    @property
    def sda_stuck(self) -> bool:
        return self._sda_holder is not None

    def stretch(self, ns: int) -> None:
        """Called by the addressed device during a phase: it holds SCL low for ``ns``.

        The master waits, up to its ``timeout_us``; beyond that it spends the timeout and
        abandons the transaction (:class:`BusTimeoutError`, raised through :meth:`transfer`,
        which ends the transaction for the device and spends the STOP).
        """
        timeout = self.timeout_us
        if timeout is None or ns <= timeout * 1000:
            self.clock.advance(ns)
            return
        self.clock.advance(round(timeout * 1000))
        raise BusTimeoutError(self.name, self._addressed, timeout)

    def recover(self) -> bool:
        """The nine-clock bus recovery: SCL pulsed nine times, then STOP.

        Any device left in the middle of a byte shifts it out and sees the STOP; SDA is free
        afterwards unless what holds it has not ended (its ``releases_sda`` says so). Returns
        whether SDA is free.
        """
        t = self.timing
        period = t.bit_period_ps if t.bit_period_ps is not None else t.write_byte_ps // 9
        self._spend(9 * period + t.stop_ps)
        self.recoveries += 1
        for device in tuple(self.devices.values()):
            device.i2c_stop()
        holder = self._sda_holder
        if holder is not None and holder.releases_sda(self):
            self._sda_holder = None
        return self._sda_holder is None

    def _lose_arbitration(self, address: int, read: bool) -> ArbitrationLostError:
        """START into a low SDA: the master shifts the address byte out until the first 1 bit,
        reads 0 and stops driving."""
        t = self.timing
        period = t.bit_period_ps if t.bit_period_ps is not None else t.write_byte_ps // 9
        byte = address << 1 | read
        first_one = next(i for i in range(8) if byte >> (7 - i) & 1)
        self._spend(t.start_ps + (first_one + 1) * period)
        self.transactions += 1
        return ArbitrationLostError(self.name, address)

    # -- transactions ---------------------------------------------------------------------------
    def _spend(self, ps: int) -> None:
        ns, self._carry_ps = divmod(self._carry_ps + ps, 1000)
        self.clock.advance(ns)

    def transfer(self, messages: Sequence[tuple[int, bytes | int]]) -> list[bytes]:
        """Run one combined transaction: ``(address, bytes)`` writes, ``(address, n)`` reads.

        Messages are joined by repeated STARTs and the transaction ends with one STOP. Returns
        the data of each read message. A NACK ends the transaction with STOP (its time is spent)
        and raises :class:`NackError`; a device holding SCL past the master's timeout ends it
        the same way with :class:`BusTimeoutError`; a held SDA fails it at the address with
        :class:`ArbitrationLostError`.
        """
        if not messages:
            raise ConfigError("messages", messages, "at least one (address, bytes|length) message")
        for address, payload in messages:
            check_address(address)
            if isinstance(payload, int) and payload < 0:
                raise ConfigError("length", payload, "a read length >= 0")
        start_ns = self.clock.now_ns
        if self.faults is not None:
            for fault in self.faults:
                fault.on_transaction(self)
            if self._sda_holder is not None:
                first, payload = messages[0]
                error = self._lose_arbitration(first, isinstance(payload, int))
                if self.log is not None:
                    self.log.append(I2CTransaction(
                        self.name, start_ns, self.clock.now_ns,
                        (I2CMessage(first, isinstance(payload, int), b"", 0),), 0, True,
                        "arbitration"))
                raise error
        t = self.timing
        logged: list[I2CMessage] | None = [] if self.log is not None else None
        results: list[bytes] = []
        active, error, written, read = self._messages(messages, logged, results)
        if active is not None:
            active.i2c_stop()
        self._spend(t.stop_ps)
        self.transactions += 1
        if logged is not None:
            kind = "" if error is None else "timeout" if isinstance(error, BusTimeoutError) \
                else "nack"
            self.log.append(I2CTransaction(self.name, start_ns, self.clock.now_ns, tuple(logged),
                                           t.scl_clocks(written, read), error is not None, kind))
        if error is not None:
            raise error
        return results

    def _messages(self, messages: Sequence[tuple[int, bytes | int]],
                  logged: list[I2CMessage] | None, results: list[bytes]
                  ) -> tuple[I2CTarget | None, OSError | None, int, int]:
        """The messages up to STOP: (device still addressed, error, bytes written, bytes read)."""
        t = self.timing
        written = read = 0
        active: I2CTarget | None = None
        address = messages[0][0]
        try:
            for index, (address, payload) in enumerate(messages):
                is_read = isinstance(payload, int)
                device = self.devices.get(address)
                if active is not None and active is not device:
                    active.i2c_stop()
                self._addressed = address
                self._spend((t.start_ps if index == 0 else t.restart_ps) + t.write_byte_ps)
                written += 1
                active = device
                if device is None or not device.i2c_start(is_read):
                    if logged is not None:
                        logged.append(I2CMessage(address, is_read, b"", 0))
                    return None, NackError(address, "address"), written, read
                if is_read:
                    data = bytes(device.i2c_read(payload)) if payload else b""
                    self._spend(payload * t.read_byte_ps)
                    read += payload
                    results.append(data)
                    if logged is not None:
                        logged.append(I2CMessage(address, True, data, payload))
                else:
                    data = bytes(payload)
                    acked = device.i2c_write(data) if data else 0
                    sent = min(len(data), acked + 1)
                    self._spend(sent * t.write_byte_ps)
                    written += sent
                    if logged is not None:
                        logged.append(I2CMessage(address, False, data, acked))
                    if acked < len(data):
                        return active, NackError(address, f"data byte {acked}"), written, read
        except BusTimeoutError as timeout:
            if logged is not None:
                logged.append(I2CMessage(address, False, b"", 0))
            return active, timeout, written, read
        return active, None, written, read

    def write(self, address: int, data: bytes) -> None:
        """START, address+W, ``data``, STOP."""
        self.transfer(((address, data),))

    def read(self, address: int, length: int) -> bytes:
        """START, address+R, ``length`` bytes, STOP."""
        return self.transfer(((address, length),))[0]

    def write_read(self, address: int, data: bytes, length: int) -> bytes:
        """START, address+W, ``data``, repeated START, address+R, ``length`` bytes, STOP.

        The firmware's register read (one pointer byte, then the data) has a fast path when
        the device speaks :class:`RegisterReadTarget` (a register chip's port), nothing is
        logged, no fault is installed and no clock event falls due before the transaction
        ends: then nothing outside the device can change between the transaction's instants,
        and the device takes the whole read in one call, made at the instant :meth:`transfer`
        ACKs the address, reading at the instant :meth:`transfer` reads (the instants of both
        and of the end come precomputed per read length and remainder carried in). Its
        results, duration, device state and misuse reports are those of :meth:`transfer`,
        which takes every other case; only STOP reaches the device with the read rather than
        after the data bytes. A NACKed address ends the transaction as :meth:`transfer` ends
        it.
        """
        device = self.devices.get(address)
        try:
            read_register = device.i2c_read_register  # type: ignore[union-attr]
        except AttributeError:  # no device there, or one without the register-read protocol
            read_register = None
        if read_register is None or self.log is not None or self.faults is not None \
                or len(data) != 1 or length <= 0:
            return self.transfer(((address, data), (address, length)))[0]
        carry = self._carry_ps
        key = length * 1000 + carry  # (the carry is below 1000 ps)
        instants = self._register_read_instants.get(key)
        if instants is None:
            instants = self._register_read_instants[key] = self._register_read_instants_of(
                length, carry)
        address_ns, read_ns, end_ns, end_carry = instants
        clock = self.clock
        start_ns = clock.now_ns
        end_ns += start_ns
        if end_ns >= clock.horizon_ns:  # an event falls due inside (or time follows the wall)
            return self.transfer(((address, data), (address, length)))[0]
        self._addressed = address
        clock.now_ns = start_ns + address_ns
        result = read_register(data[0], length, clock, start_ns + read_ns)
        self.transactions += 1
        if result is None:  # the address NACKed: STOP follows it
            t = self.timing
            ps = carry + t.start_ps + t.write_byte_ps + t.stop_ps
            self._carry_ps = ps % 1000
            clock.advance_to(start_ns + ps // 1000)
            raise NackError(address, "address")
        self._carry_ps = end_carry
        if end_ns < clock.horizon_ns:  # (the read may have scheduled an event)
            clock.now_ns = end_ns
        else:
            clock.advance_to(end_ns)
        return result

    def read_registers_singly(self, address: int, pointers: bytes) -> bytes:
        """``write_read(address, bytes((pointer,)), 1)`` for each of ``pointers`` in turn, the
        bytes read joined: one single-register transaction per pointer.

        The run has a fast path under :meth:`write_read`'s conditions, tested once for the
        whole run: a device speaking :class:`RegisterReadTarget`, nothing logged, no fault
        installed and no clock event due before the last transaction ends. Then the device
        takes the whole run in one call, each transaction at the instants :meth:`write_read`
        gives it (they come precomputed per run length and remainder carried in), and the
        clock steps straight from one transaction to the next, as :meth:`write_read` would
        with nothing due. Should a read schedule an event before the run's end, the device
        stops after it and the rest goes through :meth:`write_read` one by one; a NACKed
        address ends the run there as :meth:`write_read` ends it."""
        device = self.devices.get(address)
        try:
            read_singly = device.i2c_read_registers_singly  # type: ignore[union-attr]
        except AttributeError:  # no device there, or one without the register-read protocol
            read_singly = None
        count = len(pointers)
        if read_singly is None or self.log is not None or self.faults is not None or not count:
            return self._read_each_register(address, pointers)
        carry = self._carry_ps
        key = count * 1000 + carry  # (the carry is below 1000 ps)
        span = self._single_reads_spans.get(key)
        if span is None:
            span = self._single_reads_spans[key] = self._single_reads_span_of(count, carry)
        instants, ends, run_ns, run_carry = span
        clock = self.clock
        start_ns = clock.now_ns
        end_ns = start_ns + run_ns
        if end_ns >= clock.horizon_ns:  # an event falls due inside (or time follows the wall)
            return self._read_each_register(address, pointers)
        self._addressed = address
        data, nacked = read_singly(pointers, clock, start_ns, instants, end_ns)
        if nacked or len(data) < count:
            return self._end_run_early(address, pointers, data, nacked, start_ns, carry, ends)
        self.transactions += count
        self._carry_ps = run_carry
        if end_ns < clock.horizon_ns:  # (the last read may have scheduled an event)
            clock.now_ns = end_ns
        else:
            clock.advance_to(end_ns)
        return data

    def _end_run_early(self, address: int, pointers: bytes, data: bytes, nacked: bool,
                       start_ns: int, carry: int, ends: tuple[tuple[int, int], ...]) -> bytes:
        """The end of a run of :meth:`read_registers_singly` that the device stopped after
        ``len(data)`` transactions: at a NACKed address (STOP follows it, as :meth:`write_read`
        ends it), or after a read that scheduled a clock event inside the run (the rest goes
        through :meth:`write_read` one by one)."""
        clock = self.clock
        done = len(data)
        if nacked:  # the address of transaction ``done`` NACKed: STOP follows it
            self.transactions += done + 1
            begin_ns, carry = (start_ns, carry) if done == 0 else ends[done - 1]
            if done:
                begin_ns += start_ns
            t = self.timing
            ps = carry + t.start_ps + t.write_byte_ps + t.stop_ps
            self._carry_ps = ps % 1000
            clock.advance_to(begin_ns + ps // 1000)
            raise NackError(address, "address")
        self.transactions += done
        end_ns, self._carry_ps = ends[done - 1]
        end_ns += start_ns
        if end_ns < clock.horizon_ns:  # (the last read may have scheduled an event)
            clock.now_ns = end_ns
        else:
            clock.advance_to(end_ns)
        return data + self._read_each_register(address, pointers[done:])

    def _read_each_register(self, address: int, pointers: bytes) -> bytes:
        """The run of :meth:`read_registers_singly`, one :meth:`write_read` per pointer."""
        write_read = self.write_read
        return b"".join([write_read(address, bytes((pointer,)), 1) for pointer in pointers])

    def _single_reads_span_of(self, count: int, carry: int
                              ) -> tuple[tuple[tuple[int, int], ...], tuple[tuple[int, int], ...],
                                         int, int]:
        """``count`` one-byte register reads in a row from ``carry`` ps carried in: for each,
        the ns from the run's START to its address ACK and to its read, and to its end with
        the ps carried out (each read starts where the one before ended, with its carry); then
        the last of those ends, the run's, apart."""
        instants = []
        ends = []
        begin_ns = 0
        for _ in range(count):
            address_ns, read_ns, end_ns, carry = self._register_read_instants_of(1, carry)
            instants.append((begin_ns + address_ns, begin_ns + read_ns))
            begin_ns += end_ns
            ends.append((begin_ns, carry))
        return tuple(instants), tuple(ends), begin_ns, carry

    def _register_read_instants_of(self, length: int, carry: int) -> tuple[int, int, int, int]:
        """A pointer write then a ``length``-byte read starting with ``carry`` ps carried in:
        the ns from its START to the ACK of the address, to the ACK of Sr's address (where
        :meth:`transfer` reads) and to the end, and the ps carried out. (Each of
        :meth:`transfer`'s steps carries the remainder on, so its instants are these sums
        floored.)"""
        t = self.timing
        address_ps = carry + t.start_ps + t.write_byte_ps
        read_ps = address_ps + t.write_byte_ps + t.restart_ps + t.write_byte_ps
        end_ps = read_ps + length * t.read_byte_ps + t.stop_ps
        return address_ps // 1000, read_ps // 1000, end_ps // 1000, end_ps % 1000

    def quick(self, address: int, read: bool = False) -> bool:
        """Zero-length transfer (SMBus quick command, used to probe): True if ACKed."""
        try:
            self.transfer(((address, 0 if read else b""),))
        except NackError:
            return False
        return True

    def scan(self) -> list[int]:
        """Probe every address as ``i2cdetect`` does; return the ones that ACK."""
        return [a for a in range(ADDRESS_MIN, ADDRESS_MAX + 1) if self.quick(a)]
