"""Field in, codes out: the world's field, gain, noise, errors, overflow, gain latency,
self-test (§2.2, §2.4, §3.1, §3.2, §4, §7)."""

from __future__ import annotations

import json
import math
import statistics

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from emulator.chips.hmc5883l_map import (
    GAINS_LSB_PER_GAUSS,
    NOISE_MILLIGAUSS,
    SELF_TEST_FIELD_GAUSS,
)
from emulator.chips.hmc5883l_physics import (
    MAX_CUBIC_PER_GAUSS2,
    MAX_OFFSET_GAUSS,
    HMC5883LErrors,
    convert,
    self_test_limits,
)
from emulator.world import Airframe

from .test_hmc5883l_rig import Bench

EARTH_GAUSS, INCLINATION_DEG, DECLINATION_DEG = 0.46, 34.17, -(1 + 32 / 60)
H = EARTH_GAUSS * math.cos(math.radians(INCLINATION_DEG))  # horizontal component


def mean_field(bench: Bench, n: int = 16) -> tuple[float, float, float]:
    """Average of n single measurements at the configured gain, in gauss."""
    gain = GAINS_LSB_PER_GAUSS[bench.chip.regs.values[0x01] >> 5]
    samples = [bench.single() for _ in range(n)]
    return tuple(statistics.fmean(s[i] for s in samples) / gain for i in range(3))


# -- the bar: the world's default Earth field -------------------------------------------------
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_level_board_facing_north_reads_the_earth_field(seed):
    bench = Bench(seed=seed)
    x, y, z = mean_field(bench)
    total = math.sqrt(x * x + y * y + z * z)
    dip = math.degrees(math.atan2(-z, math.hypot(x, y)))
    assert total == pytest.approx(EARTH_GAUSS, rel=0.06)  # +-5 % gain tolerance (§3.1)
    assert dip == pytest.approx(INCLINATION_DEG, abs=2.0)
    assert z < 0  # the downward component reads negative Z face up (§1.5)
    # X (right) carries only the declination's share: H sin(D) = -0.010 G (§7.1 table)
    assert abs(x) < 0.02
    assert x == pytest.approx(H * math.sin(math.radians(DECLINATION_DEG)), abs=0.004)
    assert y == pytest.approx(H, rel=0.06)


@pytest.mark.parametrize(("yaw", "sign"), [(90, 1), (-90, -1)])
def test_turning_moves_the_horizontal_field_to_x(yaw, sign):
    # world.hold(yaw=90) is a left turn: the nose points west and the right side (+X) north,
    # so +X sees the horizontal field (§7.1: X = H cos(psi - D) with psi the azimuth of +X).
    bench = Bench(seed=3)
    north = mean_field(bench)
    bench.world.hold(yaw=yaw)
    x, y, z = mean_field(bench)
    assert sign * x == pytest.approx(H, rel=0.06)
    assert abs(y) < 0.02
    assert z == pytest.approx(north[2], abs=0.004)
    assert math.hypot(x, y) == pytest.approx(math.hypot(*north[:2]), rel=0.06)


def test_airframe_iron_shows_in_the_reading():
    # §7.2: m = S (R B_earth) + h; the world applies the airframe's soft and hard iron.
    bench = Bench(ideal=True)
    clean = mean_field(bench, 2)
    bench.world.airframe = Airframe(hard_iron_gauss=(0.12, -0.05, 0.30),
                                    soft_iron=((1.05, 0.02, 0.0), (0.02, 0.95, 0.0),
                                               (0.0, 0.0, 1.0)))
    bench.world.hold()  # drop the world's cached body field
    x, y, z = mean_field(bench, 2)
    lsb = 1 / 1090
    assert x == pytest.approx(1.05 * clean[0] + 0.02 * clean[1] + 0.12, abs=2 * lsb)
    assert y == pytest.approx(0.02 * clean[0] + 0.95 * clean[1] - 0.05, abs=2 * lsb)
    assert z == pytest.approx(clean[2] + 0.30, abs=2 * lsb)


# -- noise (§3.1 graphs) ------------------------------------------------------------------------
@pytest.mark.parametrize(("ma", "gn"), [(0, 0), (3, 0), (0, 1), (2, 2), (1, 3)])
def test_noise_matches_the_datasheet_table(ma, gn):
    bench = Bench(seed=11 + gn, world_input=False)
    bench.chip.set_constant_input((0.2, -0.1, 0.3))
    bench.chip.write_register(0x00, ma << 5 | 6 << 2)  # 75 Hz continuous
    bench.chip.write_register(0x01, gn << 5)
    bench.chip.write_register(0x02, 0x00)
    bench.wait_ms(100)
    period = 1e9 / 75
    samples = []
    for _ in range(400):
        bench.wait_ns(round(period))
        samples.append(bench.data())
    gain = GAINS_LSB_PER_GAUSS[gn]
    for axis in range(3):
        sigma_lsb = NOISE_MILLIGAUSS[ma][gn] * 1e-3 * gain
        sigma_lsb *= 1 + bench.chip.errors.sensitivity_error[axis]
        expected = math.sqrt(sigma_lsb**2 + 1 / 12)  # plus quantisation
        measured = statistics.stdev(s[axis] for s in samples)
        assert measured == pytest.approx(expected, rel=0.12), f"axis {axis}"


def test_more_averaging_means_less_noise():
    table = np.array(NOISE_MILLIGAUSS)
    assert np.all(np.diff(table, axis=0) < 0)  # rows: 1, 2, 4, 8 averages
    assert np.all(np.diff(table, axis=1) > 0)  # noise in mG grows toward low gains


# -- the part's errors (§3.1) -------------------------------------------------------------------
def test_drawn_errors_stay_inside_the_datasheet_tolerances():
    parts = [HMC5883LErrors.draw(np.random.default_rng(np.random.SeedSequence(s)))
             for s in range(400)]
    gains = np.array([p.sensitivity_error for p in parts])
    assert np.all(np.abs(gains) <= 0.05)
    assert gains.std() == pytest.approx(0.05 / 3, rel=0.15)  # a real spread, not all zero
    for p in parts:
        assert all(p.cross_axis[i][i] == 0.0 for i in range(3))
        assert all(abs(c) <= 0.002 for row in p.cross_axis for c in row)
        assert all(abs(c) <= MAX_CUBIC_PER_GAUSS2 for c in p.cubic_per_gauss2)
        assert all(abs(o) <= MAX_OFFSET_GAUSS for o in p.offset_gauss)
        assert p.noisy and p.tempco_per_c == -0.003


@pytest.mark.parametrize("seed", range(5))
def test_measured_gain_carries_the_parts_sensitivity_error(seed):
    bench = Bench(seed=seed, world_input=False)
    bench.chip.set_constant_input((1.0, -1.0, 0.8))
    x, y, z = mean_field(bench, 8)
    s = bench.chip.errors.sensitivity_error
    assert x == pytest.approx(1.0 * (1 + s[0]), abs=0.005)
    assert y == pytest.approx(-1.0 * (1 + s[1]), abs=0.005)
    assert z == pytest.approx(0.8 * (1 + s[2]), abs=0.005)
    assert all(abs(v / ref - 1) <= 0.056 for v, ref in ((x, 1.0), (y, -1.0), (z, 0.8)))


def test_linearity_error_is_0_1_percent_fs_at_2_gauss():
    worst = HMC5883LErrors(cubic_per_gauss2=(MAX_CUBIC_PER_GAUSS2,) * 3)
    gain_code = 4  # 440 LSB/G: 2 G fits
    ideal = convert((2.0, 1.0, -2.0), gain_code, 0, 0, HMC5883LErrors.ideal(), 25.0, (0, 0, 0))
    bent = convert((2.0, 1.0, -2.0), gain_code, 0, 0, worst, 25.0, (0, 0, 0))
    assert ideal == (880, 440, -880)
    assert bent == (round(2.002 * 440), round(1.00025 * 440), -round(2.002 * 440))


def test_sensitivity_follows_temperature():
    # §3.1: -0.3 %/degC, uncompensated; the self-test output scales the same way (§4).
    errors = HMC5883LErrors(tempco_per_c=-0.003)
    assert convert((0.5, 0, 0), 1, 0, 0, errors, 45.0, (0, 0, 0))[0] == round(0.5 * 1090 * 0.94)
    assert convert((0, 0, 0), 1, 0, 1, errors, 45.0, (0, 0, 0))[0] == round(1.16 * 1090 * 0.94)
    bench = Bench(errors=errors, world_input=False)
    bench.chip.set_constant_input((0.5, 0.0, 0.0))
    bench.chip.temperature_c = 5.0
    assert bench.single()[0] == round(0.5 * 1090 * 1.06)


# -- overflow (§2.4) ----------------------------------------------------------------------------
@pytest.mark.parametrize("gn", range(8))
def test_overflow_code_at_the_adc_limits(gn):
    gain = GAINS_LSB_PER_GAUSS[gn]
    bench = Bench(ideal=True, world_input=False)
    bench.chip.write_register(0x01, gn << 5)
    bench.single()  # the old gain's measurement (§2.2)
    cases = [(2047.4, 2047), (2047.6, -4096), (-2048.4, -2048), (-2048.6, -4096)]
    for counts, expected in cases:
        bench.chip.set_constant_input((counts / gain, 100 / gain, -100 / gain))
        assert bench.single() == (expected, 100, -100)
        bench.chip.set_constant_input((-300 / gain, 100 / gain, counts / gain))
        assert bench.single() == (-300, 100, expected)
    bench.chip.set_constant_input((5 / gain, 6 / gain, 7 / gain))
    assert bench.single() == (5, 6, 7)  # cleared by the next valid measurement


def test_overflow_is_served_as_0xF000():
    bench = Bench(ideal=True, world_input=False)
    bench.chip.set_constant_input((9.0, 0.0, -9.0))
    bench.single()
    assert bench.read(0x03, 6) == bytes([0xF0, 0x00, 0xF0, 0x00, 0x00, 0x00])


def test_negative_values_are_twos_complement():
    # §6 item 11: -1 count reads 0xFF 0xFF.
    bench = Bench(ideal=True, world_input=False)
    bench.chip.set_constant_input((-1 / 1090, -2048 / 1090, 2047 / 1090))
    bench.single()
    assert bench.read(0x03, 6) == bytes([0xFF, 0xFF, 0x07, 0xFF, 0xF8, 0x00])


# -- gain-change latency (§2.2) -----------------------------------------------------------------
def test_first_continuous_result_after_a_gain_change_uses_the_old_gain():
    bench = Bench(ideal=True, world_input=False)
    bench.chip.set_constant_input((0.5, 0.2, -0.5))
    bench.chip.write_register(0x00, 0x18)
    bench.chip.write_register(0x02, 0x00)
    period = round(1e9 / 75)
    bench.wait_ns(3 * period)
    assert bench.data() == (545, 218, -545)
    bench.chip.write_register(0x01, 0x60)  # 660 LSB/G
    assert bench.chip.gain_lsb_per_gauss == 1090  # the next measurement's gain
    bench.wait_ns(period)
    assert bench.data() == (545, 218, -545)  # still 1090 LSB/G
    bench.wait_ns(period)
    assert bench.data() == (330, 132, -330)


def test_single_measurements_after_gain_changes():
    bench = Bench(ideal=True, world_input=False)
    bench.chip.set_constant_input((0.5, 0.0, 0.0))
    bench.chip.write_register(0x01, 0xE0)  # 230
    bench.chip.write_register(0x01, 0x00)  # 1370: two writes before any measurement
    assert bench.single()[0] == 545  # the gain in force before both writes
    assert bench.single()[0] == 685
    bench.chip.write_register(0x01, 0x40)
    bench.wait_ms(1000)  # idle: no measurement, so the pipeline does not move
    assert bench.chip.gain_lsb_per_gauss == 1370
    assert bench.single()[0] == 685
    assert bench.single()[0] == 410


# -- self-test (§4) -----------------------------------------------------------------------------
def self_test_outputs(bench: Bench, gn: int, ms: int) -> tuple[int, int, int]:
    bench.chip.write_register(0x00, 0x70 | ms)  # 8 averages, 15 Hz, bias
    bench.chip.write_register(0x01, gn << 5)
    bench.single()  # discarded: old gain
    return bench.single()


def test_self_test_limits_table():
    assert [self_test_limits(gn) for gn in range(8)] == [
        (854, 2020), (679, 1607), (511, 1209), (411, 973), (274, 649), (243, 575), (206, 487),
        (143, 339)]


@pytest.mark.parametrize("gn", range(8))
def test_ideal_self_test_gives_the_nominal_strap_field(gn):
    gain = GAINS_LSB_PER_GAUSS[gn]
    bench = Bench(ideal=True, world_input=False)
    nominal = tuple(round(f * gain) for f in SELF_TEST_FIELD_GAUSS)
    assert self_test_outputs(bench, gn, 1) == nominal  # §4 table's nominal columns
    assert self_test_outputs(bench, gn, 2) == tuple(-n for n in nominal)


@pytest.mark.parametrize("gn", range(8))
@pytest.mark.parametrize("seed", range(6))
def test_self_test_passes_inside_the_limits_at_every_gain(gn, seed):
    low, high = self_test_limits(gn)
    bench = Bench(seed=seed, world_input=False)
    positive = self_test_outputs(bench, gn, 1)
    assert all(low <= v <= high for v in positive), positive
    negative = self_test_outputs(bench, gn, 2)
    assert all(-high <= v <= -low for v in negative), negative
    # the output is the strap field through this part's own gain error (§3.2: M2 - M1)
    gain = GAINS_LSB_PER_GAUSS[gn]
    s = bench.chip.errors.sensitivity_error
    for axis in range(3):
        expected = SELF_TEST_FIELD_GAUSS[axis] * gain * (1 + s[axis])
        assert positive[axis] == pytest.approx(expected, abs=6)


def test_self_test_ignores_the_external_field_unless_it_overflows():
    # §4 [model] and §6 item 17: the Earth field plus 1.16 G overflows Y at 1370 LSB/G.
    bench = Bench(ideal=True)
    assert self_test_outputs(bench, 5, 1) == (452, 452, 421)
    x, y, z = self_test_outputs(bench, 0, 1)
    assert (x, z) == (1589, 1480)
    assert y == -4096  # (0.38 + 1.16) G * 1370 > 2047
    assert self_test_outputs(bench, 0, 2)[1] == -1589  # (0.38 - 1.16) G fits


# -- determinism and description ------------------------------------------------------------------
def stream(seed: int) -> list[tuple[int, int, int]]:
    bench = Bench(seed=seed)
    bench.world.spin(z=20.0)
    return [bench.single() for _ in range(30)]


def test_same_seed_same_bits_different_seed_different_bits():
    assert stream(5) == stream(5)
    assert stream(5) != stream(6)


def test_describe_is_json_and_shows_the_drawn_part():
    bench = Bench(seed=9)
    text = json.dumps(bench.chip.describe())
    described = json.loads(text)
    assert described["part"] == "HMC5883L"
    assert described["errors"]["sensitivity_error"] == list(bench.chip.errors.sensitivity_error)
    assert Bench(seed=9).chip.errors == bench.chip.errors
    assert Bench(seed=10).chip.errors != bench.chip.errors
    assert Bench(ideal=True).chip.describe()["errors"]["noisy"] is False


# -- property: the ADC's output set and the ideal transfer ----------------------------------------
fields = st.tuples(*[st.floats(-10.0, 10.0, allow_nan=False)] * 3)


@given(field=fields, gn=st.integers(0, 7), ma=st.integers(0, 3), ms=st.integers(0, 3))
def test_ideal_conversion_is_rounding_and_saturation_only(field, gn, ma, ms):
    out = convert(field, gn, ma, 0, HMC5883LErrors.ideal(), 25.0, (0.0, 0.0, 0.0))
    gain = GAINS_LSB_PER_GAUSS[gn]
    for b, code in zip(field, out, strict=True):
        q = math.floor(b * gain + 0.5)
        assert code == (q if -2048 <= q <= 2047 else -4096)
    biased = convert(field, gn, ma, ms, HMC5883LErrors.ideal(), 25.0, (0.0, 0.0, 0.0))
    assert all(c == -4096 or -2048 <= c <= 2047 for c in biased)


@given(field=fields, gn=st.integers(0, 7), seed=st.integers(0, 2**32 - 1),
       normals=st.tuples(*[st.floats(-5, 5)] * 3))
def test_real_parts_stay_within_tolerance_of_ideal(field, gn, seed, normals):
    errors = HMC5883LErrors.draw(np.random.default_rng(seed))
    gain = GAINS_LSB_PER_GAUSS[gn]
    out = convert(field, gn, 0, 0, errors, 25.0, normals)
    sigma = NOISE_MILLIGAUSS[0][gn] * 1e-3 * gain * 1.05
    for i, code in enumerate(out):
        assert code == -4096 or -2048 <= code <= 2047
        if code == -4096:
            continue
        b = field[i]
        others = sum(abs(field[j]) for j in range(3) if j != i)
        bound = (0.05 * abs(b) + 0.0011 * abs(b) ** 3 / 4 + 0.002 * others * 1.05
                 + MAX_OFFSET_GAUSS) * gain + 5 * sigma + 1
        assert abs(code - b * gain) <= bound * 1.06
