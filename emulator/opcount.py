"""Operation counting: number types that record every arithmetic operation done with them.

A routine written with operators on the values it is given (the fusion filters, the firmware's
mean filter) can be run once on :class:`Counted` (a real number) and :class:`CountedInt` (an
integer) values. Each operator records one operation in the shared :class:`OpCounter` and
returns a new counted value holding the real result, so branches go the way they would with
ordinary numbers. :class:`CountingOps` is an ``ops`` namespace with the interface of the fusion
package's ``MathOps``/``Float32Ops`` (``number``, ``const``, ``sqrt``, ``inv_sqrt``, ``atan2``,
``asin``, ``sin``, ``cos``, ``isfinite``), so a filter built with it counts its own code.

What is counted (the names are the keys of the cycle tables in :mod:`emulator.mcu`):

real numbers  add sub mul div neg abs cmp sqrt atan2 asin sin cos classify
integers      iadd (add, subtract, negate) imul idiv (// and %) ishift ilogic icmp
conversions   i2f (an integer meeting a real number, as C converts int to float)
calls         call (a non-inlined function of the routine's own, e.g. the fast inverse sqrt)

Constants (Python ``int``/``float`` literals, values made by ``const``) cost nothing by
themselves, as compile-time constants do. Converting a counted value with ``float()`` or
``int()`` raises :class:`CountingError`: it would hide the operations that follow.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Callable, Iterable, Iterator, Mapping
from typing import Any

REAL_OPS = ("add", "sub", "mul", "div", "neg", "abs", "cmp", "sqrt", "atan2", "asin", "sin",
            "cos", "classify")
INT_OPS = ("iadd", "imul", "idiv", "ishift", "ilogic", "icmp")
CONVERSION_OPS = ("i2f",)
CALL_OPS = ("call",)
OP_NAMES = REAL_OPS + INT_OPS + CONVERSION_OPS + CALL_OPS


class CountingError(TypeError):
    """A counted value was used in a way that would escape the count."""


class OpCounts(Mapping[str, int]):
    """An immutable tally of operations: ``counts["mul"]``, ``a + b``, ``counts * n``."""

    __slots__ = ("_counts", "_hash")

    def __init__(self, counts: Mapping[str, int] | Iterable[tuple[str, int]] = ()) -> None:
        items = dict(counts)
        for op, n in items.items():
            if op not in OP_NAMES:
                raise CountingError(f"op={op!r} is not a counted operation; allowed: "
                                    f"{', '.join(OP_NAMES)}")
            if not isinstance(n, int) or isinstance(n, bool) or n < 0:
                raise CountingError(f"count of {op}={n!r} is not allowed: an integer >= 0")
        self._counts = {op: items[op] for op in OP_NAMES if items.get(op)}
        self._hash: int | None = None

    def __getitem__(self, op: str) -> int:
        return self._counts[op]

    def get(self, op: str, default: Any = 0) -> Any:
        return self._counts.get(op, default)

    def __iter__(self) -> Iterator[str]:
        return iter(self._counts)

    def __len__(self) -> int:
        return len(self._counts)

    def __add__(self, other: OpCounts) -> OpCounts:
        if not isinstance(other, OpCounts):
            return NotImplemented
        merged = dict(self._counts)
        for op, n in other._counts.items():
            merged[op] = merged.get(op, 0) + n
        return OpCounts(merged)

    def __mul__(self, times: int) -> OpCounts:
        if not isinstance(times, int) or isinstance(times, bool) or times < 0:
            return NotImplemented
        return OpCounts({op: n * times for op, n in self._counts.items()})

    __rmul__ = __mul__

    def __eq__(self, other: object) -> bool:
        if isinstance(other, OpCounts):
            return self._counts == other._counts
        if isinstance(other, Mapping):
            return self._counts == {k: v for k, v in other.items() if v}
        return NotImplemented

    def __hash__(self) -> int:
        if self._hash is None:
            self._hash = hash(tuple(self._counts.items()))
        return self._hash

    @property
    def total(self) -> int:
        """Number of operations of every kind."""
        return sum(self._counts.values())

    def __repr__(self) -> str:
        inner = ", ".join(f"{op}={n}" for op, n in self._counts.items())
        return f"OpCounts({inner})"


class OpCounter:
    """The mutable tally a set of counted values writes into."""

    __slots__ = ("counts",)

    def __init__(self) -> None:
        self.counts: dict[str, int] = {}

    def record(self, op: str, n: int = 1) -> None:
        counts = self.counts
        counts[op] = counts.get(op, 0) + n

    def snapshot(self) -> OpCounts:
        return OpCounts(self.counts)

    def reset(self) -> None:
        self.counts.clear()


def _real_value(other: Any, counter: OpCounter) -> float | None:
    """The value of ``other`` as an operand of a real-number operation (None: not a number).

    A counted integer meeting a real number is converted (one i2f), as C converts it.
    """
    if isinstance(other, Counted):
        return other.v
    if isinstance(other, CountedInt):
        counter.record("i2f")
        return float(other.v)
    if isinstance(other, int | float) and not isinstance(other, bool):
        return float(other)
    return None


class Counted:
    """A real number that records each operation done with it."""

    __slots__ = ("c", "v")

    def __init__(self, value: float, counter: OpCounter) -> None:
        self.v = float(value)
        self.c = counter

    # -- arithmetic -----------------------------------------------------------------------------
    def _binary(self, other: Any, op: str, fn: Callable[[float, float], float],
                reflected: bool = False) -> Counted:
        c = self.c
        o = _real_value(other, c)
        if o is None:
            return NotImplemented
        c.record(op)
        return Counted(fn(o, self.v) if reflected else fn(self.v, o), c)

    def __add__(self, other: Any) -> Counted:
        return self._binary(other, "add", float.__add__)

    def __radd__(self, other: Any) -> Counted:
        return self._binary(other, "add", float.__add__, True)

    def __sub__(self, other: Any) -> Counted:
        return self._binary(other, "sub", float.__sub__)

    def __rsub__(self, other: Any) -> Counted:
        return self._binary(other, "sub", float.__sub__, True)

    def __mul__(self, other: Any) -> Counted:
        return self._binary(other, "mul", float.__mul__)

    def __rmul__(self, other: Any) -> Counted:
        return self._binary(other, "mul", float.__mul__, True)

    def __truediv__(self, other: Any) -> Counted:
        return self._binary(other, "div", _divide)

    def __rtruediv__(self, other: Any) -> Counted:
        return self._binary(other, "div", _divide, True)

    def __neg__(self) -> Counted:
        self.c.record("neg")
        return Counted(-self.v, self.c)

    def __pos__(self) -> Counted:
        return self

    def __abs__(self) -> Counted:
        self.c.record("abs")
        return Counted(abs(self.v), self.c)

    def __pow__(self, exponent: Any) -> Counted:
        if exponent == 2 and not isinstance(exponent, Counted | CountedInt):
            self.c.record("mul")
            return Counted(self.v * self.v, self.c)
        raise CountingError(f"x ** {exponent!r} has no single counted operation; write it "
                            "with *, / or an ops function")

    # -- comparisons ----------------------------------------------------------------------------
    def _compare(self, other: Any, fn: Callable[[float, float], bool]) -> bool:
        c = self.c
        o = _real_value(other, c)
        if o is None:
            return NotImplemented
        c.record("cmp")
        return fn(self.v, o)

    def __lt__(self, other: Any) -> bool:
        return self._compare(other, float.__lt__)

    def __le__(self, other: Any) -> bool:
        return self._compare(other, float.__le__)

    def __gt__(self, other: Any) -> bool:
        return self._compare(other, float.__gt__)

    def __ge__(self, other: Any) -> bool:
        return self._compare(other, float.__ge__)

    def __eq__(self, other: Any) -> bool:
        return self._compare(other, float.__eq__)

    def __ne__(self, other: Any) -> bool:
        return self._compare(other, float.__ne__)

    def __bool__(self) -> bool:
        self.c.record("cmp")
        return self.v != 0.0

    __hash__ = None  # type: ignore[assignment]

    # -- escapes --------------------------------------------------------------------------------
    def __float__(self) -> float:
        raise CountingError("float() of a counted value would hide the operations that follow; "
                            "use operators and ops functions")

    def __int__(self) -> int:
        raise CountingError("int() of a counted value would hide the operations that follow")

    def __index__(self) -> int:
        raise CountingError("a counted value cannot be used as an index")

    def __repr__(self) -> str:
        return f"Counted({self.v!r})"


def _divide(a: float, b: float) -> float:
    if b == 0.0:
        return math.copysign(math.inf, a) if a else math.nan
    return a / b


class CountedInt:
    """An integer (a firmware integer variable) that records each operation done with it."""

    __slots__ = ("c", "v")

    def __init__(self, value: int, counter: OpCounter) -> None:
        if not isinstance(value, int) or isinstance(value, bool):
            raise CountingError(f"value={value!r} is not allowed: an int")
        self.v = value
        self.c = counter

    @staticmethod
    def _int_value(other: Any) -> int | None:
        if isinstance(other, CountedInt):
            return other.v
        if isinstance(other, int) and not isinstance(other, bool):
            return other
        return None

    def _to_real(self) -> Counted:
        self.c.record("i2f")
        return Counted(float(self.v), self.c)

    def _op(self, other: Any, op: str, fn: Callable[[int, int], int], reflected: bool = False,
            real: tuple[str, Callable[[float, float], float]] | None = None) -> Any:
        o = self._int_value(other)
        if o is None:
            if real is not None and isinstance(other, Counted | float):
                return self._to_real()._binary(other, real[0], real[1], reflected)
            return NotImplemented
        self.c.record(op)
        return CountedInt(fn(o, self.v) if reflected else fn(self.v, o), self.c)

    def __add__(self, other: Any) -> Any:
        return self._op(other, "iadd", int.__add__, False, ("add", float.__add__))

    def __radd__(self, other: Any) -> Any:
        return self._op(other, "iadd", int.__add__, True, ("add", float.__add__))

    def __sub__(self, other: Any) -> Any:
        return self._op(other, "iadd", int.__sub__, False, ("sub", float.__sub__))

    def __rsub__(self, other: Any) -> Any:
        return self._op(other, "iadd", int.__sub__, True, ("sub", float.__sub__))

    def __mul__(self, other: Any) -> Any:
        return self._op(other, "imul", int.__mul__, False, ("mul", float.__mul__))

    def __rmul__(self, other: Any) -> Any:
        return self._op(other, "imul", int.__mul__, True, ("mul", float.__mul__))

    def __floordiv__(self, other: Any) -> Any:
        return self._op(other, "idiv", _c_div)

    def __rfloordiv__(self, other: Any) -> Any:
        return self._op(other, "idiv", _c_div, True)

    def __mod__(self, other: Any) -> Any:
        return self._op(other, "idiv", _c_mod)

    def __lshift__(self, other: Any) -> Any:
        return self._op(other, "ishift", int.__lshift__)

    def __rshift__(self, other: Any) -> Any:
        return self._op(other, "ishift", int.__rshift__)

    def __and__(self, other: Any) -> Any:
        return self._op(other, "ilogic", int.__and__)

    __rand__ = __and__

    def __or__(self, other: Any) -> Any:
        return self._op(other, "ilogic", int.__or__)

    __ror__ = __or__

    def __xor__(self, other: Any) -> Any:
        return self._op(other, "ilogic", int.__xor__)

    __rxor__ = __xor__

    def __neg__(self) -> CountedInt:
        self.c.record("iadd")
        return CountedInt(-self.v, self.c)

    def __pos__(self) -> CountedInt:
        return self

    def __truediv__(self, other: Any) -> Counted:
        return self._to_real() / other

    def __rtruediv__(self, other: Any) -> Counted:
        return other / self._to_real()

    def _compare(self, other: Any, fn: Callable[[Any, Any], bool]) -> bool:
        o = self._int_value(other)
        if o is None:
            if isinstance(other, Counted | float):
                return self._to_real()._compare(other, fn)
            return NotImplemented
        self.c.record("icmp")
        return fn(self.v, o)

    def __lt__(self, other: Any) -> bool:
        return self._compare(other, int.__lt__)

    def __le__(self, other: Any) -> bool:
        return self._compare(other, int.__le__)

    def __gt__(self, other: Any) -> bool:
        return self._compare(other, int.__gt__)

    def __ge__(self, other: Any) -> bool:
        return self._compare(other, int.__ge__)

    def __eq__(self, other: Any) -> bool:
        return self._compare(other, int.__eq__)

    def __ne__(self, other: Any) -> bool:
        return self._compare(other, int.__ne__)

    def __bool__(self) -> bool:
        self.c.record("icmp")
        return self.v != 0

    __hash__ = None  # type: ignore[assignment]

    def __float__(self) -> float:
        raise CountingError("float() of a counted integer would hide the conversion; divide or "
                            "multiply it by a real number instead")

    def __int__(self) -> int:
        raise CountingError("int() of a counted integer would hide the operations that follow")

    def __index__(self) -> int:
        raise CountingError("a counted integer cannot be used as an index or a range bound")

    def __repr__(self) -> str:
        return f"CountedInt({self.v!r})"


def _c_div(a: int, b: int) -> int:
    """C integer division (truncates toward zero; x / 0 gives 0 as the Cortex-M3 UDIV/SDIV)."""
    if b == 0:
        return 0
    q = abs(a) // abs(b)
    return q if (a < 0) == (b < 0) else -q


def _c_mod(a: int, b: int) -> int:
    return a - b * _c_div(a, b) if b else a


_MAGIC = 0x5F3759DF


class CountingOps:
    """An ops namespace whose numbers count; ``count(fn, *args)`` runs one routine and tallies.

    ``inv_sqrt`` is ``"exact"`` (1/sqrt(x): one sqrt and one div) or ``"fast"`` (the bit-trick
    inverse square root with one Newton step, as firmware writes it: a function call, an integer
    shift and subtract on the bits, four multiplies and a subtract).
    """

    def __init__(self, inv_sqrt: str = "fast") -> None:
        if inv_sqrt not in ("exact", "fast"):
            raise CountingError(f"inv_sqrt={inv_sqrt!r} is not allowed: 'exact' or 'fast'")
        self.inv_sqrt_mode = inv_sqrt
        self.name = f"counting-{inv_sqrt}"
        self.counter = OpCounter()
        self.inv_sqrt = self._fast_inv_sqrt if inv_sqrt == "fast" else self._exact_inv_sqrt

    # -- the ops interface ----------------------------------------------------------------------
    def number(self, value: Any) -> Any:
        """Input conversion: plain numbers become counted values (free, as a load)."""
        if isinstance(value, Counted | CountedInt):
            return value
        if isinstance(value, int) and not isinstance(value, bool):
            return CountedInt(value, self.counter)
        return Counted(value, self.counter)

    def const(self, value: float) -> Counted:
        return Counted(value, self.counter)

    def integer(self, value: int) -> CountedInt:
        return CountedInt(value, self.counter)

    def _unary(self, x: Any, op: str, fn: Callable[[float], float]) -> Counted:
        value = _real_value(x, self.counter)
        if value is None:
            raise CountingError(f"{op}({x!r}): not a number")
        self.counter.record(op)
        try:
            return Counted(fn(value), self.counter)
        except ValueError:
            return Counted(math.nan, self.counter)

    def sqrt(self, x: Any) -> Counted:
        return self._unary(x, "sqrt", math.sqrt)

    def asin(self, x: Any) -> Counted:
        return self._unary(x, "asin", math.asin)

    def sin(self, x: Any) -> Counted:
        return self._unary(x, "sin", math.sin)

    def cos(self, x: Any) -> Counted:
        return self._unary(x, "cos", math.cos)

    def atan2(self, y: Any, x: Any) -> Counted:
        c = self.counter
        yv, xv = _real_value(y, c), _real_value(x, c)
        if yv is None or xv is None:
            raise CountingError(f"atan2({y!r}, {x!r}): not numbers")
        c.record("atan2")
        return Counted(math.atan2(yv, xv), c)

    def isfinite(self, x: Any) -> bool:
        value = _real_value(x, self.counter)
        if value is None:
            raise CountingError(f"isfinite({x!r}): not a number")
        self.counter.record("classify")
        return math.isfinite(value)

    def _exact_inv_sqrt(self, x: Any) -> Counted:
        return 1.0 / self.sqrt(x)

    def _fast_inv_sqrt(self, x: Any) -> Counted:
        # halfx = 0.5f*x; i = 0x5f3759df - (bits(x) >> 1); y = y * (1.5f - halfx*y*y)
        c = self.counter
        c.record("call")
        half_x = 0.5 * x
        bits = CountedInt(struct.unpack("<i", struct.pack("<f", _real_value(x, c)))[0], c)
        i = _MAGIC - (bits >> 1)
        y = Counted(struct.unpack("<f", struct.pack("<i", i.v & 0xFFFFFFFF))[0], c)
        return y * (1.5 - half_x * y * y)

    # -- counting -------------------------------------------------------------------------------
    def count(self, fn: Callable[..., Any], *args: Any) -> tuple[Any, OpCounts]:
        """Run ``fn(*args)`` from a zero tally; return its result and the operations it did."""
        self.counter.reset()
        result = fn(*args)
        return result, self.counter.snapshot()

    def reset(self) -> None:
        self.counter.reset()

    def snapshot(self) -> OpCounts:
        return self.counter.snapshot()

