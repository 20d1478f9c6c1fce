"""L3G4200D construction options and API misuse: ConfigError names the argument and the choices."""

from __future__ import annotations

import numpy as np
import pytest

from emulator.chips.l3g4200d import L3G4200D
from emulator.chips.l3g4200d_error_model import L3G4200DErrors
from emulator.clock import VirtualClock
from emulator.errors import ConfigError
from emulator.gpio import Pin

from .test_l3g4200d_rig import make_rig


@pytest.mark.parametrize(("option", "value"), [
    ("sdo", 2), ("axis_bit_order", "xzy"), ("watermark_rule", ">="),
    ("fifo_burst_rollover", "yes"), ("ideal", 1.5), ("turn_on_ms", -1.0), ("boot_ms", 1000.0),
    ("reference_weight_lsb", 3), ("sensitivity_tolerance", 0.5), ("int2_polarity", "low"),
    ("lpf1_cutoff_hz", (32.0, 54.0, 78.0)), ("lpf1_cutoff_hz", (60.0, 54.0, 78.0, 93.0)),
    ("power_on_ns", 5), ("power_on_ns", 1.5), ("rng", 42),
    ("errors", {"zero_rate_fraction": (0, 0, 0)}),
])
def test_bad_options_name_themselves(option: str, value: object) -> None:
    with pytest.raises(ConfigError) as info:
        L3G4200D(VirtualClock(), **{option: value})
    assert info.value.argument == option
    assert f"{option}={value!r} is not allowed" in str(info.value)


def test_explicit_errors_are_used_and_exclude_ideal() -> None:
    errors = L3G4200DErrors.ideal()
    chip = L3G4200D(VirtualClock(), errors=errors)
    assert chip.errors is errors
    with pytest.raises(ConfigError):
        L3G4200D(VirtualClock(), errors=errors, ideal=True)


def test_bad_pin_and_input_arguments() -> None:
    chip = L3G4200D(VirtualClock())
    with pytest.raises(ConfigError) as info:
        chip.connect_pin("INT3", Pin("x", chip.clock))
    assert "INT1" in str(info.value) and "DRDY" in str(info.value)
    with pytest.raises(ConfigError):
        chip.connect_pin("INT1", object())  # type: ignore[arg-type]
    with pytest.raises(ConfigError):
        chip.connect_input(3.0)  # type: ignore[arg-type]
    with pytest.raises(ConfigError):
        chip.set_constant_input((1.0, 2.0))


def test_unknown_register_name_lists_the_map() -> None:
    chip = L3G4200D(VirtualClock())
    with pytest.raises(ConfigError, match="CTRL_REG1"):
        chip.register_map["CTRL_REG6"]


def test_power_up_boot_downloads_trim() -> None:
    """AN3393 section 3 (reference section 5.2): about 10 ms of boot after power-up."""
    clock = VirtualClock()
    chip = L3G4200D(clock)
    assert chip.read_register(0x24) == 0x80
    clock.advance(10_000_000 - 1)
    assert chip.read_register(0x24) == 0x80
    clock.advance(1)
    assert chip.read_register(0x24) == 0x00
    long_ago = L3G4200D(clock, power_on_ns=0)
    assert long_ago.read_register(0x24) == 0x00
    assert long_ago.describe()["power_on_ns"] == 0


def test_input_changes_apply_from_now_on() -> None:
    """Samples due before a change keep the old input, though computed lazily afterwards."""
    rig = make_rig(ideal=True, turn_on_ms=0.0)
    rig.write(0x24, 0x40)
    rig.write(0x2E, 0x20)  # FIFO mode keeps every sample
    rig.chip.write_register(0x20, 0x0F)
    rig.chip.set_constant_input((0.0, 0.0, 1.0))
    rig.clock.advance(50_000_000 + 5_000_000)
    rig.chip.set_constant_input((0.0, 0.0, -1.0))
    rig.clock.advance(50_000_000)
    z = np.array([rig.raw()[2] for _ in range(10)])
    assert np.all(z[:4] > 0) and np.all(z[6:] < 0)
