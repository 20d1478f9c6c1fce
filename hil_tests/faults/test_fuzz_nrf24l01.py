"""The nRF24L01+'s SPI command stream, fuzzed: two radios on one channel, arbitrary frames on
both, CE toggled, time passing. Nothing raises, and the status the chip shifts out first in every
frame agrees with its registers (datasheet section 8.3: STATUS bit 7 reads 0; TX_FULL in STATUS
and FIFO_STATUS; RX_P_NO = 111 exactly when the RX FIFO is empty).

Collected only where the nRF24L01+ emulator exists (``emulator.chips.nrf24l01``).
"""

from __future__ import annotations

import pytest
from hypothesis import strategies as st

from emulator.clock import VirtualClock
from emulator.gpio import Pin
from emulator.radio.air import PerfectMedium
from emulator.spi import SPIBus

from .fuzzing import quick_and_long

nrf24l01 = pytest.importorskip("emulator.chips.nrf24l01")

STATUS, FIFO_STATUS = 0x07, 0x17
R_REGISTER, NOP = 0x00, 0xFF
COMMANDS = [0x00, 0x20, 0x61, 0xA0, 0xE1, 0xE2, 0xE3, 0x60, 0xA8, 0xB0, 0x50, 0xFF]


def _radio(clock, medium, name):
    radio = nrf24l01.NRF24L01(clock, medium, name=name)
    bus = SPIBus(clock, name=f"{name}.spi0", hz=8_000_000, mode=0)
    bus.attach(0, radio.port, mode=0)
    ce = Pin(f"{name}.CE", clock, "out")
    radio.connect_pin("CE", ce)
    radio.connect_pin("IRQ", Pin(f"{name}.IRQ", clock, "in", level=1))
    return bus, ce


def _frame():
    command = st.one_of(st.sampled_from(COMMANDS),
                        st.integers(0, 0x1F).map(lambda a: 0x20 | a),
                        st.integers(0, 0x1F), st.integers(0, 255))
    return st.builds(lambda c, rest: bytes([c]) + rest, command, st.binary(max_size=33))


STEPS = st.lists(st.one_of(
    st.tuples(st.just("frame"), st.integers(0, 1), _frame()),
    st.tuples(st.just("ce"), st.integers(0, 1), st.integers(0, 1)),
    st.tuples(st.just("advance"), st.integers(0, 5_000_000)),
), max_size=30)


def _check_status(bus):
    status = bus.transfer(0, bytes((NOP,)))[0]
    assert status & 0x80 == 0
    fifo = bus.transfer(0, bytes((R_REGISTER | FIFO_STATUS, NOP)))[1]
    assert bool(status & 0x01) == bool(fifo & 0x20)  # TX_FULL
    assert ((status >> 1) & 7 == 7) == bool(fifo & 0x01)  # RX_P_NO = 111 <=> RX_EMPTY
    assert bus.transfer(0, bytes((R_REGISTER | STATUS, NOP)))[1] == \
        bus.transfer(0, bytes((NOP,)))[0]


def _stream_property(steps):
    clock = VirtualClock()
    medium = PerfectMedium(clock)
    radios = [_radio(clock, medium, "uav"), _radio(clock, medium, "ground")]
    for step in steps:
        if step[0] == "advance":
            clock.advance(step[1])
            continue
        bus, ce = radios[step[1]]
        if step[0] == "ce":
            ce.value = step[2]
            continue
        out = bus.transfer(0, step[2])
        assert len(out) == len(step[2]) and out[0] & 0x80 == 0
        _check_status(bus)
    clock.advance(10_000_000)
    for bus, _ in radios:
        _check_status(bus)


test_spi_command_stream, test_spi_command_stream_long = quick_and_long(steps=STEPS)(
    _stream_property)
