"""Every chip answers the line-level bus exactly as it answers the transaction-level bus.

Parametrised over the IIC register chips importable from ``emulator.chips`` (a chip declares
its IIC address as ``i2c_address`` and gives its front end with ``i2c_port()``) and
the test chip of these tests. The same script runs on both buses: every readable register read
alone, bursts over the whole map, and every writable register written back with the value it
holds (exercising the write path without changing the chip's mode). Results, register state,
misuse reports and the time of each access must agree (time within 2 %).
"""

from __future__ import annotations

import importlib
import pkgutil

import pytest

import emulator.chips
from emulator.chips.base import I2CRegisterPort, RegisterChip
from emulator.regmap import Access
from hil.profiles import BusConfig

from .helpers import BlockChip, bus_mcu, line_master_with, transaction_bus_with

SETTLE_NS = 100_000_000  # past every power-on transient (HMC5883L first result ~56 ms)


def _chip_classes() -> list[type]:
    found = [BlockChip]
    for info in pkgutil.iter_modules(emulator.chips.__path__):
        module = importlib.import_module(f"emulator.chips.{info.name}")
        for obj in vars(module).values():
            if (isinstance(obj, type) and issubclass(obj, RegisterChip)
                    and obj.__module__ == module.__name__
                    and getattr(obj, "register_map", None) is not None
                    and hasattr(obj, "i2c_port")):
                found.append(obj)
    return found


CHIPS = _chip_classes()


def _port(chip: RegisterChip):
    address = getattr(chip, "i2c_address", None)
    assert isinstance(address, int), (
        f"{type(chip).__name__} declares no IIC address: give it an int 'i2c_address'")
    factory = getattr(chip, "i2c_port", None)
    return address, factory() if factory is not None else I2CRegisterPort(chip, address)


def _script(regmap) -> list[tuple]:
    steps = []
    for reg in regmap:
        if reg.access not in (Access.WO, Access.RSVD):
            steps.append(("read", reg.addr, 1))
    steps.extend(("read", start, 6) for start in range(0, regmap.size, 6))
    for reg in regmap:
        if reg.access is Access.RW and reg.w1c == 0:
            steps.append(("write_back", reg.addr))
    return steps


def _run(bus, chip, clock, address, steps):
    clock.advance(SETTLE_NS)
    out = []
    for step in steps:
        t0 = clock.now_ns
        if step[0] == "read":
            out.append(bus.write_read(address, bytes((step[1],)), step[2]))
        else:
            value = chip.regs.peek(step[1])
            bus.write(address, bytes((step[1], value)))
            out.append(None)
        out.append(clock.now_ns - t0)
    return out


@pytest.mark.parametrize("chip_class", CHIPS, ids=[c.part for c in CHIPS])
@pytest.mark.parametrize("bus_config", [BusConfig("alientek"), BusConfig("gy80", loop_count=6)],
                         ids=["alientek", "gy80"])
def test_chip_works_identically_on_both_buses(chip_class, bus_config):
    mcu_t, mcu_l = bus_mcu(bus_config), bus_mcu(bus_config)
    chip_t, chip_l = chip_class(mcu_t.clock), chip_class(mcu_l.clock)
    address, port_t = _port(chip_t)
    _, port_l = _port(chip_l)
    tx = transaction_bus_with(mcu_t, bus_config, {address: port_t})
    _, master = line_master_with(mcu_l, bus_config, {address: port_l})
    steps = _script(chip_class.register_map)
    on_tx = _run(tx, chip_t, mcu_t.clock, address, steps)
    on_lines = _run(master, chip_l, mcu_l.clock, address, steps)
    for step_index, (a, b) in enumerate(zip(on_tx, on_lines, strict=True)):
        if isinstance(a, int):
            assert b == pytest.approx(a, rel=0.02), steps[step_index // 2]
        else:
            assert a == b, steps[step_index // 2]
    assert chip_t.regs.values == chip_l.regs.values
    assert chip_t.misuse.messages() == chip_l.misuse.messages()
