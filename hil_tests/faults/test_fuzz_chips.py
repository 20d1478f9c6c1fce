"""Every chip's register interface under arbitrary IIC transactions and SPI frames: nothing but
the documented NackError (for an address nobody answers), and the invariants hold."""

from __future__ import annotations

import pytest
from hypothesis import strategies as st

from emulator.chips.adxl345 import ADXL345
from emulator.chips.base import I2CRegisterPort
from emulator.chips.hmc5883l import HMC5883L
from emulator.chips.l3g4200d import L3G4200D
from emulator.clock import VirtualClock
from emulator.errors import NackError
from emulator.i2c import I2CBus, I2CTiming
from emulator.regmap import Access
from emulator.spi import SPIBus

from .fuzzing import quick_and_long

SETTLED = -10**9
CHIPS = {
    # name: (factory, IIC address, ID register, ID bytes, SPI ID command or None)
    "adxl345": (lambda c: ADXL345(c), 0x53, 0x00, b"\xe5", 0x80),
    "l3g4200d": (lambda c: L3G4200D(c, power_on_ns=SETTLED), 0x69, 0x0F, b"\xd3", 0x8F),
    "hmc5883l": (lambda c: HMC5883L(c, power_on_ns=SETTLED), 0x1E, 0x0A, b"H43", None),
}


def _i2c(name):
    factory, address, _, _, _ = CHIPS[name]
    clock = VirtualClock()
    bus = I2CBus(clock, I2CTiming.hardware(400_000))
    chip = factory(clock)
    bus.attach(address, I2CRegisterPort(chip, address))
    return clock, bus, chip, address


def _payload(size):
    register_first = st.builds(lambda reg, rest: bytes([reg]) + rest, st.integers(0, 0x3F),
                               st.binary(max_size=size))
    return st.one_of(register_first, st.binary(max_size=size))


def _address(own):
    return st.one_of(st.just(own), st.just(own), st.integers(0x08, 0x77))


OPERATIONS = st.lists(st.one_of(
    st.tuples(st.just("write"), st.integers(0, 2), _payload(10)),
    st.tuples(st.just("read"), st.integers(0, 2), st.integers(0, 12)),
    st.tuples(st.just("write_read"), st.integers(0, 2), _payload(2).filter(bool),
              st.integers(1, 12)),
    st.tuples(st.just("advance"), st.integers(0, 30_000_000)),
), max_size=25)
OTHER = st.integers(0x08, 0x77)


def _i2c_property(name, operations, other):
    clock, bus, chip, own = _i2c(name)
    _, _, id_register, identity, _ = CHIPS[name]
    for op in operations:
        kind = op[0]
        if kind == "advance":
            before = clock.now_ns
            clock.advance(op[1])
            assert clock.now_ns == before + op[1]
            continue
        address = own if op[1] else other
        before = clock.now_ns
        try:
            if kind == "write":
                bus.write(address, op[2])
            elif kind == "read":
                assert len(bus.read(address, op[2])) == op[2]
            else:
                assert len(bus.write_read(address, op[2], op[3])) == op[3]
        except NackError:
            assert address != own  # the part itself always answers
        assert clock.now_ns > before  # every transaction spends bus time
    assert bus.write_read(own, bytes((id_register,)), len(identity)) == identity
    assert len(bus.write_read(own, bytes((chip.output_registers[0] | (0x80 if name == "l3g4200d"
                                                                      else 0),)), 6)) == 6


_quick, _long = quick_and_long(operations=OPERATIONS, other=OTHER)(_i2c_property)
test_i2c_transactions = pytest.mark.parametrize("name", sorted(CHIPS))(_quick)
test_i2c_transactions_long = pytest.mark.parametrize("name", sorted(CHIPS))(_long)


# Bits a chip changes by itself right after a write (datasheet rules, not the register file's):
# L3G4200D CTRL_REG5 BOOT runs the trim reload and self-clears (section 3.6); HMC5883L MR's
# single-measurement mode ends in idle (section 2.3).
SELF_CHANGING = {("l3g4200d", "CTRL_REG5"), ("hmc5883l", "MR")}


def _plain_registers(name, chip):
    """Read/write registers a write then a read shows through the declared mask."""
    out = []
    for register in chip.register_map:
        if (register.access is Access.RW and not register.clear_on_read and not register.w1c
                and not hasattr(chip, f"on_read_{register.key}")
                and (name, register.name) not in SELF_CHANGING):
            out.append(register)
    return out


def _readback_property(name, writes):
    _, bus, chip, own = _i2c(name)
    plain = _plain_registers(name, chip)
    assert plain
    for index, value in writes:
        register = plain[index % len(plain)]
        old = bus.write_read(own, bytes((register.addr,)), 1)[0]
        bus.write(own, bytes((register.addr, value)))
        expected = (old & ~register.mask) | (value & register.mask)
        assert bus.write_read(own, bytes((register.addr,)), 1)[0] == expected, register.name


WRITES = st.lists(st.tuples(st.integers(0, 63), st.integers(0, 255)), min_size=1, max_size=20)
_quick, _long = quick_and_long(writes=WRITES)(_readback_property)
test_register_masks = pytest.mark.parametrize("name", sorted(CHIPS))(_quick)
test_register_masks_long = pytest.mark.parametrize("name", sorted(CHIPS))(_long)


SPI_CHIPS = sorted(n for n, spec in CHIPS.items() if spec[4] is not None)
FRAMES = st.lists(st.one_of(_payload(16).filter(bool), st.binary(min_size=1, max_size=20),
                            st.integers(0, 20_000_000)), max_size=25)


def _spi_property(name, frames):
    factory, _, _, identity, id_command = CHIPS[name]
    clock = VirtualClock()
    bus = SPIBus(clock, hz=5_000_000, mode=3)
    chip = factory(clock)
    bus.attach(0, chip.spi_port(), mode=3)
    for frame in frames:
        if isinstance(frame, int):
            clock.advance(frame)
            continue
        three_wire = chip.three_wire()
        out = bus.transfer(0, frame)
        assert len(out) == len(frame) and out[0] == 0xFF  # nothing is driven during the command
        if frame[0] & 0x80 and three_wire:
            assert out == b"\xff" * len(frame)  # the part answers on SDIO, not on this MISO
    answer = bus.transfer(0, bytes((id_command, 0)))[1:]
    assert answer == (b"\xff" if chip.three_wire() else identity)


_quick, _long = quick_and_long(frames=FRAMES)(_spi_property)
test_spi_frames = pytest.mark.parametrize("name", SPI_CHIPS)(_quick)
test_spi_frames_long = pytest.mark.parametrize("name", SPI_CHIPS)(_long)
