"""Soft-IIC phase durations from the code styles, and the hardware presets."""

import pytest

from emulator import soft_i2c
from emulator.clock import VirtualClock
from emulator.errors import ConfigError
from emulator.i2c import I2CTiming
from emulator.mcu import MCU
from hil import costs


def _mcu(optimisation="O2"):
    return MCU(VirtualClock(), optimisation=optimisation)


def test_phases_are_the_sums_of_their_steps():
    mcu = _mcu()
    model = soft_i2c.alientek(mcu)
    w, r, m = mcu.gpio_write_ps, mcu.gpio_read_ps, mcu.gpio_mode_ps

    def d(us):
        return mcu.delay_call_ps(us)

    # myiic.c: SDA_OUT, SDA=1, [idle check], SCL=1, delay 4, SDA=0, delay 4, SCL=0
    assert model.phases_ps["start"] == m + w + r + w + 2 * d(4) + w + w
    # one data bit: three 2 us delays and three GPIO writes
    assert model.write_bit_ps == 3 * d(2) + 3 * w
    # one read bit: SCL=0, delay 2, SCL=1, read SDA, delay 1
    assert model.read_bit_ps == d(2) + d(1) + 2 * w + r
    t = model.timing
    assert t.write_byte_ps == model.phases_ps["send_byte"] + model.phases_ps["wait_ack"]
    assert t.read_byte_ps == model.phases_ps["read_byte"] + model.phases_ps["ack"]
    assert t.restart_ps == t.start_ps


def test_alientek_delay_us_2_runs_at_the_rates_the_notes_estimate():
    """timing-notes 1.2: about 134 kHz writing and 250 kHz reading ([E], with ~0.45 us per call)."""
    write_hz, read_hz = soft_i2c.alientek(_mcu()).effective_scl_hz
    assert write_hz == pytest.approx(134e3, rel=0.03)
    assert read_hz == pytest.approx(250e3, rel=0.03)


def test_writing_a_bit_costs_more_than_reading_one_in_both_styles():
    mcu = _mcu()
    gy80 = soft_i2c.gy80(mcu, 1_000_000)
    for model in (soft_i2c.alientek(mcu), gy80):
        assert model.write_bit_ps > model.read_bit_ps
    # GY-80: three delays per written bit, two per read bit (timing-notes 1.2)
    assert gy80.write_bit_ps - 3 * 1_000_000 == 3 * mcu.gpio_write_ps
    assert gy80.read_bit_ps - 2 * 1_000_000 == 2 * mcu.gpio_write_ps + mcu.gpio_read_ps


def test_a_longer_delay_slows_every_phase():
    mcu = _mcu()
    fast, slow = (soft_i2c.alientek(mcu, soft_i2c.AlientekDelays.bit_delay(us)) for us in (1, 5))
    assert slow.timing.write_byte_ps > fast.timing.write_byte_ps
    assert slow.timing.read_byte_ps > fast.timing.read_byte_ps
    assert slow.timing.start_ps == fast.timing.start_ps  # START keeps its 4 us delays


def test_the_gy80_delay_loop_scales_with_its_iterations_and_optimisation():
    mcu = _mcu()
    d6, d30 = (costs.delay_loop_ps(mcu, i, "O0") for i in (6, 30))
    per_iteration = (d30 - d6) / 24
    # an -O0 countdown iteration: load, subtract, store, load, compare, taken branch
    assert 10 <= per_iteration * 72e6 / 1e12 <= 16
    assert costs.delay_loop_ps(mcu, 6, "O2") < d6


def test_stretch_aware_code_reads_scl_back_after_each_release():
    mcu = _mcu()
    plain, aware = soft_i2c.alientek(mcu), soft_i2c.alientek(mcu, stretch_aware=True)
    # send_byte releases SCL eight times, wait_ack once
    assert aware.timing.write_byte_ps - plain.timing.write_byte_ps == 9 * mcu.gpio_read_ps


def test_transaction_shapes_count_bytes_as_the_bus_does():
    t = I2CTiming.hardware(400_000)
    burst = soft_i2c.transaction_ps(t, "register_read")
    # S addr+W reg Sr addr+R 6 data P: 9 * 9 clocks + S + Sr + P, 2.5 us each
    assert burst == (81 + 3) * 2_500_000
    single = soft_i2c.transaction_ps(t, "register_read", data_bytes=1)
    assert single == (36 + 3) * 2_500_000
    trigger = soft_i2c.transaction_ps(t, "register_write", data_bytes=1)
    assert trigger == (27 + 2) * 2_500_000
    with pytest.raises(ConfigError, match="kind"):
        soft_i2c.transaction_ps(t, "burst")


def test_polled_hardware_iic_adds_the_software_reactions_to_start_and_stop():
    mcu = _mcu()
    for hz in (100_000, 400_000):
        bare, polled = I2CTiming.hardware(hz), soft_i2c.hardware_polled(hz, mcu)
        event = mcu.cycles_to_ps(80)
        assert polled.start_ps == bare.start_ps + 2 * event  # SB and ADDR
        assert polled.stop_ps == bare.stop_ps + event
        assert polled.write_byte_ps == bare.write_byte_ps  # data is double-buffered
    fast, slow = (soft_i2c.transaction_ps(soft_i2c.hardware_polled(hz, mcu), "register_read")
                  for hz in (400_000, 100_000))
    assert slow > 3.5 * fast


@pytest.mark.parametrize(("call", "argument"), [
    (lambda: soft_i2c.AlientekDelays(start=0), "delays.start"),
    (lambda: soft_i2c.AlientekDelays.bit_delay(2.5), "us"),
    (lambda: soft_i2c.gy80(_mcu(), -1), "delay_ps"),
    (lambda: soft_i2c.hardware_polled(100_000, _mcu(), event_cycles=-5), "event_cycles"),
    (lambda: soft_i2c.hardware_polled(5_000_000, _mcu()), "hz"),
])
def test_bad_parameters_name_the_argument(call, argument):
    with pytest.raises(ConfigError, match=argument):
        call()
