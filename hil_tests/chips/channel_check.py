"""The generic channel test: any sensor chip, read through its real driver.

A chip states its channels (:meth:`emulator.chips.base.RegisterChip.channels`): quantity, range
and resolution as configured. This check injects physical values across each channel's range,
one axis at a time, lets the chip produce a new sample, reads it back through the driver, and
demands agreement within one LSB -- for a chip built with ``ideal=True`` (no noise, offset or
sensitivity error), so that what is checked is the register encoding and the driver's decoding.
"""

from __future__ import annotations

from collections.abc import Callable

from emulator.chips.base import SensorChip

Reader = Callable[[], tuple[float, float, float]]


def injection_points(low: float, high: float, resolution: float, count: int = 9) -> list[float]:
    """``count`` values spread over [low, high], pulled one LSB inside the ends."""
    lo, hi = low + resolution, high - resolution
    return [lo + (hi - lo) * i / (count - 1) for i in range(count)]


def check_channels(chip: SensorChip, read_si: Reader, settle: Callable[[], None],
                   count: int = 9, lsb_tolerance: float = 1.0) -> int:
    """Check every channel of ``chip``; return how many values were checked.

    ``read_si`` reads one sample through the driver, in SI units (gauss for field);
    ``settle`` lets virtual time pass until the chip holds a sample of the new input.
    """
    specs = chip.channels()
    vector = [s for s in specs if s.name[-1:] in "xyz"]
    assert len(vector) == 3, f"{chip.part} states {len(vector)} vector channels, expected 3"
    checked = 0
    for axis, spec in enumerate(vector):
        for value in injection_points(spec.minimum, spec.maximum, spec.resolution, count):
            injected = [0.0, 0.0, 0.0]
            injected[axis] = value
            chip.set_constant_input(tuple(injected))
            settle()
            reading = read_si()
            for k in range(3):
                error = abs(reading[k] - injected[k])
                assert error <= lsb_tolerance * vector[k].resolution, (
                    f"{chip.part} {vector[k].name}: injected {injected[k]:.6g} {spec.unit}, "
                    f"read {reading[k]:.6g} (error {error:.3g} > "
                    f"{lsb_tolerance} LSB = {lsb_tolerance * vector[k].resolution:.3g})")
            checked += 1
    return checked
