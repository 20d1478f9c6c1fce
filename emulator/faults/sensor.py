"""Sensor faults: what happens to the part itself, whichever bus it is read over.

Input faults act on the physical input the chip measures (``SensorChip.input_source``), in chip
axes and SI units (field in gauss), decided by each sample's own time, so a lazy chip that
computes its samples late still gets them right; the chip's noise, quantisation and range then
apply as always:

* :class:`BiasStep`: a constant offset added from the window's start (a shifted zero after a
  knock, a temperature step, a magnetised part near the magnetometer).
* :class:`NoiseBurst`: white noise of a given standard deviation added (vibration, EMI).
* :class:`Saturation`: the input on some axes driven beyond every full scale (a shock, a hard
  landing, a spin): the output pins at the rail, or at the overflow code where the part has one.

State faults change the chip during each window:

* :class:`Dropout`: the chip makes no new data (data-ready never set, FIFO not filled, DRDY
  quiet); the registers keep the last values.
* :class:`NotAnswering`: the chip NACKs its IIC address.
* :class:`BrownOut`: at the window's start the supply dips: the chip's control registers go
  back to their reset values (through its own write rules, so it stops measuring as after
  power-on) and its identity registers read ``id_value`` until :meth:`BrownOut.power_cycle`
  (``until='power_cycle'``) or until the window ends (``until='window'``).

A stuck-at output is :class:`~.registers.StuckOutput` (it acts where the bus reads the data).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..chips.base import InputSource, NoiseStream, RegisterChip, SensorChip, Vector
from ..errors import ConfigError, check_choice
from ..regmap import Access
from ..world import STANDARD_GRAVITY
from .base import Fault
from .i2c import check_count
from .timing import FaultTiming

AXES = "xyz"
# Beyond the largest full scale of any of the bench's parts: ADXL345 16 g, L3G4200D 2000 dps,
# HMC5883L 8.1 gauss (their datasheets' largest ranges), with margin.
SATURATING_INPUT = {"specific_force": 40.0 * STANDARD_GRAVITY,
                    "angular_rate": math.radians(4000.0),
                    "magnetic_field": 16.0}


def _vector(argument: str, value: object) -> Vector:
    if isinstance(value, int | float) and not isinstance(value, bool):
        value = (value, value, value)
    ok = (isinstance(value, Sequence) and len(value) == 3
          and all(isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)
                  for v in value))
    if not ok:
        raise ConfigError(argument, value, "three finite numbers (x, y, z) or one for all axes")
    return (float(value[0]), float(value[1]), float(value[2]))


def check_sensor(chip: object) -> SensorChip:
    if not isinstance(chip, SensorChip):
        raise ConfigError("target", chip, "an emulated sensor chip (a SensorChip)")
    return chip


class _FaultedInput:
    """The chip's input with its input faults applied in the order they were installed."""

    def __init__(self, original: InputSource) -> None:
        self.original = original
        self.faults: list[InputFault] = []

    def __call__(self, t_ns: int) -> Vector:
        value = self.original(t_ns)
        for fault in self.faults:
            value = fault.apply(t_ns, value)
        return value


class ChipFault(Fault):
    """A fault installed on one emulated chip: the install/remove bookkeeping is here, what the
    fault does to its chip is in ``_attach`` and ``_detach``."""

    layer = "sensor"
    per_window = True
    unit = "window"

    def __init__(self, timing: FaultTiming | None = None, *, name: str | None = None,
                 seed: int = 0) -> None:
        super().__init__(timing, name=name, seed=seed)
        self.chip: RegisterChip | None = None

    def _check_target(self, target: Any) -> RegisterChip:
        if not isinstance(target, RegisterChip):
            raise ConfigError("target", target, "an emulated chip (a RegisterChip)")
        return target

    def install(self, target: RegisterChip) -> ChipFault:
        chip = self._check_target(target)
        self._installing(chip.name)
        self.chip = chip
        self._attach(chip)
        return self

    def remove(self) -> None:
        chip = self.chip
        if chip is None or not self.installed:
            return
        self._detach(chip)
        self.installed = False
        self.chip = None

    def _attach(self, chip: RegisterChip) -> None:
        raise NotImplementedError

    def _detach(self, chip: RegisterChip) -> None:
        raise NotImplementedError


class InputFault(ChipFault):
    """A fault of the physical input (see the module docstring). One count per window that
    changed at least one sample; ``samples`` counts the samples changed."""

    def __init__(self, timing: FaultTiming | None = None, *, name: str | None = None,
                 seed: int = 0) -> None:
        super().__init__(timing, name=name, seed=seed)
        self.samples = 0
        self._counted = -1

    def _check_target(self, target: Any) -> SensorChip:
        return check_sensor(target)

    def _attach(self, chip: SensorChip) -> None:
        source = chip.input_source
        if not isinstance(source, _FaultedInput):
            source = _FaultedInput(source)
            source.faults.append(self)
            chip.connect_input(source)
        else:
            source.faults.append(self)
        self._on_install(chip)

    def _on_install(self, chip: SensorChip) -> None:
        """Anything that depends on the chip (its quantity)."""

    def _detach(self, chip: SensorChip) -> None:
        source = chip.input_source
        if isinstance(source, _FaultedInput) and self in source.faults:
            source.faults.remove(self)
            if not source.faults:
                chip.connect_input(source.original)

    def apply(self, t_ns: int, value: Vector) -> Vector:
        index = self.timing.window_of(t_ns)
        if index is None or not self.window_happens(index):
            return value
        if index != self._counted:
            self._counted = index
            self.injected += 1
        self.samples += 1
        return self.change(value)

    def change(self, value: Vector) -> Vector:
        raise NotImplementedError


class BiasStep(InputFault):
    """``bias`` (chip axes, the chip's input unit) added to the input in each window."""

    kind = "sensor.bias_step"

    def __init__(self, bias: Sequence[float] | float, timing: FaultTiming | None = None, *,
                 name: str | None = None, seed: int = 0) -> None:
        super().__init__(timing, name=name, seed=seed)
        self.bias = _vector("bias", bias)

    def parameters(self) -> dict[str, Any]:
        return {"bias": list(self.bias)}

    def change(self, value: Vector) -> Vector:
        b = self.bias
        return value[0] + b[0], value[1] + b[1], value[2] + b[2]


class NoiseBurst(InputFault):
    """White noise of standard deviation ``sigma`` (per axis, input unit) added in each window.

    The draws come from the fault's own stream, one triple per sample the chip computes."""

    kind = "sensor.noise_burst"

    def __init__(self, sigma: Sequence[float] | float, timing: FaultTiming | None = None, *,
                 name: str | None = None, seed: int = 0) -> None:
        super().__init__(timing, name=name, seed=seed)
        self.sigma = _vector("sigma", sigma)
        if min(self.sigma) < 0:
            raise ConfigError("sigma", sigma, "standard deviations >= 0")
        root = self._root
        self._normals = NoiseStream(np.random.default_rng(
            np.random.SeedSequence(root.entropy, spawn_key=(*root.spawn_key, 3))))

    def parameters(self) -> dict[str, Any]:
        return {"sigma": list(self.sigma)}

    def change(self, value: Vector) -> Vector:
        nx, ny, nz = self._normals.next3()
        s = self.sigma
        return value[0] + s[0] * nx, value[1] + s[1] * ny, value[2] + s[2] * nz


class Saturation(InputFault):
    """The input on ``axes`` held at ``sign`` x ``level`` in each window; ``level=None``: beyond
    the largest full scale of the bench's parts for the chip's quantity (SATURATING_INPUT)."""

    kind = "sensor.saturation"

    def __init__(self, *, axes: str = "xyz", sign: int = 1, level: float | None = None,
                 timing: FaultTiming | None = None, name: str | None = None,
                 seed: int = 0) -> None:
        super().__init__(timing, name=name, seed=seed)
        if not isinstance(axes, str) or not axes or any(a not in AXES for a in axes) \
                or len(set(axes)) != len(axes):
            raise ConfigError("axes", axes, "a non-empty string of distinct axes from 'xyz'")
        check_choice("sign", sign, (1, -1))
        if level is not None and not (isinstance(level, int | float)
                                      and not isinstance(level, bool)
                                      and 0 < level < 1e6):
            raise ConfigError("level", level, "None or a number > 0 in the chip's input unit")
        self.axes = axes
        self.sign = sign
        self.level = None if level is None else float(level)
        self._mask = tuple(a in axes for a in AXES)
        self._value = 0.0

    def _on_install(self, chip: SensorChip) -> None:
        level = self.level if self.level is not None else SATURATING_INPUT.get(chip.quantity)
        if level is None:
            raise ConfigError("level", None, f"a level for a {chip.quantity or 'sensor'} input")
        self._value = self.sign * level

    def parameters(self) -> dict[str, Any]:
        return {"axes": self.axes, "sign": self.sign, "level": self.level}

    def change(self, value: Vector) -> Vector:
        v = self._value
        m = self._mask
        return (v if m[0] else value[0], v if m[1] else value[1], v if m[2] else value[2])


class Dropout(ChipFault):
    """No new data in each window (see the module docstring). One count per window."""

    kind = "sensor.dropout"

    def __init__(self, timing: FaultTiming | None = None, *, name: str | None = None,
                 seed: int = 0) -> None:
        super().__init__(timing, name=name, seed=seed)
        self._counted = -1

    def _check_target(self, target: Any) -> RegisterChip:
        chip = super()._check_target(target)
        if chip.time_filter is not None:
            raise ConfigError("target", chip.name, "a chip without a dropout installed")
        return chip

    def _attach(self, chip: RegisterChip) -> None:
        chip.sync()
        chip.time_filter = self._pass

    def _detach(self, chip: RegisterChip) -> None:
        chip.sync()
        chip.time_filter = None

    def _pass(self, t0_ns: int, t1_ns: int) -> None:
        """Hand the chip (t0, t1] in pieces: its own dynamics outside the windows, dropped
        samples inside (a window [s, e) drops the instants s .. e - 1)."""
        chip = self.chip
        assert chip is not None
        t = t0_ns
        for index, start, end in self.timing.windows_between(t0_ns, t1_ns):
            if not self.window_happens(index):
                continue
            stop = t1_ns if end is None else min(t1_ns, end - 1)
            if start - 1 > t:
                chip._advance(t, start - 1)
                t = start - 1
            if stop > t:
                if index != self._counted:
                    self._counted = index
                    self.injected += 1
                chip._drop_samples(t, stop)
                t = stop
        if t1_ns > t:
            chip._advance(t, t1_ns)


class NotAnswering(ChipFault):
    """The chip NACKs its IIC address in each window. One count per window."""

    kind = "sensor.not_answering"

    def _attach(self, chip: RegisterChip) -> None:
        self.follow_windows(chip.clock, self._silent, self._back)

    def _detach(self, chip: RegisterChip) -> None:
        self._stop_following()
        chip.responding = True

    def _silent(self, index: int) -> None:
        assert self.chip is not None
        self.injected += 1
        self.chip.responding = False

    def _back(self, index: int) -> None:
        assert self.chip is not None
        self.chip.responding = True


UNTIL = ("power_cycle", "window")


def reset_configuration(chip: RegisterChip) -> None:
    """Every writable register back to its reset value, through the chip's own write rules in
    address order (so what the chip derives from them follows); read-only ones keep what the
    chip's rules give them."""
    chip.sync()
    for register in chip.register_map:
        if register.access in (Access.RW, Access.WO) and register.mask:
            chip.write_register(register.addr, register.reset)


class BrownOut(ChipFault):
    """A supply dip at the start of each window (see the module docstring). One count per
    brown-out."""

    kind = "sensor.brown_out"
    unit = "brown-out"

    def __init__(self, *, id_value: int = 0x00, until: str = "power_cycle",
                 timing: FaultTiming | None = None, name: str | None = None,
                 seed: int = 0) -> None:
        super().__init__(timing, name=name, seed=seed)
        self.id_value = check_count("id_value", id_value, 0, 255)
        check_choice("until", until, UNTIL)
        self.until = until
        self._identity: tuple[int, ...] = ()
        self.wrong_id = False

    def parameters(self) -> dict[str, Any]:
        return {"id_value": self.id_value, "until": self.until}

    def _check_target(self, target: Any) -> RegisterChip:
        chip = super()._check_target(target)
        if not chip.identity_registers:
            raise ConfigError("target", chip.name, "a chip with declared identity registers")
        return chip

    def _attach(self, chip: RegisterChip) -> None:
        self._identity = tuple(chip.regs.peek(a) for a in chip.identity_registers)
        self.follow_windows(chip.clock, self._brown_out, self._window_over)

    def _detach(self, chip: RegisterChip) -> None:
        self._stop_following()
        self._restore_identity()

    def _brown_out(self, index: int) -> None:
        chip = self.chip
        assert chip is not None
        self.injected += 1
        reset_configuration(chip)
        for address in chip.identity_registers:
            chip.regs.poke(address, self.id_value)
        self.wrong_id = True

    def _window_over(self, index: int) -> None:
        if self.until == "window":
            self._restore_identity()

    def _restore_identity(self) -> None:
        chip = self.chip
        if chip is not None and self.wrong_id:
            for address, value in zip(chip.identity_registers, self._identity, strict=True):
                chip.regs.poke(address, value)
        self.wrong_id = False

    def power_cycle(self) -> None:
        """The supply is switched off and on: the chip's configuration resets and its identity
        reads right again."""
        if self.chip is None:
            raise ConfigError("fault", self.name, "an installed brown-out")
        reset_configuration(self.chip)
        self._restore_identity()
