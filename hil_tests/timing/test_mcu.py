"""The MCU cost model: cycle tables, the Compute/Delay/Clock services, bad configuration."""

import pytest
from hypothesis import given
from hypothesis import strategies as st

from drivers.hal import Clock, Compute, Delay
from emulator.clock import VirtualClock
from emulator.errors import ConfigError
from emulator.mcu import ARITHMETICS, CORES, MCU, OPERAND_CYCLES, CycleTable, arithmetic_for
from emulator.opcount import OP_NAMES, OpCounts

ROUTINE = OpCounts({"mul": 10, "add": 5, "sqrt": 1, "iadd": 3, "call": 1})


def test_the_mcu_is_the_firmware_platform():
    mcu = MCU(VirtualClock())
    assert isinstance(mcu, Compute) and isinstance(mcu, Delay) and isinstance(mcu, Clock)


def test_routine_time_is_counts_times_table_cycles_over_the_clock():
    mcu = MCU(VirtualClock(), "stm32f103-72", "gcc-single", optimisation="O2")
    table = ARITHMETICS["gcc-single"].cycles
    operand = OPERAND_CYCLES["O2"]
    # 2 wait states: the GCC figures' 2-WS column (timing-notes 2.1)
    expected = (10 * (table["mul"][1] + operand["soft-single"])
                + 5 * (table["add"][1] + operand["soft-single"])
                + (table["sqrt"][1] + operand["soft-single"])
                + 3 * (1.0 + operand["int"]) + 14.0)
    assert mcu.cycles(ROUTINE) == pytest.approx(expected)
    assert mcu.time_ns(ROUTINE) == pytest.approx(expected / 72e6 * 1e9)


def test_wait_states_interpolate_between_the_measured_columns():
    clock = VirtualClock()
    zero, one, two = (MCU(clock, flash_wait_states=ws).cycles(ROUTINE) for ws in (0, 1, 2))
    assert zero < one < two
    assert one == pytest.approx((zero + two) / 2)


def test_run_returns_the_result_and_spends_the_modelled_time_exactly():
    clock = VirtualClock()
    mcu = MCU(clock)
    mcu.set_costs({"fuse": ROUTINE})
    per_call_ps = mcu.cycles_to_ps(mcu.cycles(ROUTINE))
    for _ in range(1000):
        assert mcu.run("fuse", lambda a, b: a + b, 2, 3) == 5
    # sub-nanosecond remainders are carried, not lost
    assert clock.now_ns == (1000 * per_call_ps) // 1000


def test_run_spends_the_time_even_when_the_routine_raises():
    clock = VirtualClock()
    mcu = MCU(clock)
    mcu.set_costs({"fuse": ROUTINE})

    def broken():
        raise ZeroDivisionError

    with pytest.raises(ZeroDivisionError):
        mcu.run("fuse", broken)
    assert clock.now_ns == int(mcu.routine_ns("fuse"))


def test_a_missing_routine_is_a_clear_error_naming_the_known_ones():
    mcu = MCU(VirtualClock())
    mcu.set_costs({"attitude": ROUTINE})
    with pytest.raises(ConfigError, match=r"routine='atittude'.*'attitude'"):
        mcu.run("atittude", lambda: None)
    with pytest.raises(ConfigError, match="OpCounts"):
        mcu.set_costs({"x": {"mul": 1}})


def test_trace_records_each_run():
    clock = VirtualClock()
    mcu = MCU(clock)
    mcu.set_costs({"fuse": ROUTINE})
    mcu.trace = []
    mcu.run("fuse", lambda: None)
    mcu.run("fuse", lambda: None)
    assert [(r, start) for r, start, _ in mcu.trace] == [("fuse", 0), ("fuse", mcu.trace[0][2])]


def test_a_routine_can_be_costed_as_built_with_another_optimisation():
    mcu = MCU(VirtualClock(), optimisation="O2")
    mcu.set_costs({"loop": OpCounts({"iadd": 6, "icmp": 7})}, optimisation="O0")
    assert mcu.routine_ns("loop") == pytest.approx(
        mcu.time_ns(OpCounts({"iadd": 6, "icmp": 7}), "O0"))
    assert mcu.routine_ns("loop") > mcu.time_ns(OpCounts({"iadd": 6, "icmp": 7}))


def test_delay_us_adds_the_systick_call_cost_and_monotonic_reads_the_clock():
    clock = VirtualClock()
    mcu = MCU(clock)
    mcu.delay_us(2)
    # 2 us plus the fixed cost of one SysTick delay_us call (about 0.45 us, timing-notes 1.2)
    assert 2_400 <= clock.now_ns <= 2_500
    assert mcu.monotonic_ns() == clock.now_ns
    assert clock.now_ns == mcu.delay_call_ps(2) // 1000
    with pytest.raises(ConfigError, match="us"):
        mcu.delay_us(-1)


def test_every_arithmetic_prices_every_counted_operation():
    for core in CORES.values():
        for name in core.arithmetics:
            for optimisation in OPERAND_CYCLES:
                table = CycleTable.build(core, ARITHMETICS[name], optimisation,
                                         core.default_wait_states)
                assert set(table.per_op) == set(OP_NAMES)
                assert all(c > 0 for c in table.per_op.values())


def test_the_fpu_makes_single_precision_an_order_of_magnitude_cheaper():
    clock = VirtualClock()
    m3 = MCU(clock, "stm32f103-72", "gcc-single")
    m4 = MCU(clock, "stm32f407-168", "fpv4-single")
    m4_double = MCU(clock, "stm32f407-168", "fpv4-double")
    work = OpCounts({"mul": 100, "add": 80, "div": 4, "sqrt": 4})
    assert m3.time_ns(work) / m4.time_ns(work) > 10
    # double precision stays in software on the M4F: little more than the clock ratio
    m3_double = MCU(clock, "stm32f103-72", "gcc-double")
    ratio = m3_double.time_ns(work) / m4_double.time_ns(work)
    assert 168 / 72 <= ratio < 4


def test_double_precision_costs_more_than_single_on_the_m3():
    clock = VirtualClock()
    work = OpCounts({"mul": 100, "add": 80, "div": 4, "sqrt": 4, "atan2": 2})
    single, mixed, double = (MCU(clock, arithmetic=a).time_ns(work)
                             for a in ("gcc-single", "gcc-single-double-libm", "gcc-double"))
    assert single < mixed < double


def test_float_presets_per_core():
    assert arithmetic_for("stm32f103-72", "double") == "gcc-double"
    assert arithmetic_for("stm32f407-168", "single") == "fpv4-single"
    with pytest.raises(ConfigError, match="float"):
        arithmetic_for("stm32f103-72", "half")


@pytest.mark.parametrize(("kwargs", "argument"), [
    ({"core": "stm32f103-48"}, "core"),
    ({"arithmetic": "fpv4-single"}, "arithmetic"),
    ({"optimisation": "O3"}, "optimisation"),
    ({"flash_wait_states": 3}, "flash_wait_states"),
    ({"core": "stm32f407-168", "flash_wait_states": 2}, "flash_wait_states"),
])
def test_bad_configuration_names_the_argument(kwargs, argument):
    with pytest.raises(ConfigError, match=argument):
        MCU(VirtualClock(), **kwargs)


@given(st.lists(st.tuples(st.sampled_from(("run", "delay")), st.floats(0, 50)), max_size=12),
       st.lists(st.integers(0, 200_000), max_size=4))
def test_runs_and_delays_spend_what_advance_spends_and_fire_events_at_their_time(steps,
                                                                                 events):
    """MCU time reaches the clock by stepping now_ns while nothing falls due, and through
    VirtualClock.advance otherwise: the clock ends, and every event fires, where a clock
    advanced by each step's whole nanoseconds (the remainder carried) would have them."""
    clock, reference = VirtualClock(), VirtualClock()
    mcu = MCU(clock)
    mcu.set_costs({"fuse": ROUTINE})
    fired, expected = [], []
    for at in events:
        clock.schedule_at(at, lambda at=at: fired.append((at, clock.now_ns)))
        reference.schedule_at(at, lambda at=at: expected.append((at, reference.now_ns)))
    carry = 0
    for kind, us in steps:
        if kind == "run":
            mcu.run("fuse", lambda: None)
            ps = mcu.cycles_to_ps(mcu.cycles(ROUTINE))
        else:
            mcu.delay_us(us)
            ps = mcu.delay_call_ps(us)
        ns, carry = divmod(carry + ps, 1000)
        reference.advance(ns)
        assert clock.now_ns == reference.now_ns
    assert fired == expected
