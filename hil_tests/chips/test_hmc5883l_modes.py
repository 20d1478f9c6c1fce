"""Continuous, single and idle modes over virtual time; DRDY pulses (§1.4, §2.3, §3.3)."""

from __future__ import annotations

import itertools

import pytest

from emulator.chips.hmc5883l import PERIODS_NS
from emulator.chips.hmc5883l_map import RATES_HZ
from emulator.gpio import Pin

from .test_hmc5883l_rig import MS, US, Bench

WINDOW = 250 * US  # RDY low / DRDY low before each result (§1.4)
T0 = 100 * MS


def rdy(bench: Bench) -> int:
    return bench.chip.read_register(0x09) & 1


def mr(bench: Bench) -> int:
    bench.chip.sync()
    return bench.chip.regs.peek(0x02)  # a bus read of MR would lock the data (§2.5)


def edges(pin: Pin, edge: str = "rising") -> list[int]:
    times: list[int] = []
    pin.on_edge(lambda p, _level: times.append(p.clock.now_ns), edge)
    return times


def test_rate_table_periods():
    assert [round(1e9 / p, 2) for p in PERIODS_NS] == list(RATES_HZ)
    assert RATES_HZ == (0.75, 1.5, 3.0, 7.5, 15.0, 30.0, 75.0)


def test_power_on_single_measurement_at_56_ms():
    # §3.4: MR = single at reset; the first result about 56 ms after power-up, then idle.
    bench = Bench(settle=False)
    bench.until(56 * MS - 1)
    assert rdy(bench) == 0 and mr(bench) == 0x01
    bench.until(56 * MS)
    assert rdy(bench) == 1 and mr(bench) == 0x03
    _x, y, z = bench.data()
    assert y > 300 and z < -200  # the Earth field, level and facing north (§7.1)


def test_a_part_powered_long_ago_has_its_power_on_result():
    bench = Bench(settle=False, power_on_ns=-10**9)
    assert bench.read(0x0A, 3) == b"H43"  # no 200 us wait
    assert rdy(bench) == 1 and mr(bench) == 0x03
    assert bench.data()[1] > 300  # measured with the world's field connected


def test_single_measurement_takes_6_ms_then_idles():
    bench = Bench()
    bench.until(T0)
    bench.chip.write_register(0x02, 0x01)
    assert bench.chip.mode == "single"
    bench.until(T0 + 6 * MS - 1)
    assert rdy(bench) == 0
    bench.until(T0 + 6 * MS)
    assert rdy(bench) == 1
    assert mr(bench) == 0x03 and bench.chip.mode == "idle"
    first = bench.data()
    bench.world.hold(yaw=90)
    bench.wait_ms(1000)
    assert bench.data() == first  # no further measurement in idle
    assert bench.chip.measurements == 2  # the power-on one and this one


def test_single_measurement_leaves_hs_bit_and_option_0x83():
    bench = Bench()
    bench.chip.write_register(0x02, 0x81)
    bench.wait_ms(7)
    assert mr(bench) == 0x83
    bench = Bench(mr_after_single=0x83)
    bench.chip.write_register(0x02, 0x01)
    bench.wait_ms(7)
    assert mr(bench) == 0x83


def test_drdy_pulse_low_for_250_us_at_each_single_result():
    bench = Bench()
    pin = bench.connect_drdy()
    assert pin.value == 1  # idle high
    falls, rises = edges(pin, "falling"), edges(pin, "rising")
    bench.until(T0)
    bench.chip.write_register(0x02, 0x01)
    bench.wait_ms(10)
    assert falls == [T0 + 6 * MS - WINDOW]
    assert rises == [T0 + 6 * MS]


def test_polled_drdy_and_rdy_inside_the_update_window():
    bench = Bench()
    pin = Pin("DRDY", bench.clock)
    bench.chip.connect_pin("DRDY", pin)  # nobody listens: the level is computed on reading
    bench.until(T0)
    bench.chip.write_register(0x02, 0x01)
    bench.until(T0 + 6 * MS - WINDOW - 1)
    assert pin.value == 1
    bench.until(T0 + 6 * MS - WINDOW)
    assert pin.value == 0 and rdy(bench) == 0
    bench.until(T0 + 6 * MS - 1)
    assert pin.value == 0 and rdy(bench) == 0
    bench.until(T0 + 6 * MS)
    assert pin.value == 1 and rdy(bench) == 1
    assert bench.clock.pending == 0  # no events were scheduled for a pin nobody listens to


@pytest.mark.parametrize("code", range(7))
def test_continuous_mode_paces_at_the_output_rate(code):
    # §2.3 / Rev E table 12: first result 2/f_DO after the MR write, then one every 1/f_DO.
    bench = Bench()
    pin = bench.connect_drdy()
    rises = edges(pin)
    period = PERIODS_NS[code]
    bench.until(T0)
    bench.chip.write_register(0x00, code << 2)
    bench.chip.write_register(0x02, 0x00)
    bench.until(T0 + 7 * period)
    assert rises == [T0 + (2 + k) * period for k in range(6)]
    assert bench.chip.mode == "continuous" and mr(bench) == 0x00


@pytest.mark.parametrize("averaging", [0, 1, 2, 3])
def test_averaging_does_not_change_the_output_rate(averaging):
    # §3.3 [model]: period 1/f_DO for every MA.
    bench = Bench()
    pin = bench.connect_drdy()
    rises = edges(pin)
    bench.until(T0)
    bench.chip.write_register(0x00, averaging << 5 | 6 << 2)  # 75 Hz
    bench.chip.write_register(0x02, 0x00)
    bench.until(T0 + 1000 * MS)
    assert len(rises) == 74  # results at 2/75 s .. 75/75 s


def test_continuous_start_option_one_measurement():
    # §6 item 18: the operational example's 6 ms instead of 2/f_DO.
    bench = Bench(continuous_start="one-measurement")
    pin = bench.connect_drdy()
    rises = edges(pin)
    bench.until(T0)
    bench.chip.write_register(0x02, 0x00)
    period = PERIODS_NS[4]
    bench.until(T0 + 6 * MS + 2 * period)
    assert rises == [T0 + 6 * MS + k * period for k in range(3)]


def test_cra_write_restarts_the_continuous_schedule():
    bench = Bench()
    pin = bench.connect_drdy()
    rises = edges(pin)
    period = PERIODS_NS[4]
    bench.until(T0)
    bench.chip.write_register(0x02, 0x00)
    restart = T0 + 2 * period + period // 2
    bench.until(restart)
    bench.chip.write_register(0x00, 0x10)
    bench.until(restart + 3 * period)
    assert rises == [T0 + 2 * period, restart + 2 * period, restart + 3 * period]


def test_crb_write_does_not_restart_the_schedule():
    bench = Bench()
    pin = bench.connect_drdy()
    rises = edges(pin)
    period = PERIODS_NS[4]
    bench.until(T0)
    bench.chip.write_register(0x02, 0x00)
    bench.until(T0 + 2 * period + period // 2)
    bench.chip.write_register(0x01, 0x60)
    bench.until(T0 + 4 * period)
    assert rises == [T0 + k * period for k in (2, 3, 4)]


@pytest.mark.parametrize("mode", [0x02, 0x03])
def test_idle_modes_stop_measuring_and_keep_registers(mode):
    bench = Bench()
    pin = bench.connect_drdy()
    rises = edges(pin)
    bench.chip.write_register(0x02, 0x00)
    bench.wait_ms(230)  # between two results, no update window open
    bench.chip.write_register(0x00, 0x78)
    bench.chip.write_register(0x02, mode)
    count = len(rises)
    kept = bench.data()
    bench.world.hold(yaw=180)
    bench.wait_ms(2000)
    assert len(rises) == count
    assert bench.data() == kept
    assert bench.chip.mode == "idle"
    assert bench.read(0x00, 2) == bytes([0x78, 0x20])


def test_measurements_wait_for_the_analog_side_after_power_on():
    # §3.3: analog ready 50 ms after power-on.
    bench = Bench(settle=False)
    pin = bench.connect_drdy()
    rises = edges(pin)
    bench.until(1 * MS)
    bench.chip.write_register(0x02, 0x00)
    period = PERIODS_NS[4]
    bench.until(50 * MS + 3 * period)
    assert rises == [50 * MS + 2 * period, 50 * MS + 3 * period]


def test_reserved_rate_code_gives_no_continuous_results():
    bench = Bench()
    pin = bench.connect_drdy()
    rises = edges(pin)
    bench.chip.write_register(0x00, 0x1C)
    bench.chip.write_register(0x02, 0x00)
    bench.wait_ms(1000)
    assert rises == []
    assert any("DO = 111" in m for m in bench.messages())


def test_single_shot_retriggered_on_each_drdy_edge_runs_at_one_over_6_ms():
    # §3.3: re-triggering on DRDY is the way past 75 Hz; with a zero-time re-trigger each
    # shot lasts exactly the 6 ms measurement time.
    bench = Bench()
    pin = bench.connect_drdy()
    rises = edges(pin)
    pin.on_edge(lambda _p, _l: bench.chip.write_register(0x02, 0x01), "rising")
    bench.until(T0)
    bench.chip.write_register(0x02, 0x01)
    bench.until(T0 + 1000 * MS)
    assert len(rises) == 166
    assert {b - a for a, b in itertools.pairwise(rises)} == {6 * MS}


def test_lazy_catch_up_matches_stepwise_time():
    # Skipping unobservable results must not change what can be read: a noise-free part sees
    # the same bytes at the same instants whether its state is brought up to date rarely or
    # at every millisecond (the gain pipeline included: CRB changes in between).
    def run(step_ns: int) -> list[bytes]:
        bench = Bench(ideal=True)
        bench.world.spin(z=30.0, x=10.0)
        bench.chip.write_register(0x00, 0x18)
        bench.chip.write_register(0x02, 0x00)
        out = []
        for gain in (0x20, 0x60, 0xE0, 0x00):
            bench.chip.write_register(0x01, gain)
            for _ in range(2):
                target = bench.clock.now_ns + 337 * MS
                while bench.clock.now_ns < target:
                    bench.clock.advance(min(step_ns, target - bench.clock.now_ns))
                    bench.chip.sync()
                out.append(bench.read(0x03, 6))
        return out

    coarse, fine = run(10_000 * MS), run(1 * MS)
    assert coarse == fine
    assert len(set(coarse)) == len(coarse)  # the field really moved between reads
