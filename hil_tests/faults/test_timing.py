"""Fault timing: windows from at/for/every, probability per window and per event, seeded."""

import pytest
from hypothesis import given
from hypothesis import strategies as st

from emulator.errors import ConfigError
from emulator.faults import AddressNack, BiasStep, FaultTiming

MS = 1_000_000


def test_one_window_from_at_for_its_length():
    timing = FaultTiming(at_s=0.010, for_s=0.005)
    assert timing.window_of(10 * MS - 1) is None
    assert timing.window_of(10 * MS) == 0
    assert timing.window_of(15 * MS - 1) == 0
    assert timing.window_of(15 * MS) is None


def test_open_window_lasts_for_ever():
    timing = FaultTiming(at_s=1.0)
    assert timing.window_of(10**9 - 1) is None
    assert timing.window_of(10**15) == 0
    assert timing.bounds(0) == (10**9, None)


def test_repeated_windows_are_numbered():
    timing = FaultTiming(at_s=0.001, for_s=0.002, every_s=0.010)
    assert [timing.window_of(t * MS) for t in (0, 1, 2, 3, 11, 12, 13, 21)] == \
        [None, 0, 0, None, 1, 1, None, 2]
    assert timing.windows_between(0, 25 * MS) == [
        (0, 1 * MS, 3 * MS), (1, 11 * MS, 13 * MS), (2, 21 * MS, 23 * MS)]
    assert timing.first_window_from(5 * MS) == 1


@given(at=st.integers(0, 10**6), length=st.integers(1, 10**6), gap=st.integers(0, 10**6),
       t=st.integers(0, 10**8))
def test_window_of_agrees_with_bounds(at, length, gap, t):
    timing = FaultTiming(at_s=at / 1e9, for_s=length / 1e9, every_s=(length + gap) / 1e9)
    index = timing.window_of(t)
    if index is None:
        following = timing.first_window_from(t)
        start, _ = timing.bounds(following)
        assert start > t
        if following:
            assert timing.bounds(following - 1)[1] <= t
    else:
        start, end = timing.bounds(index)
        assert start <= t < end


@pytest.mark.parametrize("keywords, argument", [
    ({"at_s": -1.0}, "at_s"),
    ({"for_s": 0.0}, "for_s"),
    ({"for_s": float("nan")}, "for_s"),
    ({"every_s": 1.0}, "for_s"),
    ({"for_s": 2.0, "every_s": 1.0}, "for_s"),
    ({"probability": 1.5}, "probability"),
    ({"probability": True}, "probability"),
])
def test_bad_timing_is_refused_by_name(keywords, argument):
    with pytest.raises(ConfigError) as error:
        FaultTiming(**keywords)
    assert error.value.argument == argument


def test_event_probability_hits_about_that_fraction_and_repeats_with_the_seed():
    def hits(seed):
        fault = AddressNack(0x1E, FaultTiming(probability=0.25), seed=seed)
        return [fault.hits(t) for t in range(4000)]

    first = hits(7)
    assert 0.2 < sum(first) / len(first) < 0.3
    assert hits(7) == first
    assert hits(8) != first


def test_window_decision_depends_on_the_index_only():
    timing = FaultTiming(for_s=0.001, every_s=0.002, probability=0.5)
    asked_in_order = BiasStep(1.0, timing, seed=3)
    asked_backwards = BiasStep(1.0, timing, seed=3)
    forward = [asked_in_order.window_happens(i) for i in range(200)]
    backward = [asked_backwards.window_happens(i) for i in reversed(range(200))][::-1]
    assert forward == backward
    assert 60 < sum(forward) < 140


def test_probability_one_draws_nothing_and_zero_never_hits():
    sure = AddressNack(0x1E)
    assert all(sure.hits(t) for t in range(100))
    assert sure._event_draws._i == 0
    never = AddressNack(0x1E, FaultTiming(probability=0.0))
    assert not any(never.hits(t) for t in range(100))
