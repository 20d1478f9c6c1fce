"""The MCU cost model: cores, arithmetic cycle tables, and the firmware's platform services.

An :class:`MCU` is what the emulated firmware runs on. It implements the HAL ``Compute``
protocol -- ``run(routine, fn, *args)`` runs ``fn`` and spends the routine's modelled compute time
on the virtual clock -- as well as ``Delay`` (``delay_us``) and ``Clock`` (``monotonic_ns``).

Compute time of a routine (timing-notes section 2):

    cycles = sum over ops of count(op) * (cycles_per_call(op) + operand_cycles(class of op))
    time   = cycles / f_cpu

``count(op)`` comes from running the routine's own code once on counting numbers
(:mod:`emulator.opcount`), ``cycles_per_call`` from the arithmetic's table below (library calls
include their call overhead, as measured), and ``operand_cycles`` are the loads, stores and
register moves around each operation, which depend on the optimisation level. The per-routine
time is computed once by :meth:`MCU.set_costs`; :meth:`MCU.run` is a table look-up.

Flash wait states: the GCC figures were measured at 0 and 2 wait states (72 MHz on the
STM32F103 needs 2, RM0008 section 3.3.3); one wait state adds one cycle per taken branch, so a
table entry at ``ws`` wait states is interpolated linearly between the two columns. Figures
published for 0 wait states only (Keil, Qfplib, timed from RAM) are scaled by the GCC routine's
own 2-WS/0-WS ratio (an estimate: the same kind of routine takes about as many branches).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, TypeVar

from .clock import VirtualClock
from .errors import ConfigError, check_choice
from .opcount import CALL_OPS, CONVERSION_OPS, INT_OPS, OP_NAMES, REAL_OPS, OpCounts

T = TypeVar("T")
_REAL = (int, float)
Cycles = tuple[float, float]  # (0 wait states, 2 wait states)


def _flat(c0: float) -> Cycles:
    return (c0, c0)


# -- cycle tables (cycles per call, call overhead included) ----------------------------------------
# timing-notes 2.1 [M]: arm-none-eabi-gcc 12.2.1 libgcc + newlib-nano on the Cortex-M3.
# cmp, i2f and the float<->double conversions are estimates from the instruction counts of the
# libgcc routines (about 12-20 instructions plus the call) [E].
_GCC_SINGLE: dict[str, Cycles] = {
    "add": (58.6, 72.3), "sub": (58.5, 72.0), "mul": (37.5, 42.6), "div": (161.5, 201.0),
    "sqrt": (393.0, 503.0), "sin": (1239.0, 1650.0), "cos": (1281.0, 1615.0),
    "asin": (1964.0, 2296.0), "atan2": (1844.0, 2313.0),
    "cmp": (22.0, 28.0), "i2f": (20.0, 24.0),
    "neg": _flat(1.0), "abs": _flat(1.0), "classify": _flat(3.0),
}
# timing-notes 2.1 [M], double precision; dsub as dadd and cos as sin (not measured) [E].
_GCC_DOUBLE: dict[str, Cycles] = {
    "add": (88.0, 108.0), "sub": (88.0, 108.0), "mul": (100.0, 110.0), "div": (611.0, 700.0),
    "sqrt": (1090.0, 1269.0), "sin": (2100.0, 2586.0), "cos": (2100.0, 2586.0),
    "asin": (4109.0, 4881.0), "atan2": (3712.0, 4363.0),
    "cmp": (30.0, 36.0), "i2f": (20.0, 24.0),
    "neg": _flat(1.0), "abs": _flat(1.0), "classify": _flat(3.0),
}
_F2D: Cycles = (15.0, 18.0)  # __aeabi_f2d [E]
_D2F: Cycles = (25.0, 30.0)  # __aeabi_d2f, with rounding [E]


def _plus(*parts: Cycles) -> Cycles:
    return (sum(p[0] for p in parts), sum(p[1] for p in parts))


def _double_library(single: dict[str, Cycles]) -> dict[str, Cycles]:
    """Float arithmetic calling the double library (sqrt, atan2, asin, sin, cos without 'f')."""
    table = dict(single)
    for op, n_args in (("sqrt", 1), ("asin", 1), ("sin", 1), ("cos", 1), ("atan2", 2)):
        table[op] = _plus(*([_F2D] * n_args), _GCC_DOUBLE[op], _D2F)
    return table


def _ram_figures(figures: Mapping[str, float]) -> dict[str, Cycles]:
    """0-WS figures (timed from RAM) with the 2-WS column scaled by GCC's ratio per routine."""
    return {op: (c, c * _GCC_SINGLE[op][1] / _GCC_SINGLE[op][0]) for op, c in figures.items()}


# timing-notes 2.1 [S2]: Keil figures as inferred by Quinapalus; asin is not published and is
# taken as atan2(x, sqrt(1 - x*x)) [E]; cmp and i2f [E].
_KEIL_SINGLE = _ram_figures({
    "add": 55.0, "sub": 55.0, "mul": 50.0, "div": 135.0, "sqrt": 260.0, "sin": 710.0,
    "cos": 705.0, "atan2": 965.0, "asin": 965.0 + 260.0 + 50.0 + 55.0, "cmp": 20.0, "i2f": 20.0,
    "neg": 1.0, "abs": 1.0, "classify": 3.0,
})
# timing-notes 2.1 [S2]: Qfplib-M3; sin/cos over all arguments; asin via atan2 + sqrt (about 210)
# [E]; cmp and i2f [E].
_QFPLIB_SINGLE = _ram_figures({
    "add": 37.1, "sub": 38.0, "mul": 36.0, "div": 57.1, "sqrt": 49.3, "sin": 64.0, "cos": 65.0,
    "atan2": 83.4, "asin": 210.0, "cmp": 12.0, "i2f": 12.0, "neg": 1.0, "abs": 1.0,
    "classify": 3.0,
})
# timing-notes 2.1 [S6]: FPv4-SP instruction cycles (VADD/VMUL/VNEG 1, VDIV/VSQRT 14, VCMP+VMRS
# 2, VMOV+VCVT 2); library functions are the [M] newlib-nano totals on the M4F.
_FPV4_SINGLE: dict[str, Cycles] = {
    "add": _flat(1.0), "sub": _flat(1.0), "mul": _flat(1.0), "div": _flat(14.0),
    "sqrt": _flat(14.0), "neg": _flat(1.0), "abs": _flat(1.0), "cmp": _flat(2.0),
    "i2f": _flat(2.0), "classify": _flat(3.0),
    "sin": _flat(135.0), "cos": _flat(147.0), "asin": _flat(172.0), "atan2": _flat(223.0),
}
# Double precision stays in software on the M4F (timing-notes 2.1): libgcc's routines run as on
# the M3 without wait states (the ART accelerator hides them), timing-notes 2.3 [M].
_M4_SOFT_DOUBLE = {op: _flat(c[0]) for op, c in _GCC_DOUBLE.items()}
_M4_F2D, _M4_D2F = _flat(_F2D[0]), _flat(_D2F[0])


def _fpv4_double_library() -> dict[str, Cycles]:
    table = dict(_FPV4_SINGLE)
    for op, n_args in (("sqrt", 1), ("asin", 1), ("sin", 1), ("cos", 1), ("atan2", 2)):
        table[op] = _plus(*([_M4_F2D] * n_args), _M4_SOFT_DOUBLE[op], _M4_D2F)
    return table


# timing-notes 2.1 [S14]: ADD/SUB/logic/shift 1, MUL 1, UDIV/SDIV 2-12 (7 taken, as the notes'
# model), CMP + conditional branch 2; a call of a small function of the routine's own (BL, PUSH,
# POP, BX) about 10 [E]. Each wait state adds a cycle per taken branch.
_INTEGER: dict[str, Cycles] = {
    "iadd": _flat(1.0), "imul": _flat(1.0), "idiv": _flat(7.0), "ishift": _flat(1.0),
    "ilogic": _flat(1.0), "icmp": (2.0, 3.0), "call": (10.0, 14.0),
}

# Loads, stores and register moves around one operation [E from the Cortex-M3 cycle table,
# timing-notes 2.1 [S14]: LDR/STR 2, LDRD/STRD 3, MOV 1]. -O2 keeps most operands in registers
# (about 6 cycles per soft-float op in all, timing-notes 2.3); -O0 loads every operand from the
# stack frame and stores every result (two loads and a store).
OPERAND_CYCLES: dict[str, dict[str, float]] = {
    "O2": {"soft-single": 5.0, "soft-double": 7.0, "fpu": 1.0, "int": 1.0},
    "O0": {"soft-single": 7.0, "soft-double": 11.0, "fpu": 6.0, "int": 5.0},
}
OPTIMISATIONS = tuple(OPERAND_CYCLES)

# Bit-banged IIC primitives, instruction cycles around one access [E from S14, timing-notes 1.2]:
# a GPIO write is the value set-up and an STR to BSRR/BRR or a bit-band alias; a read an LDR of
# IDR through the APB bridge and a TST; a direction change the CRL/CRH read-modify-write (LDR,
# BIC, ORR, STR). -O0 reloads the port address from the literal pool for every access.
# A SysTick delay_us(n) call (HCLK/8 SysTick, COUNTFLAG polled) lasts n us plus a fixed cost:
# call and LOAD/VAL/CTRL set-up about 14, half a SysTick tick of phase 4, half a polling loop 3,
# counter stop and return 11 -- about 0.45 us at 72 MHz, as timing-notes 1.2 estimates.
BITBANG_CYCLES: dict[str, dict[str, float]] = {
    "O2": {"gpio_write": 3.0, "gpio_read": 4.0, "gpio_mode": 8.0, "delay_call": 32.0},
    "O0": {"gpio_write": 5.0, "gpio_read": 6.0, "gpio_mode": 10.0, "delay_call": 40.0},
}


@dataclass(frozen=True)
class Arithmetic:
    """How the firmware's real-number code is compiled: which library, which precision."""

    name: str
    precision: str  # "single", "single-double-libm" or "double"
    description: str
    operand_class: str
    cycles: Mapping[str, Cycles]
    source: str


ARITHMETICS: dict[str, Arithmetic] = {a.name: a for a in (
    Arithmetic("gcc-single", "single",
               "GCC soft-float single precision (libgcc + newlib-nano, sinf etc.)",
               "soft-single", _GCC_SINGLE, "timing-notes 2.1 [M]"),
    Arithmetic("gcc-single-double-libm", "single-double-libm",
               "GCC single-precision arithmetic calling the double library (sqrt, atan2, asin "
               "without the f suffix)", "soft-single", _double_library(_GCC_SINGLE),
               "timing-notes 2.1 [M]; conversions [E]"),
    Arithmetic("gcc-double", "double", "GCC soft-float double precision throughout",
               "soft-double", _GCC_DOUBLE, "timing-notes 2.1 [M]"),
    Arithmetic("keil-single", "single",
               "Keil MDK fplib single precision (figures inferred, from RAM)",
               "soft-single", _KEIL_SINGLE, "timing-notes 2.1 [S2]"),
    Arithmetic("qfplib-single", "single", "Qfplib-M3 single precision (from RAM)",
               "soft-single", _QFPLIB_SINGLE, "timing-notes 2.1 [S2]"),
    Arithmetic("fpv4-single", "single",
               "Cortex-M4F FPv4-SP hardware single precision, newlib-nano libm",
               "fpu", _FPV4_SINGLE, "timing-notes 2.1 [S6], [M]"),
    Arithmetic("fpv4-single-double-libm", "single-double-libm",
               "FPv4-SP single-precision arithmetic calling the software double library",
               "fpu", _fpv4_double_library(), "timing-notes 2.1 [S6], 2.3 [M]"),
    Arithmetic("fpv4-double", "double",
               "double precision on the M4F: software (libgcc), no double FPU",
               "soft-double", _M4_SOFT_DOUBLE, "timing-notes 2.1, 2.3 [M]"),
)}


@dataclass(frozen=True)
class Core:
    """One MCU part at one clock: what the cost model needs to know about it."""

    name: str
    cpu_hz: int
    fpu: bool
    flash_wait_states: int  # the datasheet's setting at this clock
    default_wait_states: int  # what code sees (an ART accelerator hides the flash latency)
    max_modelled_wait_states: int
    arithmetics: tuple[str, ...]
    float_presets: Mapping[str, str]  # precision -> arithmetic name
    source: str = ""


CORES: dict[str, Core] = {c.name: c for c in (
    Core("stm32f103-72", 72_000_000, False, 2, 2, 2,
         ("gcc-single", "gcc-single-double-libm", "gcc-double", "keil-single", "qfplib-single"),
         {"single": "gcc-single", "single-double-libm": "gcc-single-double-libm",
          "double": "gcc-double"},
         source="Cortex-M3, no FPU; RM0008 3.3.3: two flash wait states for 48-72 MHz"),
    Core("stm32f407-168", 168_000_000, True, 5, 0, 0,
         ("fpv4-single", "fpv4-single-double-libm", "fpv4-double"),
         {"single": "fpv4-single", "single-double-libm": "fpv4-single-double-libm",
          "double": "fpv4-double"},
         source="Cortex-M4F with FPv4-SP; RM0090 3.5.1: five wait states at 168 MHz, hidden "
                "by the ART accelerator and prefetch (timing-notes 2.3)"),
)}


def arithmetic_for(core: str, precision: str) -> str:
    """The arithmetic ``core`` uses for ``precision``: 'single', 'single-double-libm', 'double'."""
    check_choice("core", core, CORES)
    presets = CORES[core].float_presets
    check_choice("float", precision, presets)
    return presets[precision]


def _op_class(op: str, arithmetic: Arithmetic) -> str | None:
    if op in REAL_OPS or op in CONVERSION_OPS:
        return arithmetic.operand_class
    if op in INT_OPS:
        return "int"
    if op in CALL_OPS:
        return None
    raise ConfigError("op", op, f"one of {', '.join(OP_NAMES)}")


@dataclass(frozen=True)
class CycleTable:
    """Cycles of each counted operation for one core, arithmetic, optimisation, wait states."""

    core: Core
    arithmetic: Arithmetic
    optimisation: str
    wait_states: int
    per_op: Mapping[str, float] = field(repr=False)

    @classmethod
    def build(cls, core: Core, arithmetic: Arithmetic, optimisation: str,
              wait_states: int) -> CycleTable:
        operands = OPERAND_CYCLES[optimisation]
        share = wait_states / 2.0
        per_op: dict[str, float] = {}
        for op in OP_NAMES:
            c0, c2 = arithmetic.cycles[op] if op in arithmetic.cycles else _INTEGER[op]
            klass = _op_class(op, arithmetic)
            per_op[op] = c0 + (c2 - c0) * share + (operands[klass] if klass else 0.0)
        return cls(core, arithmetic, optimisation, wait_states, per_op)

    def cycles(self, counts: OpCounts) -> float:
        per_op = self.per_op
        return sum(n * per_op[op] for op, n in counts.items())

    def breakdown(self, counts: OpCounts) -> dict[str, float]:
        """Cycles spent on each kind of operation."""
        return {op: n * self.per_op[op] for op, n in counts.items()}


class MCU:
    """An emulated MCU: the firmware's ``Compute``, ``Delay`` and ``Clock``.

    ``core`` picks the part ("stm32f103-72" or "stm32f407-168"); ``arithmetic`` how the firmware's
    real-number code is compiled (default: the core's single precision); ``optimisation`` "O2"
    or "O0"; ``flash_wait_states`` the wait states code sees (default: the core's).
    """

    def __init__(self, clock: VirtualClock, core: str = "stm32f103-72",
                 arithmetic: str | None = None, *, optimisation: str = "O2",
                 flash_wait_states: int | None = None) -> None:
        check_choice("core", core, CORES)
        spec = CORES[core]
        arithmetic = spec.float_presets["single"] if arithmetic is None else arithmetic
        check_choice("arithmetic", arithmetic, spec.arithmetics)
        check_choice("optimisation", optimisation, OPTIMISATIONS)
        ws = spec.default_wait_states if flash_wait_states is None else flash_wait_states
        if not isinstance(ws, int) or isinstance(ws, bool) \
                or not 0 <= ws <= spec.max_modelled_wait_states:
            raise ConfigError("flash_wait_states", flash_wait_states,
                              f"an integer from 0 to {spec.max_modelled_wait_states} for {core}")
        self.clock = clock
        self.core = spec
        self.cpu_hz = spec.cpu_hz
        self.table = CycleTable.build(spec, ARITHMETICS[arithmetic], optimisation, ws)
        self._tables = {optimisation: self.table}
        self._costs: dict[str, OpCounts] = {}
        self._routine_ps: dict[str, int] = {}
        self._carry_ps = 0
        bitbang = BITBANG_CYCLES[optimisation]
        self._delay_call_ps = self.cycles_to_ps(bitbang["delay_call"])
        self.gpio_write_ps = self.cycles_to_ps(bitbang["gpio_write"])
        self.gpio_read_ps = self.cycles_to_ps(bitbang["gpio_read"])
        self.gpio_mode_ps = self.cycles_to_ps(bitbang["gpio_mode"])
        self.trace: list[tuple[str, int, int]] | None = None

    # -- conversions ----------------------------------------------------------------------------
    @property
    def arithmetic(self) -> str:
        return self.table.arithmetic.name

    @property
    def optimisation(self) -> str:
        return self.table.optimisation

    @property
    def wait_states(self) -> int:
        return self.table.wait_states

    def cycles_to_ps(self, cycles: float) -> int:
        return round(cycles * 1e12 / self.cpu_hz)

    def table_for(self, optimisation: str | None = None) -> CycleTable:
        """The cycle table of this MCU for code built at ``optimisation`` (default: its own)."""
        if optimisation is None:
            return self.table
        table = self._tables.get(optimisation)
        if table is None:
            check_choice("optimisation", optimisation, OPTIMISATIONS)
            table = CycleTable.build(self.core, self.table.arithmetic, optimisation,
                                     self.table.wait_states)
            self._tables[optimisation] = table
        return table

    def cycles(self, counts: OpCounts, optimisation: str | None = None) -> float:
        """Modelled cycles of a routine that does ``counts``."""
        return self.table_for(optimisation).cycles(counts)

    def time_ns(self, counts: OpCounts, optimisation: str | None = None) -> float:
        """Modelled time of a routine that does ``counts``, in nanoseconds."""
        return self.cycles(counts, optimisation) * 1e9 / self.cpu_hz

    # -- the cost table -------------------------------------------------------------------------
    def set_costs(self, costs: Mapping[str, OpCounts], *, optimisation: str | None = None
                  ) -> None:
        """Give routines their operation counts (added to, or replacing, earlier entries).

        ``optimisation`` overrides the MCU's for these routines (code in a file built
        differently, or a loop whose counter is volatile and so survives optimisation).
        """
        table = self.table_for(optimisation)
        for routine, counts in costs.items():
            if not isinstance(routine, str) or not routine:
                raise ConfigError("routine", routine, "a non-empty routine name")
            if not isinstance(counts, OpCounts):
                raise ConfigError(f"costs[{routine!r}]", counts,
                                  "an OpCounts (see emulator.opcount and hil.costs)")
            self._costs[routine] = counts
            self._routine_ps[routine] = self.cycles_to_ps(table.cycles(counts))

    @property
    def costs(self) -> dict[str, OpCounts]:
        return dict(self._costs)

    def routine_ns(self, routine: str) -> float:
        """Modelled time of one run of ``routine``."""
        return self._lookup(routine) / 1000.0

    def _lookup(self, routine: str) -> int:
        try:
            return self._routine_ps[routine]
        except (KeyError, TypeError):
            known = ", ".join(repr(r) for r in sorted(self._routine_ps)) or "none yet"
            raise ConfigError("routine", routine,
                              f"a routine with a modelled cost (set_costs); known: {known}"
                              ) from None

    # -- HAL Compute ----------------------------------------------------------------------------
    def run(self, routine: str, fn: Callable[..., T], *args: Any) -> T:
        """Run ``fn(*args)`` and spend the routine's modelled compute time."""
        try:
            ps = self._routine_ps[routine]
        except (KeyError, TypeError):
            ps = self._lookup(routine)
        if self.trace is not None:
            return self._run_traced(routine, ps, fn, args)
        try:
            return fn(*args)
        finally:
            self._spend(ps)

    def _run_traced(self, routine: str, ps: int, fn: Callable[..., T], args: tuple) -> T:
        """:meth:`run` with the routine's start and duration appended to ``trace``."""
        clock = self.clock
        start = clock.now_ns
        try:
            return fn(*args)
        finally:
            self._spend(ps)
            self.trace.append((routine, start, clock.now_ns - start))

    def _spend(self, ps: int) -> None:
        """Spend ``ps`` picoseconds on the clock, the part below a nanosecond carried on to the
        next spend. Time that ends before the clock's horizon is reached by setting ``now_ns``
        (what :meth:`VirtualClock.advance` itself does first there)."""
        ns, self._carry_ps = divmod(self._carry_ps + ps, 1000)
        clock = self.clock
        target = clock.now_ns + ns
        if target < clock.horizon_ns:
            clock.now_ns = target
        else:
            clock.advance(ns)

    # -- HAL Delay and Clock --------------------------------------------------------------------
    def delay_us(self, us: float) -> None:
        """SysTick busy-wait: ``us`` microseconds plus the fixed cost of the call."""
        kind = type(us)
        # a plain float or int passes by its type alone (bool is neither); anything else is
        # checked in full (a float subclass such as numpy.float64 passes there)
        if not ((kind is float or kind is int) and us >= 0) and (
                not isinstance(us, _REAL) or isinstance(us, bool) or not us >= 0):
            raise ConfigError("us", us, "a delay >= 0 microseconds")
        self._spend(round(us * 1e6) + self._delay_call_ps)

    def delay_call_ps(self, us: float) -> int:
        """Duration of one ``delay_us(us)`` call in picoseconds (what the bus models sum)."""
        return round(us * 1e6) + self._delay_call_ps

    def monotonic_ns(self) -> int:
        return self.clock.now_ns

    def __repr__(self) -> str:
        return (f"<MCU {self.core.name} {self.arithmetic} -{self.optimisation} "
                f"{self.wait_states} WS, {len(self._costs)} routines>")
