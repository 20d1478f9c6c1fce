"""The scalar filters are generic over the number type: an operation-counting type runs through.

A cost model counts the operations of this very code; this trivial counting type stands in for it.
"""

import math
from collections import Counter

import pytest

from fusion import GyroIntegrator, Madgwick2011, Mahony, PaperFilter

COUNTS: Counter = Counter()


class Counted:
    """A float that counts every arithmetic operation and comparison done on it."""

    __slots__ = ("v",)

    def __init__(self, v):
        self.v = v.v if isinstance(v, Counted) else float(v)

    @staticmethod
    def _val(other):
        return other.v if isinstance(other, Counted) else float(other)

    def _op(self, name, result):
        COUNTS[name] += 1
        return Counted(result)

    def __add__(self, o):
        return self._op("add", self.v + self._val(o))

    def __radd__(self, o):
        return self._op("add", self._val(o) + self.v)

    def __sub__(self, o):
        return self._op("sub", self.v - self._val(o))

    def __rsub__(self, o):
        return self._op("sub", self._val(o) - self.v)

    def __mul__(self, o):
        return self._op("mul", self.v * self._val(o))

    def __rmul__(self, o):
        return self._op("mul", self._val(o) * self.v)

    def __truediv__(self, o):
        return self._op("div", self.v / self._val(o))

    def __rtruediv__(self, o):
        return self._op("div", self._val(o) / self.v)

    def __neg__(self):
        return self._op("neg", -self.v)

    def _cmp(self, result):
        COUNTS["cmp"] += 1
        return result

    def __lt__(self, o):
        return self._cmp(self.v < self._val(o))

    def __le__(self, o):
        return self._cmp(self.v <= self._val(o))

    def __gt__(self, o):
        return self._cmp(self.v > self._val(o))

    def __ge__(self, o):
        return self._cmp(self.v >= self._val(o))

    def __bool__(self):
        raise TypeError("a filter branched on a number's truth value")


class CountingOps:
    number = None
    const = Counted

    @staticmethod
    def _call(name, fn, *args):
        COUNTS[name] += 1
        return Counted(fn(*(a.v for a in args)))

    def sqrt(self, x):
        return self._call("sqrt", math.sqrt, x)

    def inv_sqrt(self, x):
        return self._call("inv_sqrt", lambda v: 1.0 / math.sqrt(v), x)

    def atan2(self, y, x):
        return self._call("atan2", math.atan2, y, x)

    def asin(self, x):
        return self._call("asin", math.asin, x)

    def sin(self, x):
        return self._call("sin", math.sin, x)

    def cos(self, x):
        return self._call("cos", math.cos, x)

    def isfinite(self, x):
        COUNTS["isfinite"] += 1
        return math.isfinite(x.v)


GYRO = (0.1, -0.2, 0.3)
ACCEL = (0.5, 0.2, 9.7)
MAG = (0.1, 0.35, -0.25)


def counted(values):
    return tuple(Counted(v) for v in values)


def test_paper_filter_update_and_euler_run_on_a_counting_type():
    plain = PaperFilter()
    plain.update(GYRO, ACCEL, MAG)
    expected_q, expected_e = plain.quaternion, plain.euler_deg

    filt = PaperFilter(ops=CountingOps())
    COUNTS.clear()
    q = filt.update(counted(GYRO), counted(ACCEL), counted(MAG))
    assert all(isinstance(c, Counted) for c in q)
    assert [c.v for c in q] == pytest.approx(expected_q, abs=1e-15)
    assert [c.v for c in filt.euler_deg] == pytest.approx(expected_e, abs=1e-12)
    assert COUNTS["mul"] > 100
    assert COUNTS["add"] + COUNTS["sub"] > 100
    # a and m normalised, one gradient per RK2 stage, q renormalised
    assert COUNTS["inv_sqrt"] == 5
    assert COUNTS["atan2"] == 2 and COUNTS["asin"] == 1


def test_step_and_euler_are_counted_separately():
    filt = PaperFilter(ops=CountingOps())
    COUNTS.clear()
    q = filt.step(*counted(GYRO), *counted(ACCEL), *counted(MAG))
    step_counts = Counter(COUNTS)
    COUNTS.clear()
    filt.euler(q)
    euler_counts = Counter(COUNTS)
    assert step_counts["atan2"] == step_counts["asin"] == 0
    assert euler_counts["inv_sqrt"] == 0
    assert euler_counts["atan2"] == 2 and euler_counts["asin"] == 1
    assert 10 < euler_counts["mul"] < step_counts["mul"]


@pytest.mark.parametrize("make", [Madgwick2011, Mahony])
def test_other_marg_filters_run_on_a_counting_type(make):
    plain = make()
    plain.update(GYRO, ACCEL, MAG)
    filt = make(ops=CountingOps())
    COUNTS.clear()
    filt.update(counted(GYRO), counted(ACCEL), counted(MAG))
    assert [c.v for c in filt.quaternion] == pytest.approx(plain.quaternion, abs=1e-15)
    assert COUNTS["mul"] > 50 and COUNTS["sqrt"] == 1


def test_gyro_integrator_runs_on_a_counting_type():
    filt = GyroIntegrator(ops=CountingOps())
    COUNTS.clear()
    filt.update(counted(GYRO))
    assert COUNTS["mul"] > 30 and COUNTS["inv_sqrt"] == 1 and COUNTS["isfinite"] == 1
