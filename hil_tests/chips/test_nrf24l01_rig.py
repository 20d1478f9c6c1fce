"""Bench pieces for the nRF24L01 tests: radios on SPI buses with CE/IRQ lines, raw register
access, media that record or drop chosen packets, and the datasheet's timing formulas written out
independently of the model (nrf24l01.md §3.3, §4.4).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import pytest

from emulator.chips.nrf24l01 import NRF24L01
from emulator.clock import VirtualClock
from emulator.errors import MisuseLog
from emulator.gpio import Pin
from emulator.radio.air import AirPacket, PerfectMedium
from emulator.spi import SPIBus

US = 1000
T_STBY2A_NS = 130 * US   # §3.3
TPD2STBY_NS = 1500 * US  # §3.3, crystal

# registers and bits used by the tests (§2, §8)
CONFIG, EN_AA, EN_RXADDR, SETUP_AW, SETUP_RETR, RF_CH, RF_SETUP, STATUS = range(8)
OBSERVE_TX, RPD, RX_ADDR_P0, RX_ADDR_P1 = 0x08, 0x09, 0x0A, 0x0B
TX_ADDR, RX_PW_P0, FIFO_STATUS, DYNPD, FEATURE = 0x10, 0x11, 0x17, 0x1C, 0x1D
PWR_UP, PRIM_RX, EN_CRC, CRCO = 0x02, 0x01, 0x08, 0x04
RX_DR, TX_DS, MAX_RT = 0x40, 0x20, 0x10
RATE_BITS = {250_000: 0x20, 1_000_000: 0x00, 2_000_000: 0x08}


def bits_on_air(aw: int, payload: int, crc: int, esb: bool = True) -> int:
    """Preamble + address + PCF + payload + CRC bits (§4.1, §4.4)."""
    return 8 * (1 + aw + payload + crc) + (9 if esb else 0)


def toa_ns(aw: int, payload: int, crc: int, rate_bps: int, esb: bool = True) -> int:
    return bits_on_air(aw, payload, crc, esb) * 10**9 // rate_bps


@dataclass
class Radio:
    chip: NRF24L01
    bus: SPIBus
    ce: Pin
    irq: Pin
    cs: int = 0

    def cmd(self, *data: int) -> bytes:
        return self.bus.transfer(self.cs, bytes(data))

    def status(self) -> int:
        return self.cmd(0xFF)[0]

    def wreg(self, reg: int, *data: int) -> int:
        return self.cmd(0x20 | reg, *data)[0]

    def rreg(self, reg: int, n: int = 1) -> bytes:
        return self.cmd(reg, *([0xFF] * n))[1:]

    def r8(self, reg: int) -> int:
        return self.rreg(reg)[0]

    def load(self, payload: bytes, opcode: int = 0xA0) -> int:
        return self.cmd(opcode, *payload)[0]

    def read_payload(self, n: int) -> bytes:
        return self.cmd(0x61, *([0xFF] * n))[1:]

    def pulse(self, us: float = 10) -> None:
        self.ce.value = 1
        self.chip.clock.advance(round(us * US))
        self.ce.value = 0


def make_radio(clock: VirtualClock, medium, name: str = "radio", *, variant: str = "nrf24l01+",
               hz: int = 8_000_000, misuse: MisuseLog | None = None, **options) -> Radio:
    bus = SPIBus(clock, name=f"{name}.spi", hz=hz, misuse=misuse)
    chip = NRF24L01(clock, medium, variant=variant, name=name, misuse=misuse, **options)
    bus.attach(0, chip.port, mode=0)
    ce = Pin(f"{name}.CE", clock, "out")
    irq = Pin(f"{name}.IRQ", clock, "in", level=1)
    chip.connect_pin("CE", ce)
    chip.connect_pin("IRQ", irq)
    return Radio(chip, bus, ce, irq)


def setup(radio: Radio, *, rate: int = 1_000_000, channel: int = 10, aw: int = 5,
          address: bytes = b"\x01\x02\x03\x04\x05", crc: int = 2, auto_ack: bool = True,
          ard_us: int = 500, arc: int = 3, width: int | None = 4, dynamic: bool = False,
          ack_payloads: bool = False, no_ack_cmd: bool = False, power_up: bool = True) -> None:
    """Program one radio by raw register writes, the way firmware does (§6.1)."""
    r = radio
    config = (EN_CRC | (CRCO if crc == 2 else 0)) if crc else 0
    r.wreg(CONFIG, config)
    r.wreg(SETUP_AW, aw - 2)
    r.wreg(TX_ADDR, *address[:aw])
    r.wreg(RX_ADDR_P0, *address[:aw])
    r.wreg(EN_RXADDR, 0x01)
    r.wreg(EN_AA, 0x3F if auto_ack else 0x00)
    r.wreg(SETUP_RETR, (ard_us // 250 - 1) << 4 | arc)
    r.wreg(RF_CH, channel)
    r.wreg(RF_SETUP, RATE_BITS[rate] | 0x06)
    for pipe in range(6):
        r.wreg(RX_PW_P0 + pipe, 0 if dynamic else (width or 0))
    feature = (0x04 if dynamic else 0) | (0x02 if ack_payloads else 0) | (0x01 if no_ack_cmd
                                                                          else 0)
    if r.chip.variant == "nrf24l01+" or feature:
        if r.chip.variant == "nrf24l01":
            r.cmd(0x50, 0x73)  # the original part locks DYNPD/FEATURE until ACTIVATE (§1.4)
        r.wreg(DYNPD, 0x3F if dynamic else 0)
        r.wreg(FEATURE, feature)
    r.wreg(STATUS, 0x70)
    r.cmd(0xE1)
    r.cmd(0xE2)
    if power_up:
        r.wreg(CONFIG, config | PWR_UP)


def settle(clock: VirtualClock, ns: int = TPD2STBY_NS) -> None:
    clock.advance(ns)


def listen(radio: Radio) -> None:
    """PRX with CE high; the caller lets RX settling pass."""
    radio.wreg(CONFIG, radio.r8(CONFIG) | PRIM_RX | PWR_UP)
    radio.ce.value = 1


class ScriptedMedium(PerfectMedium):
    """A lossless medium that records every packet and drops those ``drop`` picks.

    ``drop(packet, receiver, index)`` sees each (packet, receiving radio) pair; ``index`` counts
    transmissions from 0. ``flip(packet, receiver, index)`` may return a bit position to invert.
    """

    def __init__(self, clock: VirtualClock,
                 drop: Callable[[AirPacket, object, int], bool] | None = None,
                 flip: Callable[[AirPacket, object, int], int | None] | None = None,
                 rx_power_dbm: float = -40.0) -> None:
        super().__init__(clock, rx_power_dbm)
        self.drop = drop
        self.flip = flip
        self.log: list[AirPacket] = []
        self.dropped: list[tuple[int, object]] = []

    def transmit(self, packet: AirPacket) -> None:
        index = len(self.log)
        self.log.append(packet)
        self.packets += 1
        for radio in self.radios:
            if radio is packet.sender:
                continue
            if self.drop is not None and self.drop(packet, radio, index):
                self.dropped.append((index, radio))
                continue
            bits = packet.bits
            if self.flip is not None:
                position = self.flip(packet, radio, index)
                if position is not None:
                    mutable = bytearray(bits)
                    mutable[position // 8] ^= 0x80 >> position % 8
                    bits = bytes(mutable)
            self.clock.schedule_at(packet.end_ns, radio.on_air, packet, bits, self.rx_power_dbm)

    def sent_by(self, radio: Radio) -> list[AirPacket]:
        return [p for p in self.log if p.sender is radio.chip]


def is_ack(packet: AirPacket) -> bool:
    """An ACK from a PRX carries the PCF length of its ACK payload; the tests use empty ACKs."""
    return packet.sender.regs.values[CONFIG] & PRIM_RX == 1


@pytest.fixture
def clock() -> VirtualClock:
    return VirtualClock()


def test_scripted_medium_drops_only_what_it_is_told(clock):
    medium = ScriptedMedium(clock, drop=lambda p, rx, i: i == 1)
    a = make_radio(clock, medium, "a")
    b = make_radio(clock, medium, "b")
    for r in (a, b):
        setup(r, auto_ack=False, crc=1)
    settle(clock)
    listen(b)
    clock.advance(T_STBY2A_NS)
    for value in (1, 2, 3):
        a.load(bytes([value] * 4))
        a.pulse()
        clock.advance(1000 * US)
    got = [b.read_payload(4) for _ in range(3)]
    assert got == [b"\x01" * 4, b"\x03" * 4, b"\x00" * 4]
    assert medium.dropped == [(1, b.chip)]
    assert len(medium.log) == 3


def test_timing_formula_matches_the_reference_table():
    # §4.4 table: AW 5, CRC 2: 0 B -> 73 bits, 32 B -> 329 bits; AW 3, CRC 1, 0 B -> 49 bits
    assert bits_on_air(5, 0, 2) == 73
    assert bits_on_air(5, 32, 2) == 329
    assert bits_on_air(3, 0, 1) == 49
    assert toa_ns(5, 32, 2, 250_000) == 1316 * US
