"""Compute costs of the firmware's routines: operation counts of the code that actually runs.

Each routine the firmware runs through ``compute.run(name, fn, *args)`` gets its cost from
running that same Python code once on counting numbers (:mod:`emulator.opcount`); the MCU turns
the counts into cycles and time with its arithmetic table. Counting happens once per code
version: results are cached under the routine's entry code object and its parameters, and an
entry is reused only while every function the counted run executed still has the same code
(found again by module and qualified name). Editing the fusion code therefore changes its
modelled cost the next time a table is built; a frame never counts anything.

Routine names the firmware uses (``compute.run`` first argument):

=====================  =============================================================
``attitude``           one ``filter.update(gyro, accel, mag)``: fusion step with RK2
                       and the Euler extraction (fusion.PaperFilter)
``calibrate``          bias/scale correction of the three mean vectors (eq. 3, 4, 7), one call
``mean_filter``        the mean of N raw int16 samples of one sensor (run once per sensor)
``accel_mag_attitude`` the accelerometer/magnetometer attitude of paper section 3.3
``soft_i2c.delay``     one I2C_delay() countdown loop of the delay-loop IIC master
=====================  =============================================================
"""

from __future__ import annotations

import gc
import sys
from collections.abc import Callable, Hashable, Sequence
from dataclasses import dataclass
from types import CodeType, FrameType
from typing import Any

import emulator.opcount as opcount_module
from drivers.soft_i2c import DELAY_ROUTINE, delay_loop
from emulator.errors import ConfigError
from emulator.mcu import MCU
from emulator.opcount import CountingOps, OpCounts
from fusion import GyroBiasCalibration, PaperFilter, PerAxisCalibration
from fusion.accel_mag import accel_mag_euler

ATTITUDE = "attitude"
CALIBRATE = "calibrate"
MEAN_FILTER = "mean_filter"
ACCEL_MAG_ATTITUDE = "accel_mag_attitude"
I2C_DELAY = DELAY_ROUTINE


# A representative frame: a board tilted by some degrees and turning slowly, every reading usable
# (the path every normal frame takes): gyro rad/s, specific force m/s^2, field gauss, body axes.
SAMPLE_GYRO = (0.021, -0.013, 0.034)
SAMPLE_ACCEL = (0.83, -0.52, 9.72)
SAMPLE_MAG = (0.05, 0.37, -0.26)
SAMPLE_RAW = (-212, 131, 247)  # one raw int16 triple, as read from a sensor


@dataclass(frozen=True)
class _Dependency:
    namespace: dict[str, Any]
    path: tuple[str, ...]
    code: CodeType

    def current(self) -> bool:
        return _resolve(self.namespace, self.path) == self.code


@dataclass(frozen=True)
class _Entry:
    dependencies: tuple[_Dependency, ...]
    counts: OpCounts


_CACHE: dict[Hashable, _Entry] = {}
# The counting machinery itself (the counting numbers, and this module's thunks) is not firmware.
_MACHINERY_FILES = frozenset((opcount_module.__file__, __file__))


def _code_of(obj: Any) -> CodeType | None:
    obj = getattr(obj, "__func__", obj)
    return getattr(obj, "__code__", None)


def _resolve(namespace: dict[str, Any], path: tuple[str, ...]) -> CodeType | None:
    obj: Any = namespace.get(path[0])
    for name in path[1:]:
        obj = getattr(obj, name, None)
    return _code_of(obj)


def _dependency(frame: FrameType) -> _Dependency | None:
    code = frame.f_code
    qualname = code.co_qualname
    if "<locals>" in qualname:  # a nested function: its code is part of the enclosing one's
        qualname = qualname.split(".<locals>", 1)[0]
    path = tuple(qualname.split("."))
    current = _resolve(frame.f_globals, path)
    if current is None:
        return None
    return _Dependency(frame.f_globals, path, current)


def _counted_run(ops: CountingOps, thunk: Callable[[], Any]
                 ) -> tuple[OpCounts, tuple[_Dependency, ...]]:
    """Count ``thunk()`` and record every function of the firmware it executed.

    Each call of a firmware function is one ``call`` operation (BL, PUSH, POP, BX), the
    routine's own entry included.
    """
    deps: dict[tuple[int, tuple[str, ...]], _Dependency] = {}
    record = ops.counter.record

    def profile(frame: FrameType, event: str, _arg: Any) -> None:
        if event != "call":
            return
        code = frame.f_code
        if code.co_filename in _MACHINERY_FILES:
            return
        record("call")
        dep = _dependency(frame)
        if dep is not None:
            deps.setdefault((id(dep.namespace), dep.path), dep)

    ops.reset()
    # No collection while counting: the finalisers it would run (a suspended generator's close)
    # are no calls of the routine, and whether one falls here depends on the process's history.
    collecting = gc.isenabled()
    gc.disable()
    previous = sys.getprofile()
    sys.setprofile(profile)
    try:
        thunk()
    finally:
        sys.setprofile(previous)
        if collecting:
            gc.enable()
    return ops.snapshot(), tuple(deps.values())


def count_routine(entry: Callable[..., Any], params: Hashable,
                  prepare: Callable[[CountingOps], Callable[[], Any]], *,
                  inv_sqrt: str = "fast") -> OpCounts:
    """Operation counts of one run of a routine, counted once per code version.

    ``entry`` is the routine's function (its code object keys the cache with ``params``);
    ``prepare(ops)`` builds everything the run needs with counting ops and returns the thunk to
    count (building is not counted).
    """
    entry_code = _code_of(entry)
    if entry_code is None:
        raise ConfigError("entry", entry, "a Python function or method")
    key = (entry_code, params, inv_sqrt)
    cached = _CACHE.get(key)
    if cached is not None and all(dep.current() for dep in cached.dependencies):
        return cached.counts
    ops = CountingOps(inv_sqrt)
    counts, deps = _counted_run(ops, prepare(ops))
    _CACHE[key] = _Entry(deps, counts)
    return counts


def cache_size() -> int:
    return len(_CACHE)


# -- the firmware's routines ----------------------------------------------------------------------
def attitude_counts(filter_type: type = PaperFilter, *, inv_sqrt: str = "fast",
                    beta: float = 0.8) -> OpCounts:
    """One ``update`` of ``filter_type`` (fusion step with its integration, Euler extraction)."""

    def prepare(ops: CountingOps) -> Callable[[], Any]:
        filt = filter_type(beta, ops=ops)
        filt.update(SAMPLE_GYRO, SAMPLE_ACCEL, SAMPLE_MAG)
        return lambda: filt.update(SAMPLE_GYRO, SAMPLE_ACCEL, SAMPLE_MAG)

    return count_routine(filter_type.step, (filter_type, beta), prepare, inv_sqrt=inv_sqrt)


def calibration_counts() -> OpCounts:
    """Per-axis bias and scale of accelerometer and magnetometer, gyro bias (eq. 3, 4, 7)."""

    def prepare(ops: CountingOps) -> Callable[[], Any]:
        accel = PerAxisCalibration((3.0, -5.0, 8.0), (1.01, 0.99, 1.02))
        gyro = GyroBiasCalibration((0.4, -0.2, 0.1))
        mag = PerAxisCalibration((12.0, -30.0, 4.0), (1.0, 1.04, 1.1))
        a = [ops.number(float(v)) for v in SAMPLE_RAW]
        g = [ops.number(float(v)) for v in SAMPLE_RAW]
        m = [ops.number(float(v)) for v in SAMPLE_RAW]

        def run() -> Any:
            return accel.apply(a), gyro.apply(g), mag.apply(m)

        return run

    return count_routine(PerAxisCalibration.apply, CALIBRATE, prepare)


def mean_filter_counts(mean_filter: Callable[[Sequence[Any]], Any], samples: int) -> OpCounts:
    """One ``mean_filter(samples)`` call on ``samples`` raw int16 triples (one sensor)."""
    if not isinstance(samples, int) or isinstance(samples, bool) or samples < 1:
        raise ConfigError("samples", samples, "an integer number of samples >= 1")

    def prepare(ops: CountingOps) -> Callable[[], Any]:
        triples = [tuple(ops.integer(v + k) for v in SAMPLE_RAW) for k in range(samples)]
        return lambda: mean_filter(triples)

    return count_routine(mean_filter, samples, prepare)


def accel_mag_counts() -> OpCounts:
    """The accelerometer/magnetometer attitude (paper section 3.3, fusion.accel_mag)."""

    def prepare(ops: CountingOps) -> Callable[[], Any]:
        values = [ops.number(v) for v in SAMPLE_ACCEL + SAMPLE_MAG]
        return lambda: accel_mag_euler(*values, ops=ops)

    return count_routine(accel_mag_euler, (), prepare, inv_sqrt="exact")


def delay_loop_counts(loop_count: int) -> OpCounts:
    """One I2C_delay() of ``loop_count`` iterations (drivers.soft_i2c.delay_loop)."""
    if not isinstance(loop_count, int) or isinstance(loop_count, bool) or loop_count < 0:
        raise ConfigError("loop_count", loop_count, "an integer >= 0")

    def prepare(ops: CountingOps) -> Callable[[], Any]:
        count = ops.integer(loop_count)
        return lambda: delay_loop(count)

    return count_routine(delay_loop, loop_count, prepare)


def delay_loop_ps(mcu: MCU, loop_count: int, optimisation: str | None = None) -> int:
    """Duration of one I2C_delay() on ``mcu`` (the loop built at ``optimisation``)."""
    return mcu.cycles_to_ps(mcu.cycles(delay_loop_counts(loop_count), optimisation))


def cost_table(*, inv_sqrt: str = "fast", mean_filter: Callable[[Sequence[Any]], Any] | None
               = None, mean_samples: int = 1, delay_loop_count: int | None = None,
               filter_type: type = PaperFilter) -> dict[str, OpCounts]:
    """The routines' counts for an MCU (``mcu.set_costs(cost_table(...))``).

    The delay loop (when ``delay_loop_count`` is given) is built like the rest of the firmware
    here; :meth:`hil.profiles.TimingProfile.mcu` sets it with the bus's own optimisation.
    """
    table = {
        ATTITUDE: attitude_counts(filter_type, inv_sqrt=inv_sqrt),
        CALIBRATE: calibration_counts(),
        ACCEL_MAG_ATTITUDE: accel_mag_counts(),
    }
    if mean_filter is not None:
        table[MEAN_FILTER] = mean_filter_counts(mean_filter, mean_samples)
    if delay_loop_count is not None:
        table[I2C_DELAY] = delay_loop_counts(delay_loop_count)
    return table
