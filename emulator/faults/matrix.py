"""The fault matrix: every register of a chip's map times {NACK, stuck, garbage, delayed}.

For driver developers: parametrise a driver test over :func:`fault_matrix` and check that each
case ends in a defined outcome (a value, or an exception the driver documents), never a hang or
an exception nobody documented::

    @pytest.mark.parametrize("fault", fault_matrix(HMC5883L), ids=lambda f: f.name)
    def test_driver_survives(fault): ...
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import Any

from ..chips.base import RegisterChip
from ..clock import VirtualClock
from ..errors import ConfigError
from ..regmap import Access, RegisterMap
from .registers import RegisterDelay, RegisterFault, RegisterGarbage, RegisterNack, RegisterStuck
from .timing import FaultTiming

MATRIX_KINDS = {"nack": RegisterNack, "stuck": RegisterStuck, "garbage": RegisterGarbage,
                "delayed": RegisterDelay}


def _describe(chip_factory: Any) -> tuple[RegisterMap, int | None]:
    """The register map and IIC address of the chip the factory makes."""
    regmap = getattr(chip_factory, "register_map", None)
    address = getattr(chip_factory, "ADDRESS", None)
    if isinstance(regmap, RegisterMap) and isinstance(address, int):
        return regmap, address
    chip = chip_factory(VirtualClock()) if callable(chip_factory) else None
    if not isinstance(chip, RegisterChip):
        raise ConfigError("chip_factory", chip_factory,
                          "a chip class, or a callable(clock) returning an emulated chip")
    address = getattr(chip, "i2c_address", getattr(chip, "ADDRESS", None))
    return chip.register_map, address if isinstance(address, int) else None


def fault_matrix(chip_factory: type[RegisterChip] | Callable[[VirtualClock], RegisterChip],
                 registers: Iterable[int | str] | None = None,
                 kinds: Iterable[str] = ("nack", "stuck", "garbage", "delayed"), *,
                 address: int | None = None, stuck_value: int | None = None,
                 stretch_us: float = 2000.0, timing: FaultTiming | None = None,
                 seed: int = 0) -> list[RegisterFault]:
    """One configured, not yet installed register fault per (register, kind).

    ``registers``: addresses or names (default: every declared, not reserved register of the
    map). ``address``: the chip's IIC address (default: the chip class's ``ADDRESS``, else the
    ``i2c_address`` of a chip the factory makes). ``stuck_value``: None freezes the register at
    the value it first reads. Each fault is named ``"<kind>@<register name>"`` (test ids);
    install it on the bus the chip's port is attached to.
    """
    regmap, own_address = _describe(chip_factory)
    chosen = _registers(regmap, registers)
    kinds = tuple(kinds)
    for kind in kinds:
        if kind not in MATRIX_KINDS:
            raise ConfigError("kinds", kind, "items from " + ", ".join(MATRIX_KINDS))
    address = own_address if address is None else address
    if address is None:
        raise ConfigError("address", None, "the chip's IIC address (the chip declares none)")
    cases: list[RegisterFault] = []
    for register in chosen:
        name = regmap.by_addr[register].name  # type: ignore[union-attr]
        for kind in kinds:
            label = f"{kind}@{name}"
            if kind == "stuck":
                fault: RegisterFault = RegisterStuck(address, register, value=stuck_value,
                                                     timing=timing, name=label, seed=seed)
            elif kind == "delayed":
                fault = RegisterDelay(address, register, stretch_us=stretch_us,
                                      timing=timing, name=label, seed=seed)
            else:
                fault = MATRIX_KINDS[kind](address, register, timing, name=label, seed=seed)
            cases.append(fault)
    return cases


def _registers(regmap: RegisterMap, registers: Iterable[int | str] | None) -> list[int]:
    if registers is None:
        return [r.addr for r in regmap if r.access is not Access.RSVD]
    out = []
    for register in registers:
        if isinstance(register, str):
            out.append(regmap[register].addr)
        elif isinstance(register, int) and 0 <= register < regmap.size \
                and regmap.by_addr[register] is not None:
            out.append(register)
        else:
            raise ConfigError("registers", register,
                              f"a declared register (address or name) of the {regmap.chip}")
    return out
