"""Small bus devices for the foundation tests: they record what they see."""

from __future__ import annotations

from emulator.chips.base import RegisterChip
from emulator.clock import VirtualClock
from emulator.regmap import Access, Register, RegisterMap


class ScriptedI2CTarget:
    """An IIC device with 256 byte registers that NACKs written byte number ``nack_at``."""

    def __init__(self, nack_at: int | None = None, ack_address: bool = True) -> None:
        self.memory = bytearray(range(256))
        self.pointer = 0
        self.nack_at = nack_at
        self.ack_address = ack_address
        self.events: list[tuple] = []
        self.open = False
        self._first = False

    def i2c_start(self, read: bool) -> bool:
        self.events.append(("start", read))
        if not self.ack_address:
            return False
        self.open = True
        self._first = not read
        return True

    def i2c_write(self, data: bytes) -> int:
        self.events.append(("write", bytes(data)))
        for i, value in enumerate(data):
            if self.nack_at is not None and i == self.nack_at:
                return i
            if self._first:
                self.pointer = value
                self._first = False
            else:
                self.memory[self.pointer] = value
                self.pointer = (self.pointer + 1) & 0xFF
        return len(data)

    def i2c_read(self, length: int) -> bytes:
        out = bytes(self.memory[(self.pointer + i) & 0xFF] for i in range(length))
        self.pointer = (self.pointer + length) & 0xFF
        self.events.append(("read", out))
        return out

    def i2c_stop(self) -> None:
        self.events.append(("stop",))
        self.open = False


class EchoSPITarget:
    """An SPI device that shifts out the previous byte it received (a one-byte shift register)."""

    def __init__(self) -> None:
        self.frames: list[bytes] = []
        self._current = bytearray()
        self._last = 0x00
        self.selected = False

    def spi_select(self) -> None:
        self.selected = True
        self._current = bytearray()

    def spi_exchange(self, data: bytes) -> bytes:
        out = bytearray()
        for value in data:
            out.append(self._last)
            self._last = value
        self._current += data
        return bytes(out)

    def spi_deselect(self) -> None:
        self.selected = False
        self.frames.append(bytes(self._current))


class InstantChip(RegisterChip):
    """A small register chip that notes when it is asked to ACK, read and end an access.

    With ``answers`` it stops answering after that many reads (an access may change its
    answer); with ``event_after_ns`` its reads of register 5 schedule an event that much later.
    """

    part = "INSTANT"
    register_map = RegisterMap("INSTANT", [Register(a, f"R{a}", a, Access.RW) for a in range(8)],
                               size=8)

    def __init__(self, clock: VirtualClock, answers: int | None = None,
                 event_after_ns: int | None = None) -> None:
        super().__init__(clock)
        self.calls: list[tuple[str, int]] = []
        self.answers = answers
        self.responding = answers is None or answers > 0
        self.event_after_ns = event_after_ns

    def i2c_acknowledges(self) -> bool:
        self.calls.append(("ack", self.clock.now_ns))
        return super().i2c_acknowledges()

    def read_block(self, addr: int, length: int, increment: bool) -> tuple[bytes, int]:
        self.calls.append(("read", self.clock.now_ns))
        if self.answers is not None:
            self.answers -= 1
            self.responding = self.answers > 0
        if addr == 5 and self.event_after_ns is not None:
            self.clock.schedule_after(self.event_after_ns,
                                      lambda: self.calls.append(("event", self.clock.now_ns)))
        return super().read_block(addr, length, increment)

    def end_access(self) -> None:
        self.calls.append(("stop", self.clock.now_ns))
