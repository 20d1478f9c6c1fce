"""The SPI bus: chip-select lines, clock mode and bit order per device, full-duplex bytes.

A *frame* is the time one chip select is held low. Within a frame every byte the master shifts
out is exchanged for one the device shifts back; the device sees where frames begin and end.

Mode and bit order belong to both sides. When the master's clock mode samples on the other clock
edge than the device expects (modes 0/3 sample on the rising edge, 1/2 on the falling edge), each
side sees the other's bit stream one bit late; when the bit orders differ, every byte arrives
reversed. That is what silicon shows, and the bus reports it to the misuse log once per device.
"""

from __future__ import annotations

import weakref
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial
from typing import Protocol

from .clock import VirtualClock
from .errors import ConfigError, MisuseLog, check_choice

SPI_MAX_HZ = 50_000_000
_REVERSED = bytes(int(f"{b:08b}"[::-1], 2) for b in range(256))


class SPITarget(Protocol):
    """What a device on the bus implements."""

    def spi_select(self) -> None:
        """Chip select went low: a frame begins."""

    def spi_exchange(self, data: bytes) -> bytes:
        """Bytes shifted in by the device; return as many bytes shifted out."""

    def spi_deselect(self) -> None:
        """Chip select went high: the frame ended."""


# A device may also take a whole one-exchange frame in one call (optional, found by name):
# ``spi_frame(data, clock, start_ns, end_ns) -> bytes`` does what ``spi_select()``, then
# ``spi_exchange(data)`` at ``start_ns`` (``clock.now_ns``), then the bus setting
# ``clock.now_ns = end_ns``, then ``spi_deselect()`` would do. The bus calls it only when no
# clock event falls due before ``end_ns``; the device must not schedule one inside the frame
# before its CSN-rise part (SPIBus.transfer).
FrameCall = Callable[[bytes, VirtualClock, int, int], bytes]


@dataclass
class _Slot:
    device: SPITarget
    mode: int
    lsb_first: bool
    mismatch_reported: bool = False
    # the bus's mode and bit order are the device's own, and the bus has no set-up time and no
    # log (set by SPIBus whenever any of these changes): what ``transfer``'s fast paths need
    direct: bool = False
    # the device's one-call frame, or None (set whenever the slot's device is set)
    frame: FrameCall | None = None
    # transfer(cs, data) for this slot as a function of data (SPIBus._bind, on every change
    # of what it depends on)
    transfer: Callable[[bytes], bytes] | None = None


def _sampling_edge(mode: int) -> int:
    """0 for the rising edge (modes 0 and 3), 1 for the falling edge (modes 1 and 2)."""
    return (mode >> 1 ^ mode) & 1


def _shift_one_bit_late(data: bytes, first_bit: int) -> bytes:
    """The stream as seen by a receiver sampling one bit late (MSB-first view)."""
    value = int.from_bytes(data, "big") if data else 0
    n = len(data) * 8
    shifted = (value >> 1) | (first_bit << (n - 1)) if n else 0
    return shifted.to_bytes(len(data), "big")


class SPIBus:
    """One SPI bus of a board: the MCU is master; devices sit on numbered chip selects."""

    def __init__(self, clock: VirtualClock, name: str = "spi", hz: int = 9_000_000,
                 mode: int = 0, lsb_first: bool = False, misuse: MisuseLog | None = None,
                 cs_setup_ns: int = 0) -> None:
        self.clock = clock
        self.name = name
        self.misuse = misuse or MisuseLog()
        self._slots: dict[int, _Slot] = {}
        self._selected: int | None = None
        self._cs_setup_ns = 0
        self._log: list[tuple[int, int, int, bytes, bytes]] | None = None
        self._handles: dict[int, weakref.WeakSet[SPIDeviceHandle]] = {}
        self.set_clock(hz)
        self.set_mode(mode, lsb_first)
        self.cs_setup_ns = cs_setup_ns
        self._carry_ps = 0

    # -- configuration --------------------------------------------------------------------------
    def set_clock(self, hz: int) -> None:
        if not isinstance(hz, int) or isinstance(hz, bool) or not 1_000 <= hz <= SPI_MAX_HZ:
            raise ConfigError("hz", hz, f"an integer SPI clock from 1000 to {SPI_MAX_HZ} Hz")
        self.hz = hz
        self._byte_ps = 8 * 10**12 // hz
        for cs in self._slots:
            self._bind(cs)

    def set_mode(self, mode: int, lsb_first: bool = False) -> None:
        check_choice("mode", mode, (0, 1, 2, 3))
        self._mode = mode
        self._lsb_first = bool(lsb_first)
        self._mark_all_direct()

    @property
    def cs_setup_ns(self) -> int:
        """Time from chip select low to the first clock edge (0: none)."""
        return self._cs_setup_ns

    @cs_setup_ns.setter
    def cs_setup_ns(self, ns: int) -> None:
        self._cs_setup_ns = ns
        self._mark_all_direct()

    def _mark_all_direct(self) -> None:
        for slot in self._slots.values():
            self._mark_direct(slot)

    @property
    def mode(self) -> int:
        """The master's clock mode (0-3); :meth:`set_mode` changes it."""
        return self._mode

    @property
    def lsb_first(self) -> bool:
        """The master's bit order; :meth:`set_mode` changes it."""
        return self._lsb_first

    def _mark_direct(self, slot: _Slot) -> None:
        slot.direct = (slot.mode == self._mode and slot.lsb_first == self._lsb_first
                       and not self._cs_setup_ns and self._log is None)
        for cs, each in self._slots.items():
            if each is slot:
                self._bind(cs)

    def attach(self, cs: int, device: SPITarget, mode: int = 0, lsb_first: bool = False) -> None:
        """Wire ``device`` to chip select ``cs``; ``mode`` and bit order are what it expects."""
        if not isinstance(cs, int) or cs < 0:
            raise ConfigError("cs", cs, "a chip-select number >= 0")
        if cs in self._slots:
            raise ConfigError("cs", cs, f"a free chip select on {self.name}")
        check_choice("mode", mode, (0, 1, 2, 3))
        slot = self._slots[cs] = _Slot(device, mode, lsb_first, frame=_frame_call(device))
        self._mark_direct(slot)

    def attached(self, cs: int) -> SPITarget:
        """The device wired to chip select ``cs``."""
        if cs not in self._slots:
            raise ConfigError("cs", cs, f"a wired chip select of {self.name}: {self.chip_selects}")
        return self._slots[cs].device

    def replace_device(self, cs: int, device: SPITarget) -> SPITarget:
        """Put ``device`` on chip select ``cs`` in place of what is there (a fault wrapping it);
        returns the device it replaces. Mode and bit order stay the slot's."""
        previous = self.attached(cs)
        slot = self._slots[cs]
        slot.device = device
        slot.frame = _frame_call(device)
        self._bind(cs)
        return previous

    @property
    def chip_selects(self) -> list[int]:
        return sorted(self._slots)

    @property
    def devices(self) -> dict[int, SPITarget]:
        """The device on each wired chip select."""
        return {cs: slot.device for cs, slot in sorted(self._slots.items())}

    def enable_log(self, enabled: bool = True) -> None:
        """Record (cs, start_ns, end_ns, mosi, miso) of every exchange in ``self.log``."""
        self.log = [] if enabled else None

    @property
    def log(self) -> list[tuple[int, int, int, bytes, bytes]] | None:
        """The exchanges recorded since :meth:`enable_log`, or None when not recording."""
        return self._log

    @log.setter
    def log(self, log: list[tuple[int, int, int, bytes, bytes]] | None) -> None:
        self._log = log
        self._mark_all_direct()

    # -- frames ---------------------------------------------------------------------------------
    def select(self, cs: int) -> None:
        """Pull chip select ``cs`` low (a frame begins)."""
        if self._selected is not None:
            raise ConfigError("cs", cs, f"no other chip select while {self._selected} is low")
        slot = self._slots.get(cs)
        if slot is None:
            raise ConfigError("cs", cs, f"a wired chip select of {self.name}: {self.chip_selects}")
        self._selected = cs
        if self._cs_setup_ns:
            self.clock.advance(self._cs_setup_ns)
        slot.device.spi_select()

    def deselect(self) -> None:
        """Release the selected chip select (the frame ends)."""
        cs = self._selected
        if cs is None:
            return
        self._selected = None
        self._slots[cs].device.spi_deselect()

    def exchange(self, data: bytes) -> bytes:
        """Shift ``data`` out and as many bytes in, within the current frame."""
        cs = self._selected
        if cs is None:
            raise ConfigError("exchange", "no chip select low", "select(cs) before exchanging")
        slot = self._slots[cs]
        start = self.clock.now_ns
        mosi = bytes(data)
        seen = self._as_seen(slot, mosi, idle_bit=0)
        miso = bytes(slot.device.spi_exchange(seen))
        miso = self._as_seen(slot, miso, idle_bit=1)
        ns, self._carry_ps = divmod(self._carry_ps + len(mosi) * self._byte_ps, 1000)
        self.clock.advance(ns)
        if self._log is not None:
            self._log.append((cs, start, self.clock.now_ns, mosi, miso))
        return miso

    def transfer(self, cs: int, data: bytes) -> bytes:
        """One whole frame: select, exchange ``data``, deselect.

        The firmware's every command, so it has fast paths, for a wired chip select with
        nothing else selected, no set-up time, no log and the device's own mode and bit order
        (the slot's ``direct``). A device with a one-call frame (``spi_frame``, above) gets the
        frame in that call when no clock event falls due before the frame ends: nothing outside
        the device can act between its instants then (the slot's ``transfer``, made by
        :meth:`_transfer_of`). Otherwise :meth:`select`, :meth:`exchange` and :meth:`deselect`
        run in one body (:meth:`_transfer_in_parts`).
        """
        slot = self._slots.get(cs)
        if slot is None:
            return self._transfer_in_parts(cs, data)  # select names the unwired chip select
        return slot.transfer(data)

    def _transfer_in_parts(self, cs: int, data: bytes) -> bytes:
        """:meth:`transfer` as select, exchange and deselect. On a direct slot with nothing
        else selected they run in one body (the device sees the same calls with the same
        bytes at the same times), the exchange's time spent by stepping ``now_ns`` while it
        ends before the clock's horizon, as ``advance`` would."""
        slot = self._slots.get(cs)
        if slot is None or not slot.direct or self._selected is not None:
            self.select(cs)
            try:
                return self.exchange(data)
            finally:
                self.deselect()
        mosi = data if type(data) is bytes else bytes(data)
        clock = self.clock
        ps = self._carry_ps + len(mosi) * self._byte_ps
        device = slot.device
        self._selected = cs
        device.spi_select()
        try:
            miso = bytes(device.spi_exchange(mosi))
            self._carry_ps = ps % 1000
            t = clock.now_ns + ps // 1000
            if t < clock.horizon_ns:
                clock.now_ns = t
            else:
                clock.advance_to(t)
            return miso
        finally:
            self._selected = None
            device.spi_deselect()

    def exchange_unselected(self, data: bytes) -> bytes:
        """Clock ``data`` out without touching chip select (spidev's ``no_cs``).

        Inside a frame someone else opened, the selected device answers; otherwise no device
        drives MISO and the master reads the idle-high line.
        """
        if self._selected is not None:
            return self.exchange(data)
        ns, self._carry_ps = divmod(self._carry_ps + len(data) * self._byte_ps, 1000)
        self.clock.advance(ns)
        return b"\xff" * len(data)

    def device(self, cs: int) -> SPIDeviceHandle:
        """A handle that satisfies the firmware HAL's SPI device protocol for ``cs``."""
        if cs not in self._slots:
            raise ConfigError("cs", cs, f"a wired chip select of {self.name}: {self.chip_selects}")
        handle = SPIDeviceHandle(self, cs)
        handle.transfer = self._slots[cs].transfer
        self._handles.setdefault(cs, weakref.WeakSet()).add(handle)
        return handle

    # -- the handles' transfer ----------------------------------------------------------------
    def _bind(self, cs: int) -> None:
        """Give the slot of ``cs`` and its handles the transfer that fits the slot as it is
        now; called on every change of what it depends on (the slot's ``direct`` and device,
        the clock rate)."""
        transfer = self._slots[cs].transfer = self._transfer_of(cs)
        for handle in self._handles.get(cs, ()):
            handle.transfer = transfer

    def _transfer_of(self, cs: int) -> Callable[[bytes], bytes]:
        """``transfer(cs, data)`` as a function of ``data``: for a direct slot whose device has
        a one-call frame, the frame in one call with the slot's facts bound (its frame, the
        bus's clock and byte time); anything else, and that path's own fall-backs (another
        frame open, data not bytes, an event due before the frame ends), go to
        :meth:`_transfer_in_parts`."""
        in_parts = partial(self._transfer_in_parts, cs)
        slot = self._slots[cs]
        frame = slot.frame
        if not slot.direct or frame is None:
            return in_parts
        bus, clock, byte_ps = self, self.clock, self._byte_ps

        def transfer_one_call(data: bytes) -> bytes:
            if bus._selected is not None or type(data) is not bytes:
                return in_parts(data)
            ps = bus._carry_ps + len(data) * byte_ps
            start = clock.now_ns
            end = start + ps // 1000
            if end >= clock.horizon_ns:
                return in_parts(data)
            bus._selected = cs
            try:
                miso = frame(data, clock, start, end)
            finally:
                bus._selected = None
            bus._carry_ps = ps % 1000
            return miso
        return transfer_one_call

    def _as_seen(self, slot: _Slot, data: bytes, idle_bit: int) -> bytes:
        if slot.mode == self.mode and slot.lsb_first == self.lsb_first:
            return data
        if not slot.mismatch_reported:
            slot.mismatch_reported = True
            self.misuse.report(self.clock.now_ns, self.name,
                               f"master in mode {self.mode}{' LSB-first' if self.lsb_first else ''}"
                               f" talks to a device expecting mode {slot.mode}"
                               f"{' LSB-first' if slot.lsb_first else ''}")
        if slot.lsb_first != self.lsb_first:
            data = data.translate(_REVERSED)
        if _sampling_edge(slot.mode) != _sampling_edge(self.mode):
            data = _shift_one_bit_late(data, idle_bit)
        return data


def _frame_call(device: SPITarget) -> FrameCall | None:
    return getattr(device, "spi_frame", None)


class SPIDeviceHandle:
    """One chip select of a bus, as the firmware sees it (HAL ``SPIDevice``).

    ``transfer(data)`` is ``bus.transfer(cs, data)``: the bus binds it, and binds it again
    whenever the slot changes (:meth:`SPIBus._transfer_of`).
    """

    __slots__ = ("__weakref__", "bus", "cs", "transfer")

    def __init__(self, bus: SPIBus, cs: int) -> None:
        self.bus = bus
        self.cs = cs
        self.transfer: Callable[[bytes], bytes] = partial(bus.transfer, cs)

    def select(self) -> None:
        self.bus.select(self.cs)

    def exchange(self, data: bytes) -> bytes:
        return self.bus.exchange(data)

    def deselect(self) -> None:
        self.bus.deselect()
