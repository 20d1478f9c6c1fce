"""ADXL345 physics: drawn errors inside the datasheet tolerances, noise per rate and power mode
(adxl345.md 4.3-4.5), determinism."""

from __future__ import annotations

import json
import math
import struct

import numpy as np
import pytest

from emulator.chips.adxl345 import ADXL345
from emulator.clock import VirtualClock
from emulator.errors import ConfigError

from .test_adxl345_support import G

TURN_ON = 1_100_000


def part(seed: int, **options) -> ADXL345:
    return ADXL345(VirtualClock(), rng=np.random.default_rng(seed), **options)


def collect(chip: ADXL345, code: int, n: int, data_format: int = 0x0B,
            g=(0.0, 0.0, 1.0)) -> np.ndarray:
    """``n`` consecutive samples (stream FIFO, drained every 32) as an (n, 3) array."""
    clock = chip.clock
    chip.set_constant_input(tuple(v * G for v in g))
    chip.write_register(0x31, data_format)
    chip.write_register(0x2C, code)
    chip.write_register(0x38, 0x80)
    chip.write_register(0x2D, 0x08)
    period = round(1e9 * 2 ** (15 - (code & 0x0F)) / 3200)
    clock.advance(TURN_ON)
    rows = []
    while len(rows) < n:
        clock.advance(32 * period)
        for _ in range(32):
            rows.append(struct.unpack("<hhh", chip.read_block(0x32, 6, True)[0]))
    return np.array(rows[:n], dtype=float)


def test_drawn_parameters_stay_inside_the_datasheet_limits():
    parts = [part(seed).errors for seed in range(300)]
    sens = np.array([e.sensitivity_lsb_per_g for e in parts])
    offset = np.array([e.zero_g_offset_g for e in parts])
    cross = np.array([e.cross_axis for e in parts])
    self_test = np.array([e.self_test_g for e in parts])
    assert ((sens >= 230) & (sens <= 282)).all()  # DS Table 1 min/max
    assert (abs(offset[:, :2]) <= 0.150).all() and (abs(offset[:, 2]) <= 0.250).all()
    assert (np.diagonal(cross, axis1=1, axis2=2) == 0).all() and (abs(cross) <= 0.03).all()
    windows = ((0.20, 2.10), (-2.10, -0.20), (0.30, 3.40))
    for axis, (lo, hi) in enumerate(windows):
        assert ((lo <= self_test[:, axis]) & (self_test[:, axis] <= hi)).all()
    # The typical figures are one standard deviation: +-1 % sensitivity, 35 / 40 mg offset.
    assert np.std(sens / 256 - 1) == pytest.approx(0.010, rel=0.15)
    assert np.std(offset[:, :2]) == pytest.approx(0.035, rel=0.15)
    assert np.std(offset[:, 2]) == pytest.approx(0.040, rel=0.15)


def test_supply_voltage_moves_offset_and_sensitivity_as_the_datasheet_says():
    at_33 = [part(seed, supply_v=3.3).errors for seed in range(300)]
    at_25 = [part(seed).errors for seed in range(300)]
    d_off = np.mean([np.subtract(a.zero_g_offset_g, b.zero_g_offset_g)
                     for a, b in zip(at_33, at_25, strict=True)], axis=0)
    d_sens = np.mean([np.subtract(a.sensitivity_lsb_per_g, b.sensitivity_lsb_per_g)
                      for a, b in zip(at_33, at_25, strict=True)], axis=0)
    assert d_off == pytest.approx((0.025, 0.025, -0.020), abs=1e-9)  # 4.4
    assert d_sens == pytest.approx((9.0, 9.0, 0.0), abs=1e-9)  # 256 -> 265 LSB/g on X, Y
    assert at_33[0].self_test_g[2] / at_25[0].self_test_g[2] == pytest.approx(1.47)  # 4.5


def test_same_seed_same_bits_other_seed_other_part():
    a = collect(part(11), 0x0A, 64)
    b = collect(part(11), 0x0A, 64)
    c = collect(part(12), 0x0A, 64)
    assert (a == b).all()
    assert not (a == c).all()
    assert part(11).errors == part(11).errors != part(12).errors


@pytest.mark.parametrize("code, low_power, sigma_xy, sigma_z", [
    (0x0A, False, 0.75, 1.1),  # 100 Hz (4.3)
    (0x08, False, 0.75, 1.1),  # below 100 Hz: the same LSB figures
    (0x0C, False, 0.75 * 2, 1.1 * 2),  # 400 Hz: x sqrt(ODR / 100)
    (0x0F, False, 0.75 * math.sqrt(32), 1.1 * math.sqrt(32)),
    (0x0A, True, 1.8, 2.6),  # LOW_POWER
    (0x0E, True, 0.75 * 4, 1.1 * 4),  # LOW_POWER has no effect at 1600 Hz (4.1)
])
def test_noise_matches_the_datasheet_for_rate_and_power_mode(code, low_power, sigma_xy, sigma_z):
    chip = part(5)
    bw = code | (0x10 if low_power else 0)
    samples = collect(chip, bw, 4096, data_format=0x0B)
    std = samples.std(axis=0)
    quantisation = 1 / 12  # variance of rounding to whole LSBs
    lsb_rule = 1 / 3 if code >= 0x0E else 0  # 1600/3200 Hz: the LSB is dropped
    expect = [math.sqrt(s * s + quantisation + lsb_rule) for s in (sigma_xy, sigma_xy, sigma_z)]
    assert std == pytest.approx(expect, rel=0.08)
    assert chip.noise_lsb_rms == pytest.approx((sigma_xy, sigma_xy, sigma_z))


def test_mean_output_is_the_drawn_part():
    chip = part(21)
    e = chip.errors
    mean = collect(chip, 0x0A, 4096).mean(axis=0)
    expect = [e.sensitivity_lsb_per_g[i] * (e.zero_g_offset_g[i] + e.cross_axis[i][2]) for i in
              range(2)]
    expect.append(e.sensitivity_lsb_per_g[2] * (1 + e.zero_g_offset_g[2]))
    assert mean == pytest.approx(expect, abs=0.1)


def test_temperature_moves_the_offset_by_its_drawn_tempco():
    cold, hot = part(8), part(8)
    hot.temperature_c = 65.0
    e = cold.errors
    d = collect(hot, 0x0A, 2048, g=(0, 0, 0)).mean(axis=0) - collect(cold, 0x0A, 2048,
                                                                      g=(0, 0, 0)).mean(axis=0)
    expect = [e.sensitivity_lsb_per_g[i] * e.offset_tempco_g_per_c[i] * 40 for i in range(3)]
    assert d == pytest.approx(expect, abs=0.12)


def test_ideal_part_is_exact():
    chip = part(3, ideal=True)
    samples = collect(chip, 0x0A, 64, g=(0.5, -0.25, 1.0))
    assert (samples == [128, -64, 256]).all()
    assert chip.noise_lsb_rms == (0.0, 0.0, 0.0)


def test_describe_says_what_this_part_is():
    chip = part(9, alt_address=True, supply_v=3.0)
    info = json.loads(json.dumps(chip.describe()))
    assert info["i2c_address"] == 0x1D
    assert info["options"]["supply_v"] == 3.0
    assert info["errors"]["sensitivity_lsb_per_g"] == list(chip.errors.sensitivity_lsb_per_g)
    assert info["config"]["odr_hz"] == 100.0 and info["config"]["range_g"] == 2


def test_temperature_outside_the_operating_range_is_a_config_error():
    chip = part(1)
    with pytest.raises(ConfigError) as info:
        chip.temperature_c = 120.0
    assert info.value.argument == "temperature_c"
    with pytest.raises(ConfigError):
        chip.errors = "typical"
