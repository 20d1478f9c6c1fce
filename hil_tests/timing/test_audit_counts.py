"""The audit's compute figures do not depend on when the garbage collector runs.

A suspended generator that becomes garbage is closed by the collector, which runs its frame: a
profiler sees a "call". If that happens while a routine is being counted, the routine gains a
call it never makes (seen when pytest left a parser's generator behind), and the modelled time,
the docs tables and the audit would depend on test order.
"""

import functools
import gc

from hil import costs

N = 200


def _running_sums(values):
    sums = [values[0]]
    for v in values[1:]:
        sums.append(sums[-1] + v)  # kept: the collector's allocation count grows
    return sums


def _suspended_generator_in_a_cycle() -> None:
    def lexer():
        yield 1
        yield 2

    holder = {}
    generator = lexer()
    next(generator)  # suspended: closing it runs its frame again
    holder["self"] = holder  # a reference cycle: only the cyclic collector frees it
    holder["generator"] = generator


def _counts(with_garbage: bool):
    threshold = gc.get_threshold()

    def prepare(ops):
        values = [ops.number(float(k)) for k in range(N)]
        gc.collect()  # the allocation count starts from zero
        if with_garbage:
            _suspended_generator_in_a_cycle()
        # a collection once the count has run past the set-up: during the additions, each of
        # which keeps a new counted number
        gc.set_threshold(N // 2)
        return functools.partial(_running_sums, values)  # no frame of its own to count

    try:
        return costs.count_routine(_running_sums, ("gc", with_garbage), prepare)
    finally:
        gc.set_threshold(*threshold)


def test_counting_is_not_disturbed_by_the_garbage_collector():
    clean = _counts(with_garbage=False)
    assert clean["call"] == 1 and clean["add"] == N - 1
    assert _counts(with_garbage=True) == clean
