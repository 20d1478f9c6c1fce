"""Operation counting: each operator records exactly one operation and computes the real value."""

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from emulator.opcount import Counted, CountedInt, CountingError, CountingOps, OpCounts


def test_each_real_operator_records_one_operation_and_the_exact_value():
    ops = CountingOps()
    x, y = ops.number(3.0), ops.number(-1.5)
    results = (x + y, x - y, x * y, x / y, -x, abs(y), 2.0 * x, 1.0 - x, 6.0 / x, x * x)
    assert [r.v for r in results] == [1.5, 4.5, -4.5, -2.0, -3.0, 1.5, 6.0, -2.0, 2.0, 9.0]
    assert ops.snapshot() == {"add": 1, "sub": 2, "mul": 3, "div": 2, "neg": 1, "abs": 1}


def test_comparisons_and_truth_are_counted_and_branch_on_the_real_value():
    ops = CountingOps()
    zero, n2, inf = ops.const(0.0), ops.number(2.0), ops.const(math.inf)
    assert zero < n2 < inf  # chained: two compares, as the C code does
    assert not (n2 > inf)
    assert bool(n2)
    assert ops.snapshot() == {"cmp": 4}


def test_library_functions_are_single_operations():
    ops = CountingOps("exact")
    x = ops.number(0.5)
    assert ops.sqrt(x).v == math.sqrt(0.5)
    assert ops.atan2(x, ops.number(2.0)).v == math.atan2(0.5, 2.0)
    assert ops.asin(x).v == math.asin(0.5)
    assert ops.sin(x).v == math.sin(0.5) and ops.cos(x).v == math.cos(0.5)
    assert ops.isfinite(x)
    assert ops.inv_sqrt(x).v == pytest.approx(1 / math.sqrt(0.5))
    assert ops.snapshot() == {"sqrt": 2, "atan2": 1, "asin": 1, "sin": 1, "cos": 1,
                              "classify": 1, "div": 1}


def test_fast_inverse_square_root_counts_the_bit_trick_and_is_close():
    ops = CountingOps("fast")
    value = ops.inv_sqrt(ops.number(2.0)).v
    assert abs(value * math.sqrt(2.0) - 1) < 0.0018  # one Newton step: below 0.18 %
    # a call, bits >> 1, magic - that, then 0.5x, y*y, *halfx, 1.5 - ..., y * (...)
    assert ops.snapshot() == {"call": 1, "ishift": 1, "iadd": 1, "mul": 4, "sub": 1}


def test_integer_operations_and_conversion_where_an_integer_meets_a_real():
    ops = CountingOps()
    a, b = ops.integer(-7), ops.integer(2)
    assert (a + b).v == -5 and (a - b).v == -9 and (a * b).v == -14
    assert (a // b).v == -3 and (a % b).v == -1  # C truncates toward zero
    assert (a >> 1).v == -4 and (b << 3).v == 16 and (a & 0xFF).v == 0xF9
    mean = a / 2  # int / int in Python is a real division: one i2f and one div
    assert isinstance(mean, Counted) and mean.v == -3.5
    scaled = a * 0.5  # an int times a real constant: i2f, mul
    assert scaled.v == -3.5
    assert ops.snapshot() == {"iadd": 2, "imul": 1, "idiv": 2, "ishift": 2, "ilogic": 1,
                              "i2f": 2, "div": 1, "mul": 1}


def test_integer_division_by_zero_gives_zero_as_the_cortex_m3_divider():
    ops = CountingOps()
    assert (ops.integer(5) // 0).v == 0


def test_escaping_the_count_is_an_error():
    ops = CountingOps()
    with pytest.raises(CountingError, match="float"):
        float(ops.number(1.0))
    with pytest.raises(CountingError):
        int(ops.integer(3))
    with pytest.raises(CountingError):
        range(ops.integer(3))
    with pytest.raises(CountingError, match="inv_sqrt"):
        CountingOps("approximate")


def test_op_counts_add_scale_compare_and_reject_unknown_ops():
    a = OpCounts({"mul": 2, "add": 1})
    b = OpCounts({"mul": 1, "cmp": 3})
    assert a + b == {"mul": 3, "add": 1, "cmp": 3}
    assert a * 3 == {"mul": 6, "add": 3}
    assert (a + b).total == 7
    assert hash(a) == hash(OpCounts({"add": 1, "mul": 2}))
    with pytest.raises(CountingError, match="fmul"):
        OpCounts({"fmul": 1})
    with pytest.raises(CountingError):
        OpCounts({"mul": -1})


def test_count_returns_the_result_and_starts_from_zero():
    ops = CountingOps()
    x = ops.number(2.0)
    _ = x * x
    result, counts = ops.count(lambda v: v + v, x)
    assert result.v == 4.0
    assert counts == {"add": 1}


_BINARY = {"+": (float.__add__, "add"), "-": (float.__sub__, "sub"), "*": (float.__mul__, "mul")}


@st.composite
def expressions(draw, depth=0):
    """Random arithmetic trees: ('leaf', value) or (operator, left, right)."""
    if depth >= 4 or draw(st.booleans()):
        return ("leaf", draw(st.floats(-100, 100, allow_nan=False)))
    op = draw(st.sampled_from(sorted(_BINARY)))
    return (op, draw(expressions(depth + 1)), draw(expressions(depth + 1)))


def _evaluate(tree, leaf):
    if tree[0] == "leaf":
        return leaf(tree[1])
    fn = {"+": lambda a, b: a + b, "-": lambda a, b: a - b, "*": lambda a, b: a * b}[tree[0]]
    return fn(_evaluate(tree[1], leaf), _evaluate(tree[2], leaf))


def _tally(tree, counts):
    if tree[0] != "leaf":
        counts[_BINARY[tree[0]][1]] = counts.get(_BINARY[tree[0]][1], 0) + 1
        _tally(tree[1], counts)
        _tally(tree[2], counts)
    return counts


@given(expressions())
def test_counts_equal_the_operators_of_any_expression_and_values_equal_floats(tree):
    ops = CountingOps()
    result = _evaluate(tree, ops.number)
    plain = _evaluate(tree, float)
    if isinstance(result, Counted):
        assert result.v == plain or (math.isnan(result.v) and math.isnan(plain))
    assert ops.snapshot() == _tally(tree, {})


@given(st.lists(st.integers(-32768, 32767), min_size=1, max_size=20))
def test_integer_sums_count_one_add_per_term(values):
    ops = CountingOps()
    total = 0
    for v in values:
        total = total + ops.integer(v)
    assert isinstance(total, CountedInt) and total.v == sum(values)
    assert ops.snapshot() == {"iadd": len(values)}
