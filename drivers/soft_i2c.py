"""Bit-banged IIC master over two GPIO lines, in the two styles of common STM32F103 code.

Both present the HAL ``I2CMaster`` protocol (``write``, ``read``, ``write_read``) built from the
primitives such firmware has: start, send byte, wait for ACK, read byte, ACK/NACK, stop.

``DelayUsI2C`` follows the ALIENTEK ``myiic.c`` structure: SDA switches between output and input
(``set_direction``) around every ACK and read, and each half bit is a ``delay_us(n)`` call.
``DelayLoopI2C`` follows the GY-80/GY-85 demo code: SDA stays an open-drain output released by
writing 1, and every wait is one ``I2C_delay()``, an empty countdown loop run as the compute
routine :data:`DELAY_ROUTINE` (its duration is whatever that code costs on the MCU).

Beyond the published code: a START first checks that SDA is idle and, if a device holds it low,
runs the nine-clock bus recovery (up to nine SCL pulses until SDA is released, then STOP); with
``clock_stretching=True`` every SCL release waits until SCL really is high. Every wait is bounded:
``ack_polls`` reads of SDA for an ACK, ``stretch_timeout_us`` for a stretched clock.
"""

from __future__ import annotations

import errno
from dataclasses import dataclass, fields
from typing import Protocol

from drivers.hal import EREMOTEIO, Compute, Delay

DELAY_ROUTINE = "soft_i2c.delay"
RECOVERY_CLOCKS = 9


class BidirectionalLine(Protocol):
    """A GPIO line whose direction the firmware switches (an STM32 pin's CRL/CRH mode)."""

    value: int

    def set_direction(self, direction: str) -> None: ...


def delay_loop(count: int) -> None:
    """The GY-80 demo's I2C_delay(): count down an (unused) variable to zero."""
    while count:
        count -= 1


@dataclass(frozen=True)
class MyiicDelays:
    """``delay_us`` arguments of myiic.c's phases, in microseconds."""

    start: int = 4
    stop: int = 4
    wait_ack: int = 1
    ack: int = 2
    write_bit: int = 2
    read_low: int = 2
    read_high: int = 1

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if not isinstance(value, int) or isinstance(value, bool) or value < 1:
                raise ValueError(f"delays.{f.name}={value!r} is not allowed: an integer >= 1 us")


def _check_count(name: str, value: int, low: int) -> int:
    if not isinstance(value, int) or isinstance(value, bool) or value < low:
        raise ValueError(f"{name}={value!r} is not allowed: an integer >= {low}")
    return value


def _check_length(length: int) -> None:
    # a device addressed for reading drives its first bit at once: a read must take a byte
    if not isinstance(length, int) or isinstance(length, bool) or length < 1:
        raise ValueError(f"length={length!r} is not allowed: an integer >= 1 byte")


class _BitBangMaster:
    """Transactions from primitives; subclasses provide the primitives of their code style."""

    wait_ack_stops = False  # True when a failed wait_ack has already sent STOP

    def __init__(self, scl: BidirectionalLine, sda: BidirectionalLine, delay: Delay, *,
                 clock_stretching: bool = False, stretch_timeout_us: int = 1000,
                 ack_polls: int = 250) -> None:
        self.scl = scl
        self.sda = sda
        self.delay = delay
        self.clock_stretching = bool(clock_stretching)
        self.stretch_timeout_us = _check_count("stretch_timeout_us", stretch_timeout_us, 1)
        self.ack_polls = _check_count("ack_polls", ack_polls, 1)
        self.recoveries = 0

    # -- HAL I2CMaster --------------------------------------------------------------------------
    def write(self, address: int, data: bytes) -> None:
        self.start()
        self._address(address, read=False)
        self._send_all(address, data)
        self.stop()

    def read(self, address: int, length: int) -> bytes:
        _check_length(length)
        self.start()
        self._address(address, read=True)
        result = self._receive(length)
        self.stop()
        return result

    def write_read(self, address: int, data: bytes, length: int) -> bytes:
        _check_length(length)
        self.start()
        self._address(address, read=False)
        self._send_all(address, data)
        self.start()
        self._address(address, read=True)
        result = self._receive(length)
        self.stop()
        return result

    def _address(self, address: int, read: bool) -> None:
        self.send_byte((address << 1) | (1 if read else 0))
        if not self.wait_ack():
            self._nack(address, "address")

    def _send_all(self, address: int, data: bytes) -> None:
        for index, byte in enumerate(data):
            self.send_byte(byte)
            if not self.wait_ack():
                self._nack(address, f"data byte {index}")

    def _nack(self, address: int, phase: str) -> None:
        """End the transaction after a NACK (STOP unless wait_ack sent it) and raise."""
        if not self.wait_ack_stops:
            self.stop()
        raise OSError(EREMOTEIO, f"no ACK from 0x{address:02X} ({phase})")

    def _receive(self, length: int) -> bytes:
        out = bytearray(length)
        last = length - 1
        for i in range(length):
            out[i] = self.read_byte(ack=i < last)
        return bytes(out)

    # -- shared pieces --------------------------------------------------------------------------
    def _scl_up(self) -> None:
        """Release SCL; with clock stretching, wait (bounded) until it is really high."""
        scl = self.scl
        scl.value = 1
        if self.clock_stretching:
            waited = 0
            while not scl.value:
                if waited >= self.stretch_timeout_us:
                    raise OSError(errno.ETIMEDOUT,
                                  f"SCL held low for more than {self.stretch_timeout_us} us")
                self.delay.delay_us(1)
                waited += 1

    def _bus_held(self) -> None:
        """SDA is low before a START: clock the stuck device out of its byte, then STOP."""
        self.recoveries += 1
        scl, sda = self.scl, self.sda
        for _ in range(RECOVERY_CLOCKS):
            scl.value = 0
            self.delay.delay_us(5)
            scl.value = 1
            self.delay.delay_us(5)
            if sda.value:
                break
        else:
            raise OSError(errno.EIO, f"SDA held low after {RECOVERY_CLOCKS} recovery clocks")
        self._recovery_stop()

    def _recovery_stop(self) -> None:
        scl, sda = self.scl, self.sda
        scl.value = 0
        self.delay.delay_us(5)
        sda.value = 0
        self.delay.delay_us(5)
        scl.value = 1
        self.delay.delay_us(5)
        sda.value = 1
        self.delay.delay_us(5)

    # -- primitives (subclasses) ----------------------------------------------------------------
    def start(self) -> None:
        raise NotImplementedError

    def stop(self) -> None:
        raise NotImplementedError

    def send_byte(self, byte: int) -> None:
        raise NotImplementedError

    def wait_ack(self) -> bool:
        raise NotImplementedError

    def read_byte(self, ack: bool) -> int:
        raise NotImplementedError


class DelayUsI2C(_BitBangMaster):
    """ALIENTEK ``myiic.c`` style: SysTick ``delay_us`` half bits, SDA direction switched."""

    wait_ack_stops = True  # myiic's IIC_Wait_Ack sends STOP when its polls run out

    def __init__(self, scl: BidirectionalLine, sda: BidirectionalLine, delay: Delay,
                 delays: MyiicDelays | None = None, **options: int | bool) -> None:
        super().__init__(scl, sda, delay, **options)
        self.delays = delays or MyiicDelays()
        scl.value = 1
        sda.set_direction("out")
        sda.value = 1

    def start(self) -> None:
        sda, us = self.sda, self.delay.delay_us
        sda.set_direction("out")
        sda.value = 1
        if not sda.value:
            self._bus_held()
        self._scl_up()
        us(self.delays.start)
        sda.value = 0  # START: SDA falls while SCL is high
        us(self.delays.start)
        self.scl.value = 0

    def stop(self) -> None:
        sda, us = self.sda, self.delay.delay_us
        sda.set_direction("out")
        self.scl.value = 0
        sda.value = 0
        us(self.delays.stop)
        self._scl_up()
        sda.value = 1  # STOP: SDA rises while SCL is high
        us(self.delays.stop)

    def send_byte(self, byte: int) -> None:
        scl, sda, us, d = self.scl, self.sda, self.delay.delay_us, self.delays.write_bit
        sda.set_direction("out")
        scl.value = 0
        for shift in range(7, -1, -1):
            sda.value = (byte >> shift) & 1
            us(d)
            self._scl_up()
            us(d)
            scl.value = 0
            us(d)

    def wait_ack(self) -> bool:
        sda, us = self.sda, self.delay.delay_us
        sda.set_direction("in")
        sda.value = 1
        us(self.delays.wait_ack)
        self._scl_up()
        us(self.delays.wait_ack)
        polls = 0
        while sda.value:
            polls += 1
            if polls >= self.ack_polls:
                self.stop()
                return False
        self.scl.value = 0
        return True

    def read_byte(self, ack: bool) -> int:
        scl, sda, us = self.scl, self.sda, self.delay.delay_us
        low, high = self.delays.read_low, self.delays.read_high
        sda.set_direction("in")
        value = 0
        for _ in range(8):
            scl.value = 0
            us(low)
            self._scl_up()
            value = (value << 1) | (1 if sda.value else 0)
            us(high)
        scl.value = 0
        sda.set_direction("out")
        sda.value = 0 if ack else 1
        us(self.delays.ack)
        self._scl_up()
        us(self.delays.ack)
        scl.value = 0
        return value


class DelayLoopI2C(_BitBangMaster):
    """GY-80 demo style: open-drain SCL/SDA, every wait one ``I2C_delay()`` countdown loop."""

    def __init__(self, scl: BidirectionalLine, sda: BidirectionalLine, delay: Delay,
                 compute: Compute, loop_count: int = 6, **options: int | bool) -> None:
        super().__init__(scl, sda, delay, **options)
        self.compute = compute
        self.loop_count = _check_count("loop_count", loop_count, 0)
        scl.value = 1
        sda.value = 1

    def _wait(self) -> None:
        self.compute.run(DELAY_ROUTINE, delay_loop, self.loop_count)

    def start(self) -> None:
        sda, wait = self.sda, self._wait
        sda.value = 1
        self._scl_up()
        wait()
        if not sda.value:
            self._bus_held()
        sda.value = 0  # START: SDA falls while SCL is high
        wait()
        if sda.value:
            raise OSError(errno.EIO, "SDA did not go low for START")
        sda.value = 0
        wait()

    def stop(self) -> None:
        scl, sda, wait = self.scl, self.sda, self._wait
        scl.value = 0
        wait()
        sda.value = 0
        wait()
        self._scl_up()
        wait()
        sda.value = 1  # STOP: SDA rises while SCL is high
        wait()

    def _ack_clock(self, level: int) -> None:
        scl, wait = self.scl, self._wait
        scl.value = 0
        wait()
        self.sda.value = level
        wait()
        self._scl_up()
        wait()
        scl.value = 0
        wait()

    def send_byte(self, byte: int) -> None:
        scl, sda, wait = self.scl, self.sda, self._wait
        for shift in range(7, -1, -1):
            scl.value = 0
            wait()
            sda.value = (byte >> shift) & 1
            wait()
            self._scl_up()
            wait()
        scl.value = 0

    def wait_ack(self) -> bool:
        scl, sda, wait = self.scl, self.sda, self._wait
        scl.value = 0
        wait()
        sda.value = 1
        wait()
        self._scl_up()
        wait()
        acked = not sda.value
        scl.value = 0
        wait()
        return acked

    def read_byte(self, ack: bool) -> int:
        scl, sda, wait = self.scl, self.sda, self._wait
        sda.value = 1
        value = 0
        for _ in range(8):
            scl.value = 0
            wait()
            self._scl_up()
            wait()
            value = (value << 1) | (1 if sda.value else 0)
        scl.value = 0
        self._ack_clock(0 if ack else 1)
        return value
