"""MCU.delay_us and MCU.run spend time exactly as clock.advance would: the same carried
picoseconds, the same end time, and every event that falls due fired at its own time, whether
or not one falls due before the end."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from emulator.clock import VirtualClock
from emulator.errors import ConfigError
from emulator.mcu import MCU
from emulator.opcount import OP_NAMES, OpCounts

steps = st.lists(st.one_of(st.tuples(st.just("delay"), st.floats(0, 50, allow_nan=False)),
                           st.tuples(st.just("run"), st.just(0))), max_size=30)


@given(steps, st.lists(st.integers(0, 400_000), max_size=6))
def test_delays_and_routines_end_where_advance_ends(ops, events_at):
    clock = VirtualClock()
    mcu = MCU(clock)
    mcu.set_costs({"work": OpCounts({OP_NAMES[0]: 7, OP_NAMES[1]: 3})})
    fired = []
    for t in events_at:
        clock.schedule_at(t, lambda t=t: fired.append((t, clock.now_ns)))
    carry = 0
    expected_ns = 0
    for kind, us in ops:
        if kind == "delay":
            mcu.delay_us(us)
            ps = round(us * 1e6) + mcu.delay_call_ps(0)
        else:
            mcu.run("work", lambda: None)
            ps = round(mcu.routine_ns("work") * 1000)
        carry += ps
        expected_ns = carry // 1000
        assert clock.now_ns == expected_ns
    due = [(t, t) for t in sorted(events_at) if t <= expected_ns] if ops else []
    assert fired == due



@given(st.lists(st.one_of(st.floats(0, 50, allow_nan=False), st.integers(0, 50),
                          st.floats(0, 50, allow_nan=False).map(np.float64)), max_size=20),
       st.lists(st.integers(0, 400_000), max_size=4))
def test_a_plain_number_and_a_float_subclass_delay_alike(delays, events_at):
    """delay_us's check by type (float, int) and its full check (numpy floats) spend the same
    time, and events fire on the way as advance fires them."""
    clocks = VirtualClock(), VirtualClock()
    mcus = [MCU(clock) for clock in clocks]
    fired: list[list] = [[], []]
    for clock, log in zip(clocks, fired, strict=True):
        for t in events_at:
            clock.schedule_at(t, lambda t=t, clock=clock, log=log: log.append((t, clock.now_ns)))
    for us in delays:
        mcus[0].delay_us(us)
        mcus[1].delay_us(np.float64(us))
        assert clocks[0].now_ns == clocks[1].now_ns
    assert fired[0] == fired[1]


@pytest.mark.parametrize("bad", [-1, -0.5, float("nan"), True, "3", None])
def test_a_bad_delay_is_refused_by_name(bad):
    with pytest.raises(ConfigError, match="us="):
        MCU(VirtualClock()).delay_us(bad)
