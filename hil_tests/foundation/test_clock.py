"""Virtual clock: integer time, ordered events, cancel, real-time mode, the time stand-in."""

import time as real_time

import pytest
from hypothesis import given
from hypothesis import strategies as st

from emulator.clock import VirtualClock
from emulator.errors import ConfigError


def test_advance_fires_due_events_in_time_order_at_their_time():
    clock = VirtualClock()
    fired = []
    clock.schedule_at(300, lambda: fired.append(("c", clock.now_ns)))
    clock.schedule_at(100, lambda: fired.append(("a", clock.now_ns)))
    clock.schedule_after(200, lambda: fired.append(("b", clock.now_ns)))
    clock.advance(250)
    assert fired == [("a", 100), ("b", 200)]
    assert clock.now_ns == 250
    clock.advance(50)
    assert fired[-1] == ("c", 300)


def test_ties_fire_in_scheduling_order_and_cancel_removes():
    clock = VirtualClock()
    fired = []
    first = clock.schedule_at(10, fired.append, 1)
    clock.schedule_at(10, fired.append, 2)
    clock.schedule_at(10, fired.append, 3)
    first.cancel()
    assert clock.pending == 2
    clock.advance(10)
    assert fired == [2, 3]
    assert clock.next_event_ns() is None


def test_event_scheduled_by_an_event_fires_in_the_same_advance():
    clock = VirtualClock()
    fired = []
    clock.schedule_at(5, lambda: clock.schedule_after(5, lambda: fired.append(clock.now_ns)))
    clock.advance(20)
    assert fired == [10]


@pytest.mark.parametrize("bad", [-1, 1.5, "10"])
def test_bad_advance_names_the_argument(bad):
    with pytest.raises(ConfigError, match="ns="):
        VirtualClock().advance(bad)


def test_scheduling_in_the_past_is_refused():
    clock = VirtualClock()
    clock.advance(100)
    with pytest.raises(ConfigError, match="time_ns=50"):
        clock.schedule_at(50, lambda: None)


@given(st.lists(st.tuples(st.integers(0, 10_000), st.booleans()), max_size=40),
       st.lists(st.integers(0, 3_000), min_size=1, max_size=20))
def test_events_fire_once_in_order_and_time_is_monotonic(events, steps):
    clock = VirtualClock()
    fired = []
    handles = []
    for index, (t, cancel) in enumerate(events):
        handles.append((clock.schedule_at(t, lambda i=index: fired.append((clock.now_ns, i))),
                        cancel))
    for handle, cancel in handles:
        if cancel:
            handle.cancel()
    last = 0
    for step in steps:
        clock.advance(step)
        assert clock.now_ns >= last
        last = clock.now_ns
    expected = sorted((t, i) for i, (t, cancel) in enumerate(events)
                      if not cancel and t <= clock.now_ns)
    assert fired == expected


def test_time_module_is_bound_to_the_clock():
    clock = VirtualClock()
    vt = clock.time_module(epoch_s=1000.0)
    vt.sleep(0.25)
    assert clock.now_ns == 250_000_000
    assert vt.monotonic() == 0.25
    assert vt.monotonic_ns() == vt.perf_counter_ns() == 250_000_000
    assert vt.perf_counter() == 0.25
    assert vt.time() == 1000.25
    assert vt.strftime is real_time.strftime
    with pytest.raises(ValueError):
        vt.sleep(-1)


def test_third_party_module_pointed_at_the_clock():
    import types
    module = types.ModuleType("third_party")
    exec("import time\ndef wait_and_stamp():\n    time.sleep(0.5)\n    return time.monotonic()",
         module.__dict__)
    clock = VirtualClock()
    module.time = clock.time_module()
    assert module.wait_and_stamp() == 0.5
    assert clock.now_ns == 500_000_000


def test_realtime_mode_follows_the_wall_clock():
    clock = VirtualClock(realtime=True)
    start = real_time.monotonic()
    clock.advance(30_000_000)
    elapsed = real_time.monotonic() - start
    assert elapsed >= 0.029
    assert clock.lag_ns() < 50_000_000


def test_realtime_lag_is_reported_when_the_host_falls_behind():
    clock = VirtualClock(realtime=True)
    real_time.sleep(0.02)
    assert clock.lag_ns() >= 19_000_000


def test_local_clock_spends_its_own_time_without_holding_back_the_shared_clock():
    from emulator.clock import LocalClock

    shared = VirtualClock()
    local = LocalClock(shared)
    fired = []
    local.advance(500)
    assert (shared.now_ns, local.now_ns, local.busy_ahead_ns) == (0, 500, 500)
    local.schedule_after(100, lambda: fired.append(shared.now_ns))
    shared.advance(1000)
    assert fired == [600]
    assert local.now_ns == 1000 and local.busy_ahead_ns == 0


@given(st.lists(st.tuples(st.booleans(), st.integers(0, 5_000)), max_size=30),
       st.lists(st.integers(0, 20_000), max_size=5))
def test_a_local_clock_stepped_under_its_horizon_is_the_one_that_advances(steps, events):
    """Local time fires nothing, so its horizon is never reached: a fast path that steps
    ``now_ns`` (as the buses do under the horizon) leaves both clocks as ``advance`` does."""
    from emulator.clock import LocalClock

    pairs = []
    for _ in range(2):
        shared = VirtualClock()
        fired = []
        for t in events:
            shared.schedule_at(t, fired.append, t)
        pairs.append((shared, LocalClock(shared), fired))
    (stepped_shared, stepped, stepped_fired), (shared, advanced, fired) = pairs
    for move_shared, ns in steps:
        if move_shared:
            stepped_shared.advance(ns)
            shared.advance(ns)
            continue
        target = stepped.now_ns + ns
        assert target < stepped.horizon_ns
        stepped.now_ns = target
        advanced.advance(ns)
        assert stepped.now_ns == advanced.now_ns and stepped_fired == fired
    assert (stepped_shared.now_ns, stepped.busy_ahead_ns) == (shared.now_ns, advanced.busy_ahead_ns)


@given(st.lists(st.tuples(st.integers(0, 5_000), st.sampled_from(["event", "cancelled", "call"])),
                max_size=40),
       st.lists(st.integers(0, 2_000), min_size=1, max_size=12))
def test_call_at_takes_its_place_among_events_as_an_uncancelled_event_would(entries, steps):
    """call_at (no Event) and schedule_at share one queue: the same times, the same tie order
    (order of scheduling), and cancelled events alone left out, for pending and next_event_ns."""
    with_calls, with_events = VirtualClock(), VirtualClock()
    fired: dict[int, list] = {id(with_calls): [], id(with_events): []}
    for clock in (with_calls, with_events):
        log = fired[id(clock)]
        for index, (t, kind) in enumerate(entries):
            def note(i=index, clock=clock, log=log):
                log.append((clock.now_ns, i))
            if kind == "call" and clock is with_calls:
                assert clock.call_at(t, note) is None
            else:
                event = clock.schedule_at(t, note)
                if kind == "cancelled":
                    event.cancel()
    for step in steps:
        for clock in (with_calls, with_events):
            assert clock.pending == (sum(kind != "cancelled" for _, kind in entries)
                                     - len(fired[id(clock)]))
            clock.advance(step)
        assert with_calls.now_ns == with_events.now_ns
        assert with_calls.horizon_ns <= (with_calls.next_event_ns() or 1 << 63)
        assert with_calls.next_event_ns() == with_events.next_event_ns()
        assert fired[id(with_calls)] == fired[id(with_events)]


def test_call_at_in_the_past_is_refused_and_a_local_clock_calls_no_earlier_than_shared():
    from emulator.clock import LocalClock

    clock = VirtualClock()
    clock.advance(100)
    with pytest.raises(ConfigError, match="time_ns=50"):
        clock.call_at(50, lambda: None)
    local = LocalClock(clock)
    fired = []
    local.call_at(20, lambda: fired.append(clock.now_ns))
    clock.advance(0)
    assert fired == [100]
