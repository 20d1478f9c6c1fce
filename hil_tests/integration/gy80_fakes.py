"""Small register devices standing in for the GY-80 chips and the nRF24L01+ in the example test.

Each answers the registers the example touches the way the datasheet says (identity, the
configuration that enables measurement, data format and order, the L3G4200D's auto-increment
bit, the nRF24L01+'s command set, STATUS echo, TX_DS on IRQ after a CE pulse) and nothing more;
the chips' own emulators replace them when they are importable (see test_gy80_example.py).
Physical inputs come from the rig's world, in chip axes, at the time of each read.
"""

from __future__ import annotations

import struct
from collections.abc import Callable

from emulator.clock import VirtualClock
from emulator.gpio import Pin

Source = Callable[[int], tuple[float, float, float]]
STANDARD_GRAVITY = 9.80665


def _counts(values, scale: float, low: int = -32768, high: int = 32767) -> list[int]:
    return [max(low, min(high, round(v * scale))) for v in values]


class RegisterFake:
    """An IIC register device: the first written byte sets the pointer, which auto-increments."""

    def __init__(self, clock: VirtualClock, source: Source) -> None:
        self.clock = clock
        self.source = source
        self.regs = bytearray(256)
        self.pointer = 0
        self.increment = True
        self.writes: list[tuple[int, int]] = []
        self._pointer_next = False

    def sub_address(self, byte: int) -> tuple[int, bool]:
        return byte, True

    def refresh(self, register: int) -> None:
        """Fill the data registers before a read that starts at ``register``."""

    def i2c_start(self, read: bool) -> bool:
        self._pointer_next = not read
        return True

    def i2c_write(self, data: bytes) -> int:
        for value in data:
            if self._pointer_next:
                self.pointer, self.increment = self.sub_address(value)
                self._pointer_next = False
                continue
            self.regs[self.pointer] = value
            self.writes.append((self.pointer, value))
            self.pointer = (self.pointer + self.increment) & 0xFF
        return len(data)

    def i2c_read(self, length: int) -> bytes:
        self.refresh(self.pointer)
        out = bytearray()
        for _ in range(length):
            out.append(self.regs[self.pointer])
            self.pointer = (self.pointer + self.increment) & 0xFF
        return bytes(out)

    def i2c_stop(self) -> None:
        pass


class FakeADXL345(RegisterFake):
    """DEVID 0xE5; data only in measure mode; full resolution 256 LSB/g (adxl345.md §3.1)."""

    def __init__(self, clock: VirtualClock, source: Source) -> None:
        super().__init__(clock, source)
        self.regs[0x00] = 0xE5
        self.regs[0x2C] = 0x0A

    def refresh(self, register: int) -> None:
        if register != 0x32 or not self.regs[0x2D] & 0x08:  # POWER_CTL Measure
            return
        fmt = self.regs[0x31]
        lsb_per_g = 256.0 if fmt & 0x08 else 256.0 / (1 << (fmt & 0x03))
        force_g = [f / STANDARD_GRAVITY for f in self.source(self.clock.now_ns)]
        self.regs[0x32:0x38] = struct.pack("<3h", *_counts(force_g, lsb_per_g, -4096, 4095))


class FakeL3G4200D(RegisterFake):
    """WHO_AM_I 0xD3; sub-address bit 7 = auto-increment; data when powered with axes on."""

    def __init__(self, clock: VirtualClock, source: Source) -> None:
        super().__init__(clock, source)
        self.regs[0x0F] = 0xD3
        self.regs[0x20] = 0x07

    def sub_address(self, byte: int) -> tuple[int, bool]:
        return byte & 0x7F, bool(byte & 0x80)  # l3g4200d.md §2.1

    def refresh(self, register: int) -> None:
        ctrl1 = self.regs[0x20]
        if register != 0x28 or not ctrl1 & 0x08 or not ctrl1 & 0x07:
            return
        dps_per_lsb = (0.00875, 0.0175, 0.070, 0.070)[(self.regs[0x23] >> 4) & 0x03]
        dps = [r * 57.29577951308232 for r in self.source(self.clock.now_ns)]
        self.regs[0x28:0x2E] = struct.pack("<3h", *_counts(dps, 1.0 / dps_per_lsb))


class FakeHMC5883L(RegisterFake):
    """Identification "H43"; continuous mode fills X, Z, Y big-endian at the CRB gain."""

    GAINS = (1370, 1090, 820, 660, 440, 390, 330, 230)  # hmc5883l.md §2.2

    def __init__(self, clock: VirtualClock, source: Source) -> None:
        super().__init__(clock, source)
        self.regs[0x0A:0x0D] = b"H43"
        self.regs[0x00], self.regs[0x01], self.regs[0x02] = 0x10, 0x20, 0x01

    def refresh(self, register: int) -> None:
        if register != 0x03 or self.regs[0x02] & 0x03 != 0:  # continuous mode only
            return
        gain = self.GAINS[self.regs[0x01] >> 5]
        x, y, z = _counts(self.source(self.clock.now_ns), gain, -2048, 2047)
        self.regs[0x03:0x09] = struct.pack(">3h", x, z, y)


class FakeNRF24:
    """nRF24L01+ commands the example uses; a CE pulse sends the payload and sets TX_DS."""

    AIR_BITS_32 = 8 * (1 + 5 + 32 + 2) + 9  # nrf24l01.md §4.4
    SETTLING_NS = 130_000                  # Tstby2a §3.3

    def __init__(self, clock: VirtualClock, ce: Pin, irq: Pin) -> None:
        self.clock = clock
        self.irq = irq
        self.regs = {0x00: 0x08, 0x01: 0x3F, 0x03: 0x03, 0x04: 0x03, 0x05: 0x02, 0x06: 0x0E,
                     0x07: 0x0E}
        self.tx_fifo: list[bytes] = []
        self.sent: list[bytes] = []
        self._frame = bytearray()
        ce.on_edge(self._ce_rising, "rising")

    def spi_select(self) -> None:
        self._frame = bytearray()

    def spi_exchange(self, data: bytes) -> bytes:
        out = bytearray()
        for value in data:
            if not self._frame:
                out.append(self.regs[0x07])  # STATUS is shifted out with the command
            elif self._frame[0] >> 5 == 0:   # R_REGISTER
                out.append(self.regs.get(self._frame[0] & 0x1F, 0))
            else:
                out.append(0x00)
            self._frame.append(value)
        return bytes(out)

    def spi_deselect(self) -> None:
        frame = bytes(self._frame)
        if not frame:
            return
        command = frame[0]
        if command >> 5 == 1 and len(frame) > 1:     # W_REGISTER
            register = command & 0x1F
            if register == 0x07:
                self.regs[0x07] &= ~(frame[1] & 0x70)
                self.irq.drive(0 if self.regs[0x07] & 0x70 else 1)
            else:
                self.regs[register] = frame[1]
        elif command == 0xA0:
            self.tx_fifo.append(frame[1:])
        elif command == 0xE1:
            self.tx_fifo.clear()

    def _ce_rising(self, _pin: Pin, _level: int) -> None:
        config = self.regs[0x00]
        if not config & 0x02 or config & 0x01 or not self.tx_fifo:  # powered-up transmitter
            return
        rate = 250_000 if self.regs[0x06] & 0x20 else (2_000_000 if self.regs[0x06] & 0x08
                                                       else 1_000_000)
        on_air_ns = self.AIR_BITS_32 * 1_000_000_000 // rate
        self.clock.schedule_after(self.SETTLING_NS + on_air_ns, self._sent,
                                  self.tx_fifo.pop(0))

    def _sent(self, payload: bytes) -> None:
        self.sent.append(payload)
        self.regs[0x07] |= 0x20  # TX_DS
        self.irq.drive(0)
