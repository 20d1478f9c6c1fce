"""Line-level IIC: SCL and SDA as open-drain wires, decoded into the calls chips already answer.

The fidelity mode for driver developers: the firmware toggles two GPIO lines (bit-banged IIC,
:mod:`drivers.soft_i2c`) and :class:`I2CLines` watches their levels the way every device on a
real bus does (UM10204 section 3.1): SDA falling while SCL is high is a START (a repeated START
inside a transaction), SDA rising while SCL is high a STOP; a data bit is sampled on each SCL
rising edge and may change only while SCL is low; the ninth clock of each byte carries the
ACK (SDA low) or NACK (SDA high) of the receiver. The decoded phases become the same
:class:`~emulator.i2c.I2CTarget` calls :class:`~emulator.i2c.I2CBus` makes: ``i2c_start(read)``
for an address (its result is the ACK), ``i2c_write`` for each written byte (its result the
ACK), ``i2c_read`` for each byte the master clocks out, ``i2c_stop`` at STOP or when a repeated
START addresses another device. Bytes are passed one by one, as the silicon shifts them.

Wires are wired-AND: a line is high unless the master or a device pulls it low. The master's SDA
direction ("out": the output latch drives the line, 0 pulls low and 1 releases; "in": released)
and every access cost MCU time (:class:`LineCosts`, from the MCU model), so line-level time is
the sum of what the firmware's code does, like the transaction-level model of
:mod:`emulator.soft_i2c`.

Faults and device behaviour: ``stretch(address, ns)`` makes a device hold SCL low for ``ns``
after the ACK clock of every byte (clock stretching, UM10204 3.1.9); ``stuck_sda_low`` shorts SDA
to ground. A master that does not wait for SCL to rise mis-clocks a stretching device, as on
hardware.
"""

from __future__ import annotations

from dataclasses import dataclass

from .clock import VirtualClock
from .errors import ConfigError, check_choice
from .i2c import I2CMessage, I2CTarget, I2CTransaction, check_address
from .mcu import MCU

IDLE, ADDRESS, ACK_OUT, WRITE, READ, MASTER_ACK, IGNORE = range(7)


@dataclass(frozen=True)
class LineCosts:
    """MCU time of one master access to a line, in picoseconds."""

    write_ps: int = 0
    read_ps: int = 0
    mode_ps: int = 0

    @classmethod
    def from_mcu(cls, mcu: MCU) -> LineCosts:
        return cls(mcu.gpio_write_ps, mcu.gpio_read_ps, mcu.gpio_mode_ps)


class MasterLine:
    """The MCU's pin on SCL or SDA (HAL ``GPIOLine`` with ``set_direction``)."""

    __slots__ = ("_bus", "_is_sda", "direction", "latch", "name")

    def __init__(self, bus: I2CLines, name: str, is_sda: bool) -> None:
        self._bus = bus
        self.name = name
        self._is_sda = is_sda
        self.direction = "out"
        self.latch = 1

    @property
    def value(self) -> int:
        bus = self._bus
        bus.spend(bus.costs.read_ps)
        return bus.sda if self._is_sda else bus.scl

    @value.setter
    def value(self, level: int) -> None:
        bus = self._bus
        bus.spend(bus.costs.write_ps)
        self.latch = 1 if level else 0
        bus.update()

    def set_direction(self, direction: str) -> None:
        check_choice("direction", direction, ("in", "out"))
        bus = self._bus
        bus.spend(bus.costs.mode_ps)
        self.direction = direction
        bus.update()

    @property
    def driven_level(self) -> int:
        """What the master contributes to the wire (1 = released)."""
        return self.latch if self.direction == "out" else 1

    def __repr__(self) -> str:
        return f"<MasterLine {self.name} {self.direction} latch={self.latch}>"


class I2CLines:
    """One bit-banged IIC bus: two wires, the devices on them, and the decoder of their levels."""

    def __init__(self, clock: VirtualClock, costs: LineCosts | None = None,
                 name: str = "i2c-lines") -> None:
        self.clock = clock
        self.costs = costs or LineCosts()
        self.name = name
        self.devices: dict[int, I2CTarget] = {}
        self.scl_line = MasterLine(self, "SCL", False)
        self.sda_line = MasterLine(self, "SDA", True)
        self.scl = 1
        self.sda = 1
        self._carry_ps = 0
        self._stretch_ns: dict[int, int] = {}
        self._device_sda = 1
        self._device_scl = 1
        self._stuck_sda = False
        self.log: list[I2CTransaction] | None = None
        self.transactions = 0
        self.scl_rising_edges = 0
        self._reset_decoder()

    # -- wiring and faults ----------------------------------------------------------------------
    def attach(self, address: int, device: I2CTarget) -> None:
        check_address(address)
        if address in self.devices:
            raise ConfigError("address", address, f"a free address on {self.name}")
        self.devices[address] = device

    def stretch(self, address: int, ns: int) -> None:
        """The device at ``address`` holds SCL low ``ns`` after each byte's ACK clock (0: off)."""
        check_address(address)
        if not isinstance(ns, int) or isinstance(ns, bool) or ns < 0:
            raise ConfigError("ns", ns, "an integer number of nanoseconds >= 0")
        self._stretch_ns[address] = ns

    @property
    def stuck_sda_low(self) -> bool:
        return self._stuck_sda

    @stuck_sda_low.setter
    def stuck_sda_low(self, stuck: bool) -> None:
        self._stuck_sda = bool(stuck)
        self.update()

    def enable_log(self, enabled: bool = True) -> None:
        """Record each decoded transaction in ``self.log`` (as :class:`I2CTransaction`)."""
        self.log = [] if enabled else None

    # -- time -----------------------------------------------------------------------------------
    def spend(self, ps: int) -> None:
        if ps:
            ns, self._carry_ps = divmod(self._carry_ps + ps, 1000)
            self.clock.advance(ns)

    # -- the wires ------------------------------------------------------------------------------
    def update(self) -> None:
        """Recompute both wires from everyone's drive and decode any change."""
        scl = self.scl_line.driven_level & self._device_scl
        sda = self.sda_line.driven_level & self._device_sda & (0 if self._stuck_sda else 1)
        if scl != self.scl:
            self.scl = scl
            if scl:
                self._scl_rose()
            else:
                self._scl_fell()
            self.update()
        elif sda != self.sda:
            self.sda = sda
            if scl:
                if sda:
                    self._stop_condition()
                else:
                    self._start_condition()

    # -- the decoder ----------------------------------------------------------------------------
    def _reset_decoder(self) -> None:
        self._state = IDLE
        self._bits = 0
        self._shift = 0
        self._address = 0
        self._acked = False
        self._after_ack = IGNORE
        self._active: I2CTarget | None = None
        self._messages: list[list] = []
        self._start_ns = 0

    def _start_condition(self) -> None:
        if self._state == IDLE:
            self._start_ns = self.clock.now_ns
            self._messages = []
        self._state = ADDRESS
        self._bits = 0
        self._shift = 0
        self._device_sda = 1

    def _stop_condition(self) -> None:
        if self._active is not None:
            self._active.i2c_stop()
        if self._state != IDLE:
            self._finish_transaction()
        self._reset_decoder()

    def _finish_transaction(self) -> None:
        self.transactions += 1
        if self.log is None:
            return
        # messages hold [address, read, data, acked]; acked -1 marks a NACKed address
        messages = tuple(I2CMessage(a, r, bytes(d), max(n, 0)) for a, r, d, n in self._messages)
        nack = any(n < 0 or (not r and n < len(d)) for _, r, d, n in self._messages)
        clocks = 9 * sum(1 + len(m.data) for m in messages)
        self.log.append(I2CTransaction(self.name, self._start_ns, self.clock.now_ns, messages,
                                       clocks, nack))

    def _scl_rose(self) -> None:
        self.scl_rising_edges += 1
        state = self._state
        if state in (ADDRESS, WRITE):
            self._shift = (self._shift << 1) | self.sda
            self._bits += 1
        elif state == READ:
            self._bits += 1
        elif state == MASTER_ACK:
            self._acked = self.sda == 0

    def _scl_fell(self) -> None:
        state = self._state
        if state == ADDRESS and self._bits == 8:
            self._address_complete()
        elif state == WRITE and self._bits == 8:
            self._byte_written()
        elif state == ACK_OUT:
            self._device_sda = 1
            self._state = self._after_ack
            self._bits = 0
            self._shift = 0
            if self._state == READ:
                self._next_read_byte()
            self._maybe_stretch()
        elif state == READ:
            if self._bits < 8:
                self._device_sda = (self._shift >> (7 - self._bits)) & 1
            else:
                self._device_sda = 1
                self._state = MASTER_ACK
        elif state == MASTER_ACK:
            if self._acked:
                self._state = READ
                self._bits = 0
                self._next_read_byte()
                self._maybe_stretch()
            else:
                self._state = IGNORE

    def _address_complete(self) -> None:
        byte = self._shift
        address, read = byte >> 1, bool(byte & 1)
        device = self.devices.get(address)
        if self._active is not None and self._active is not device:
            self._active.i2c_stop()
        acked = device is not None and device.i2c_start(read)
        self._active = device if acked else None
        self._address = address
        self._messages.append([address, read, bytearray(), 0 if acked else -1])
        self._after_ack = (READ if read else WRITE) if acked else IGNORE
        self._state = ACK_OUT
        self._device_sda = 0 if acked else 1

    def _byte_written(self) -> None:
        byte = self._shift
        device = self._active
        acked = device is not None and device.i2c_write(bytes((byte,))) >= 1
        message = self._messages[-1]
        message[2].append(byte)
        if acked:
            message[3] += 1
        self._after_ack = WRITE if acked else IGNORE
        self._state = ACK_OUT
        self._device_sda = 0 if acked else 1

    def _next_read_byte(self) -> None:
        device = self._active
        byte = device.i2c_read(1)[0] if device is not None else 0xFF
        self._shift = byte
        message = self._messages[-1]
        message[2].append(byte)
        message[3] += 1
        self._device_sda = (byte >> 7) & 1

    def _maybe_stretch(self) -> None:
        ns = self._stretch_ns.get(self._address, 0) if self._active is not None else 0
        if ns and self._state in (READ, WRITE):
            self._device_scl = 0
            self.clock.schedule_after(ns, self._release_scl)

    def _release_scl(self) -> None:
        self._device_scl = 1
        self.update()

    def __repr__(self) -> str:
        return (f"<I2CLines {self.name}: SCL={self.scl} SDA={self.sda} "
                f"devices {[f'0x{a:02X}' for a in sorted(self.devices)]}>")
