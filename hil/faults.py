"""The ``[[fault]]`` tables of a scenario: their schema, and the faults they put on a rig.

Every table has a ``kind`` (one of ``emulator.faults.FAULT_KINDS``), the timing keys ``at_s``,
``for_s``, ``every_s``, ``probability``, an optional ``name``, the keys saying where the fault
acts (``bus``, ``address``, ``chip``, ``cs``, ``port``, ``radio``) and the kind's own options.
:func:`validate_fault` is the validator for ``parse_scenario(..., fault_schema=validate_fault)``:
a table it refuses raises a one-line :class:`~hil.schema.ScenarioError` naming the file, the
table index, the key, the value and what is allowed. :func:`install_faults` builds the faults on
a rig from the validated tables and returns them in a :class:`~emulator.faults.FaultRegistry`.
docs/faults.md lists every kind with :func:`fault_schema_docs`.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

from emulator.chips.adxl345_map import REGISTER_MAP as ADXL345_MAP
from emulator.chips.base import RegisterChip
from emulator.chips.hmc5883l_map import HMC5883L_MAP
from emulator.chips.l3g4200d_regs import REGISTER_MAP as L3G4200D_MAP
from emulator.errors import ConfigError
from emulator.faults import (
    FAULT_KINDS,
    AddressNack,
    BiasStep,
    BrownOut,
    BurstLoss,
    ByteNack,
    ClockStretch,
    CorruptedBytes,
    Dropout,
    DroppedBytes,
    Fault,
    FaultRegistry,
    FaultTiming,
    FloatingMISO,
    FramingErrors,
    Interference,
    NoiseBurst,
    NotAnswering,
    OutOfRange,
    ReadBitErrors,
    RegisterDelay,
    RegisterGarbage,
    RegisterNack,
    RegisterStuck,
    Saturation,
    SPIBitErrors,
    StuckOutput,
    StuckSDA,
)
from emulator.faults.i2c import FaultedI2CTarget
from emulator.i2c import I2CBus
from emulator.regmap import RegisterMap

from .schema import Field, ScenarioError, schema_markdown, validate_table

CHIP_MAPS: dict[str, RegisterMap] = {"adxl345": ADXL345_MAP, "l3g4200d": L3G4200D_MAP,
                                     "hmc5883l": HMC5883L_MAP}
I2C_BUSES = ("uav.i2c1",)
SPI_BUSES = ("uav.spi0", "ground.spi0")
UART_PORTS = ("pc", "ground.uart1")
RADIOS = ("", "uav", "ground")

COMMON = {
    "kind": Field(str, choices=tuple(sorted(FAULT_KINDS)), help="what goes wrong"),
    "name": Field(str, "", help="name in the report (default: '<kind>#<table number>')"),
    "at_s": Field(float, 0.0, minimum=0.0, maximum=1e7, unit="s",
                  help="start of the first window"),
    "for_s": Field(float, None, minimum=0.0, maximum=1e7, unit="s",
                   help="window length (absent: to the end of the run)"),
    "every_s": Field(float, None, minimum=0.0, maximum=1e7, unit="s",
                     help="window period (absent: one window); needs for_s <= every_s"),
    "probability": Field(float, 1.0, minimum=0.0, maximum=1.0,
                         help="per opportunity (event faults) or per window (window faults)"),
}
ADDRESS = Field(int, minimum=0x08, maximum=0x77, help="7-bit IIC address of the device")
I2C_BUS = Field(str, "uav.i2c1", choices=I2C_BUSES, help="IIC bus")
CHIP = Field(str, choices=tuple(CHIP_MAPS), help="sensor chip of the rig")
SPI_BUS = Field(str, "uav.spi0", choices=SPI_BUSES, help="SPI bus")
CS = Field(int, 0, minimum=0, maximum=7, help="chip select")
PORT = Field(str, "pc", choices=UART_PORTS, help="receiving UART port")
RADIO = Field(str, "", choices=RADIOS, help="the radio ('': every radio)")
BITS = Field(int, 1, minimum=1, maximum=64, help="bits inverted per hit")
STRETCH = Field(float, 1000.0, minimum=0.001, maximum=1e7, unit="us",
                help="how long SCL is held low")
REGISTER = Field((int, str), help="register address or name")
VALUE = Field(int, None, minimum=0, maximum=255,
              help="value read (absent: the value first read in the window)")

KEYS: dict[str, dict[str, Field]] = {
    "i2c.nack_address": {"bus": I2C_BUS, "address": ADDRESS},
    "i2c.nack_byte": {"bus": I2C_BUS, "address": ADDRESS,
                      "byte": Field(int, 0, minimum=0, maximum=4095,
                                    help="position in the write message (0: register pointer)")},
    "i2c.read_bit_errors": {"bus": I2C_BUS, "address": ADDRESS, "bits": BITS},
    "i2c.clock_stretch": {"bus": I2C_BUS, "address": ADDRESS, "stretch_us": STRETCH},
    "i2c.stuck_sda": {"bus": I2C_BUS,
                      "hold": Field(bool, False, help="the cause lasts the window "
                                                      "(recovery helps only after it)")},
    "register.nack": {"chip": CHIP, "register": REGISTER},
    "register.stuck": {"chip": CHIP, "register": REGISTER, "value": VALUE},
    "register.garbage": {"chip": CHIP, "register": REGISTER},
    "register.delay": {"chip": CHIP, "register": REGISTER, "stretch_us": STRETCH},
    "sensor.stuck": {"chip": CHIP, "value": VALUE},
    "sensor.bias_step": {"chip": CHIP,
                         "bias": Field(list, items=float, minimum=-1e4, maximum=1e4,
                                       help="[x, y, z] added to the input (m/s^2, rad/s, "
                                            "gauss)")},
    "sensor.noise_burst": {"chip": CHIP,
                           "sigma": Field((float, list), items=float, minimum=0.0,
                                          maximum=1e4, help="standard deviation, one or "
                                                            "[x, y, z] (input unit)")},
    "sensor.saturation": {"chip": CHIP,
                          "axes": Field(str, "xyz", help="axes driven beyond full scale"),
                          "sign": Field(int, 1, choices=(1, -1), help="which rail"),
                          "level": Field(float, None, minimum=0.0, maximum=1e6,
                                         help="input level (absent: beyond every range)")},
    "sensor.dropout": {"chip": CHIP},
    "sensor.not_answering": {"chip": CHIP},
    "sensor.brown_out": {"chip": CHIP,
                         "id_value": Field(int, 0, minimum=0, maximum=255,
                                           help="what the identity registers read"),
                         "until": Field(str, "power_cycle", choices=("power_cycle", "window"),
                                        help="when the identity reads right again")},
    "spi.bit_errors": {"bus": SPI_BUS, "cs": CS,
                       "line": Field(str, "miso", choices=("miso", "mosi"), help="wire"),
                       "bits": BITS},
    "spi.floating_miso": {"bus": SPI_BUS, "cs": CS},
    "radio.burst_loss": {"radio": RADIO},
    "radio.interference": {"radio": RADIO,
                           "rf_channel": Field(int, minimum=0, maximum=125,
                                               help="RF channel hit (2400 + n MHz)"),
                           "duty": Field(float, 1.0, minimum=0.001, maximum=1.0,
                                         help="fraction of the window occupied"),
                           "burst_s": Field(float, 1e-3, minimum=1e-6, maximum=10.0, unit="s",
                                            help="mean foreign burst (duty < 1)")},
    "radio.out_of_range": {"radio": RADIO,
                           "distance_m": Field(float, 2000.0, minimum=0.01, maximum=1e6,
                                               unit="m", help="distance in the window")},
    "uart.framing": {"port": PORT},
    "uart.drop": {"port": PORT},
    "uart.corrupt": {"port": PORT, "bits": Field(int, 1, minimum=1, maximum=8,
                                                 help="bits inverted per byte")},
}


@dataclass(frozen=True)
class _Kind:
    """How a kind's table becomes a fault and where it goes."""

    build: Callable[..., Fault]
    options: tuple[str, ...]
    target: str


_KINDS: dict[str, _Kind] = {
    "i2c.nack_address": _Kind(AddressNack, ("address",), "bus"),
    "i2c.nack_byte": _Kind(ByteNack, ("address", "byte"), "bus"),
    "i2c.read_bit_errors": _Kind(ReadBitErrors, ("address", "bits"), "bus"),
    "i2c.clock_stretch": _Kind(ClockStretch, ("address", "stretch_us"), "bus"),
    "i2c.stuck_sda": _Kind(StuckSDA, ("hold",), "bus"),
    "register.nack": _Kind(RegisterNack, ("address", "register"), "chip_bus"),
    "register.stuck": _Kind(RegisterStuck, ("address", "register", "value"), "chip_bus"),
    "register.garbage": _Kind(RegisterGarbage, ("address", "register"), "chip_bus"),
    "register.delay": _Kind(RegisterDelay, ("address", "register", "stretch_us"), "chip_bus"),
    "sensor.stuck": _Kind(StuckOutput, ("address", "value"), "chip_bus"),
    "sensor.bias_step": _Kind(BiasStep, ("bias",), "chip"),
    "sensor.noise_burst": _Kind(NoiseBurst, ("sigma",), "chip"),
    "sensor.saturation": _Kind(Saturation, ("axes", "sign", "level"), "chip"),
    "sensor.dropout": _Kind(Dropout, (), "chip"),
    "sensor.not_answering": _Kind(NotAnswering, (), "chip"),
    "sensor.brown_out": _Kind(BrownOut, ("id_value", "until"), "chip"),
    "spi.bit_errors": _Kind(SPIBitErrors, ("cs", "line", "bits"), "spi"),
    "spi.floating_miso": _Kind(FloatingMISO, ("cs",), "spi"),
    "radio.burst_loss": _Kind(BurstLoss, ("receiver",), "channel"),
    "radio.interference": _Kind(Interference, ("rf_channel", "duty", "burst_s", "receiver"),
                                "channel"),
    "radio.out_of_range": _Kind(OutOfRange, ("distance_m", "radio"), "channel"),
    "uart.framing": _Kind(FramingErrors, (), "port"),
    "uart.drop": _Kind(DroppedBytes, (), "port"),
    "uart.corrupt": _Kind(CorruptedBytes, ("bits",), "port"),
}


def _timing(values: dict[str, Any], origin_s: float = 0.0) -> FaultTiming:
    return FaultTiming(values["at_s"] + origin_s, values["for_s"], values["every_s"],
                       values["probability"])


def validate_fault(source: str, index: int, table: Any) -> dict[str, Any]:
    """Check one ``[[fault]]`` table (``index`` from 0); return it with defaults filled in and
    ``name`` set. Refusals are one-line ScenarioErrors: ``<file>: [fault N] <key> = ...``."""
    table_name = f"fault {index + 1}"
    where = f"{source}: [{table_name}]"
    if not isinstance(table, dict):
        raise ScenarioError(where, f"expected a table, found {type(table).__name__}")
    only_kind = {k: v for k, v in table.items() if k == "kind"}
    kind = validate_table(source, table_name, only_kind, {"kind": COMMON["kind"]})["kind"]
    values = validate_table(source, table_name, table, {**COMMON, **KEYS[kind]})
    try:
        _timing(values)
    except ConfigError as error:
        raise ScenarioError(where, f"{error.argument} = {error.value!r} is not allowed: "
                                   f"{error.allowed}") from None
    _check_kind(where, kind, values)
    values["name"] = values["name"] or f"{kind}#{index + 1}"
    return values


def _check_kind(where: str, kind: str, values: dict[str, Any]) -> None:
    """What the generic schema cannot say: register names, vector lengths, axes."""
    if "register" in values:
        regmap = CHIP_MAPS[values["chip"]]
        register = values["register"]
        if isinstance(register, str):
            if register not in regmap.by_name:
                raise ScenarioError(where, f"register = {register!r} is not allowed: a register "
                                           f"of the {regmap.chip}: {', '.join(regmap.by_name)}")
            values["register"] = regmap.by_name[register].addr
        elif not 0 <= register < regmap.size or regmap.by_addr[register] is None:
            raise ScenarioError(where, f"register = {register!r} is not allowed: a declared "
                                       f"register address of the {regmap.chip}")
    for key in ("bias", "sigma"):
        if isinstance(values.get(key), list) and len(values[key]) != 3:
            raise ScenarioError(where, f"{key} = {values[key]!r} is not allowed: three numbers "
                                       "(x, y, z)")
    axes = values.get("axes")
    if axes is not None and (not axes or any(a not in "xyz" for a in axes)
                             or len(set(axes)) != len(axes)):
        raise ScenarioError(where, f"axes = {axes!r} is not allowed: distinct axes from 'xyz'")
    if values.get("for_s") == 0.0:
        raise ScenarioError(where, "for_s = 0.0 is not allowed: a window length > 0 s (leave "
                                   "it out for a window to the end of the run)")


# -- building faults onto a rig ---------------------------------------------------------------
def _i2c_bus(rig: Any, name: str) -> I2CBus:
    board, bus = name.split(".")
    return getattr(rig, board).i2c(int(bus.removeprefix("i2c")))


def _chip(rig: Any, name: str) -> RegisterChip:
    chip = rig.chips.get(name)
    if chip is None:
        raise ConfigError("chip", name, "a chip of this rig: " + ", ".join(sorted(rig.chips)))
    return chip


def _chip_address(rig: Any, chip: RegisterChip) -> int:
    """The IIC address at which the rig's bus carries ``chip``'s port."""
    bus = _i2c_bus(rig, I2C_BUSES[0])
    for address, device in bus.devices.items():
        port = device.inner if isinstance(device, FaultedI2CTarget) else device
        if getattr(port, "chip", None) is chip:
            return address
    raise ConfigError("chip", chip.name, f"a chip on {bus.name}")


def _radio(rig: Any, board: str) -> object | None:
    """The radio on ``board``'s SPI 0.0 (the rig's wiring), as attached to the channel."""
    if not board:
        return None
    try:
        port = getattr(rig, board).spi(0).attached(0)
    except ConfigError:
        port = None
    for candidate in (port, getattr(port, "chip", None), getattr(port, "radio", None)):
        if candidate is not None and rig.channel.attached(candidate):
            return candidate
    raise ConfigError("radio", board, "a board whose SPI 0.0 carries a radio on the channel")


def build_fault(rig: Any, spec: dict[str, Any], seed: int,
                origin_s: float = 0.0) -> tuple[Fault, Any]:
    """The fault of one validated table, and what to install it on; its times count from
    ``origin_s`` of virtual time (a bench starts them with its first phase)."""
    kind = _KINDS[spec["kind"]]
    options: dict[str, Any] = {}
    target: Any
    if kind.target == "bus":
        target = _i2c_bus(rig, spec["bus"])
    elif kind.target == "spi":
        board, bus = spec["bus"].split(".")
        target = getattr(rig, board).spi(int(bus.removeprefix("spi")))
    elif kind.target == "port":
        target = rig.pc_port if spec["port"] == "pc" else rig.ground.uart(1)
    elif kind.target == "channel":
        target = rig.channel
        options["receiver" if "receiver" in kind.options else "radio"] = _radio(rig,
                                                                                spec["radio"])
    else:
        chip = _chip(rig, spec["chip"])
        target = chip
        if kind.target == "chip_bus":
            target = _i2c_bus(rig, I2C_BUSES[0])
            options["address"] = _chip_address(rig, chip)
    for key in kind.options:
        if key not in options:
            options[key] = spec[key]
    fault = kind.build(**options, timing=_timing(spec, origin_s), name=spec["name"], seed=seed)
    return fault, target


def install_faults(rig: Any, faults: Iterable[dict[str, Any]], seed: int,
                   origin_s: float = 0.0) -> FaultRegistry:
    """Build every validated ``[[fault]]`` table's fault and install it on ``rig`` (a
    ``paper_rig``), its times counted from ``origin_s``; returns the registry of installed
    faults, in table order."""
    registry = FaultRegistry()
    for spec in faults:
        try:
            fault, target = build_fault(rig, spec, seed, origin_s)
            registry.add(fault)
            fault.install(target)
        except ConfigError as error:
            raise ConfigError(f"[{spec['name']}] {error.argument}", error.value,
                              error.allowed) from None
    return registry


def fault_schema_docs() -> str:
    """Markdown tables of the common keys and of each kind's own keys."""
    parts = [schema_markdown("every [[fault]]", COMMON)]
    for kind in sorted(KEYS):
        parts.append(schema_markdown(f"kind = '{kind}'", KEYS[kind]))
    return "\n\n".join(parts)
