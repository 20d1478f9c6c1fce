"""L3G4200D physics and error model (l3g4200d.md sections 3.9, 5.4, 5.5) and the channel check."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from drivers.l3g4200d import L3G4200DDriver
from emulator.chips.l3g4200d import L3G4200D
from emulator.chips.l3g4200d_regs import SELF_TEST_CHANGE_DPS, ZERO_RATE_LEVEL_DPS
from emulator.clock import VirtualClock
from emulator.world import Mount, World

from .channel_check import check_channels
from .test_l3g4200d_rig import make_rig

SCALES = {0: (250, 8.75e-3), 1: (500, 17.5e-3), 2: (2000, 70e-3)}
SENSITIVITY_TOLERANCE = 0.02  # the error model's band (docs: sensitivity error)


def world_rig(seed: int, fs: int, **options):
    """A gyro on a board that spins at 90 deg/s about body Z (World.spin)."""
    rig = make_rig(seed, turn_on_ms=0.0, **options)
    world = World(rig.clock)
    world.spin(z=90.0)
    rig.chip.connect_input(world.source("angular_rate"))
    rig.write(0x23, fs << 4)
    rig.write(0x24, 0x02)
    rig.power_on(0x6F, settle_samples=50)  # 200 Hz, LPF2 50 Hz
    return rig


def mean_dps(rig, sensitivity: float, n: int = 200) -> np.ndarray:
    return rig.collect(n).mean(axis=0) * sensitivity


# -- the bar: 90 deg/s about body Z ----------------------------------------------------------------
@pytest.mark.parametrize("fs", [0, 1, 2])
@pytest.mark.parametrize("seed", [1, 2, 3, 4])
def test_90_dps_about_z_within_datasheet_tolerance(fs: int, seed: int) -> None:
    """Section 5.4: the reading is 90 dps within zero-rate level, sensitivity band and noise."""
    full_scale, sensitivity = SCALES[fs]
    rig = world_rig(seed, fs)
    x, y, z = mean_dps(rig, sensitivity)
    zero_rate = ZERO_RATE_LEVEL_DPS[full_scale]
    margin = 0.1 + sensitivity  # noise of a 200-sample mean and one LSB
    assert abs(z - 90.0) <= zero_rate + SENSITIVITY_TOLERANCE * 90.0 + margin
    assert abs(x) <= zero_rate + margin
    assert abs(y) <= zero_rate + margin
    # and the deviation is the one this instance's errors predict
    errors = rig.chip.errors
    expected = 90.0 * errors.gain(25.0)[2] + errors.zero_rate_dps(full_scale, 25.0)[2]
    assert z == pytest.approx(expected, abs=margin)


@pytest.mark.parametrize("fs", [0, 1, 2])
def test_90_dps_after_static_bias_calibration(fs: int) -> None:
    """Paper eq. 4: w_true = w_meas - w_bias leaves only the sensitivity error and noise."""
    sensitivity = SCALES[fs][1]
    rig = make_rig(7, turn_on_ms=0.0)
    world = World(rig.clock)
    rig.chip.connect_input(world.source("angular_rate"))
    rig.write(0x23, fs << 4)
    rig.power_on(0x6F)
    bias = mean_dps(rig, sensitivity)
    world.spin(z=90.0)
    rig.wait_samples(20)
    x, y, z = mean_dps(rig, sensitivity) - bias
    margin = 0.1 + 2 * sensitivity
    assert abs(z - 90.0) <= SENSITIVITY_TOLERANCE * 90.0 + margin
    assert abs(x) <= margin and abs(y) <= margin


@pytest.mark.parametrize("fs", [0, 1, 2])
def test_ideal_chip_reads_90_dps_to_one_lsb(fs: int) -> None:
    sensitivity = SCALES[fs][1]
    rig = world_rig(1, fs, ideal=True)
    raw = rig.raw()
    assert raw[:2] == (0, 0)
    assert abs(raw[2] * sensitivity - 90.0) <= sensitivity / 2


def test_mounted_chip_sees_the_rate_in_its_own_axes() -> None:
    """A chip turned 90 deg on the board: body Z stays chip Z, body X becomes chip -Y."""
    rig = make_rig(ideal=True, turn_on_ms=0.0)
    world = World(rig.clock)
    world.spin(x=50.0, z=20.0)
    rig.chip.connect_input(world.source("angular_rate", Mount.axes("y", "-x", "z")))
    rig.power_on()
    x, y, z = rig.dps()
    assert (x, y, z) == pytest.approx((0.0, -50.0, 20.0), abs=8.75e-3)


# -- error model -----------------------------------------------------------------------------------
def test_error_model_is_drawn_within_the_datasheet_ranges() -> None:
    for seed in range(40):
        e = L3G4200D(VirtualClock(), rng=np.random.default_rng(seed)).errors
        assert all(-1.0 <= f <= 1.0 for f in e.zero_rate_fraction + e.zero_rate_tempco_fraction)
        assert all(abs(s) <= 0.02 for s in e.sensitivity_error)
        assert all(abs(c) * 65.0 <= 0.02 + 1e-12 for c in e.sensitivity_tempco_per_c)
        assert all(0.9 <= s <= 1.1 for s in e.self_test_scale)
        assert e.noise_density_dps_rthz == 0.03


def test_same_seed_same_bits_other_seed_other_chip() -> None:
    def run(seed: int) -> bytes:
        rig = make_rig(seed, turn_on_ms=0.0)
        rig.chip.set_constant_input((0.3, -0.2, 0.1))
        rig.power_on()
        return rig.collect(300).tobytes()

    assert run(5) == run(5)
    assert run(5) != run(6)


def test_describe_is_json_and_names_the_instance() -> None:
    rig = make_rig(3, sensitivity_tolerance=0.01)
    rig.write(0x23, 0x10)
    info = json.loads(json.dumps(rig.chip.describe()))
    assert info["part"] == "L3G4200D"
    assert info["i2c_address"] == 0x69
    assert info["options"]["sensitivity_tolerance"] == 0.01
    assert info["errors"]["zero_rate_fraction"] == list(rig.chip.errors.zero_rate_fraction)
    assert info["config"]["full_scale_dps"] == 500
    assert info["config"]["mode"] == "power-down"


@pytest.mark.parametrize("fs", [0, 2])
def test_temperature_moves_zero_rate_and_gain_as_drawn(fs: int) -> None:
    """Section 5.4: zero-rate change +-0.03/0.04 dps/degC, sensitivity +-2 % over the range."""
    full_scale, sensitivity = SCALES[fs]
    rig = make_rig(11, turn_on_ms=0.0)
    rig.chip.set_constant_input((0.0, 0.0, math.radians(100.0)))
    rig.write(0x23, fs << 4)
    rig.power_on(0x6F)
    cold = mean_dps(rig, sensitivity, 2000)
    rig.chip.temperature_c = 65.0
    rig.wait_samples(20)
    hot = mean_dps(rig, sensitivity, 2000)
    errors = rig.chip.errors
    for axis, rate in ((0, 0.0), (2, 100.0)):
        predicted = (rate * errors.gain(65.0)[axis] + errors.zero_rate_dps(full_scale, 65.0)[axis]
                     - rate * errors.gain(25.0)[axis]
                     - errors.zero_rate_dps(full_scale, 25.0)[axis])
        assert hot[axis] - cold[axis] == pytest.approx(predicted, abs=0.02 + sensitivity / 4)
    tempco = {250: 0.03, 2000: 0.04}[full_scale]
    assert abs(hot[0] - cold[0]) <= tempco * 40 + 0.02 + sensitivity


# -- self-test ------------------------------------------------------------------------------------
@pytest.mark.parametrize("fs", [0, 1, 2])
def test_self_test_changes_the_output_by_the_typical_amount(fs: int) -> None:
    """Section 5.5: ST = 01 adds, ST = 11 subtracts about 130 / 200 / 530 dps."""
    full_scale, sensitivity = SCALES[fs]
    rig = make_rig(2, turn_on_ms=0.0)
    rig.write(0x23, fs << 4)
    rig.power_on(0x6F)
    base = mean_dps(rig, sensitivity, 50)
    typ = SELF_TEST_CHANGE_DPS[full_scale]
    for st_bits, sign in ((0b01, 1.0), (0b11, -1.0)):
        rig.write(0x23, fs << 4 | st_bits << 1)
        rig.wait_samples(30)
        change = (mean_dps(rig, sensitivity, 50) - base) * sign
        assert np.all(change >= 0.9 * typ - 0.2) and np.all(change <= 1.1 * typ + 0.2)
        expected = rig.chip.errors.self_test_dps(full_scale)
        assert change == pytest.approx(expected, abs=0.2)


def test_self_test_10_is_not_allowed() -> None:
    rig = make_rig(2, ideal=True, turn_on_ms=0.0)
    rig.power_on()
    rig.write(0x23, 0b10 << 1)
    rig.wait_samples(30)
    assert rig.raw() == (0, 0, 0)
    assert any("ST=10 is not allowed" in m for m in rig.misuse.messages())


# -- encoding -------------------------------------------------------------------------------------
@given(rates=st.tuples(*[st.floats(-3000.0, 3000.0)] * 3), fs=st.sampled_from([0, 1, 2, 3]))
def test_encoding_is_rounded_and_saturated(rates, fs) -> None:
    """Invariant: raw = clamp_int16(round(rate / sensitivity)) for an ideal, settled chip."""
    sensitivity = SCALES[min(fs, 2)][1]
    rig = make_rig(ideal=True, turn_on_ms=0.0)
    rig.chip.set_constant_input(tuple(math.radians(r) for r in rates))
    rig.write(0x23, fs << 4)
    rig.power_on(settle_samples=60)
    for raw, r in zip(rig.raw(), rates, strict=True):
        exact = min(32767.0, max(-32768.0, r / sensitivity))
        assert abs(raw - exact) <= 0.5 + 1e-6


def test_quantisation_to_one_lsb() -> None:
    rig = make_rig(ideal=True, turn_on_ms=0.0)
    rig.chip.set_constant_input(tuple(math.radians(v) for v in (0.004, 0.005, -0.005)))
    rig.power_on()
    assert rig.raw() == (0, 1, -1)


# -- the generic channel check --------------------------------------------------------------------
@pytest.mark.parametrize("fs", [250, 500, 2000])
def test_generic_channel_check_through_the_driver(fs: int) -> None:
    rig = make_rig(ideal=True, turn_on_ms=0.0)
    driver = L3G4200DDriver(rig.bus, rig.address)
    driver.configure(odr_hz=800, full_scale_dps=fs, bandwidth_hz=110.0)
    spec = rig.chip.channels()[0]
    assert spec.resolution == pytest.approx(SCALES[{250: 0, 500: 1, 2000: 2}[fs]][1] * math.pi
                                            / 180)
    assert spec.unit == "rad/s" and spec.quantity == "angular_rate"
    checked = check_channels(rig.chip, driver.read_si, lambda: rig.wait_samples(60))
    assert checked == 27
