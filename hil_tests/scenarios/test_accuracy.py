"""The whole chain against truth: static attitudes and the paper's turntable (budget.py)."""

import math

import numpy as np
import pytest

from emulator.motion import PAPER_TURNTABLE
from hil.stats import wrap_deg

from .budget import AXES, static_budget, tracking_budget

# Held attitudes (pitch, roll, yaw degrees): level, and three that exercise every axis, a yaw
# across +-180 and a roll beyond 45 deg (where the accelerometer's z noise dominates the tilt).
ATTITUDES = [(0.0, 0.0, 0.0), (20.0, -30.0, 90.0), (-45.0, 10.0, -150.0), (10.0, 60.0, 180.0)]
SAMPLES = 300


def static_attitudes_toml(seed: int = 0) -> str:
    phases = "".join(
        f"[[phase]]\nname = 'hold-{i}'\nkind = 'static'\nsamples = {SAMPLES}\n"
        f"pitch_deg = {p}\nroll_deg = {r}\nyaw_deg = {y}\n"
        for i, (p, r, y) in enumerate(ATTITUDES))
    # the quick bench's calibration; one radio packet (the radio is not under test here)
    return (f"seed = {seed}\n[calibration]\nface_hold_s = 1.0\ngyro_still_s = 1.0\n"
            f"mag_tumble_s = 12.0\n[radio]\ndistance_m = 100.0\npackets = 1\n{phases}")


@pytest.fixture
def attitudes(scenario):
    return scenario(static_attitudes_toml())


def errors_deg(phase, yaw_offset_deg):
    """Estimate minus truth per axis; yaw about the truth plus the declination."""
    est, tru = phase.kept(phase.estimate), phase.kept(phase.truth)
    return {axis: wrap_deg(est[axis] - tru[axis] - (yaw_offset_deg if axis == "yaw" else 0.0))
            for axis in AXES}


@pytest.mark.parametrize("index", range(len(ATTITUDES)),
                         ids=[f"p{p:g}-r{r:g}-y{y:g}" for p, r, y in ATTITUDES])
def test_static_attitude_is_recovered_within_the_error_budget(attitudes, index):
    budget = static_budget(attitudes)
    errors = errors_deg(attitudes.result.phases[index], budget.yaw_offset_deg)
    for axis in AXES:
        e = errors[axis]
        assert abs(e.mean()) <= budget.mean_deg[axis], (axis, e.mean(), budget.mean_deg[axis])
        assert e.std() <= budget.std_deg[axis], (axis, e.std(), budget.std_deg[axis])
        assert np.abs(e).max() <= budget.max_deg(axis), (axis, np.abs(e).max())


def test_the_quick_benchs_static_run_is_recovered_within_the_error_budget(quick_bench):
    budget = static_budget(quick_bench)
    static = next(p for p in quick_bench.result.phases if p.spec.kind == "static")
    errors = errors_deg(static, budget.yaw_offset_deg)
    for axis in AXES:
        assert abs(errors[axis].mean()) <= budget.mean_deg[axis], axis
        assert np.abs(errors[axis]).max() <= budget.max_deg(axis), axis


def test_yaw_is_the_magnetic_heading(attitudes):
    """The firmware ignores the declination, as the paper does (NOTES section 5): its yaw is
    off the true heading by the declination, which is outside the yaw error budget here."""
    budget = static_budget(attitudes)
    level = attitudes.result.phases[0]
    true_heading_error = wrap_deg(level.kept(level.estimate)["yaw"]
                                  - level.kept(level.truth)["yaw"]).mean()
    magnetic_error = true_heading_error - budget.yaw_offset_deg
    assert abs(magnetic_error) <= budget.mean_deg["yaw"]
    assert abs(magnetic_error) < abs(true_heading_error)


@pytest.mark.parametrize("axis", AXES)
def test_turntable_tracking_error_and_lag_are_within_the_budget(quick_bench, axis):
    budget = tracking_budget(quick_bench)
    tracking = quick_bench.report["turntable"][f"turntable-{axis}"][axis]
    assert budget.lag_min_ms <= tracking["lag_ms"] <= budget.lag_max_ms, tracking
    assert tracking["rms_error_deg"] <= budget.rms_deg[axis], tracking
    assert tracking["max_error_deg"] <= budget.max_deg[axis], tracking


def test_all_axes_together_track_within_the_single_axis_budget(quick_bench):
    budget = tracking_budget(quick_bench)
    run = quick_bench.report["turntable"]["turntable-all"]
    for axis in AXES:
        assert budget.lag_min_ms <= run[axis]["lag_ms"] <= budget.lag_max_ms, axis
        assert run[axis]["rms_error_deg"] <= budget.rms_deg[axis], axis
        assert run[axis]["max_error_deg"] <= budget.max_deg[axis], axis


@pytest.mark.parametrize("axis", AXES)
def test_the_tracking_error_is_at_least_what_the_lag_explains(quick_bench, axis):
    """An output g A sin(w (t - tau)) of any gain g is off A sin(w tau) / sqrt(2) RMS at least
    (minimum over g of the error's RMS); noise and bias only add to it."""
    tracking = quick_bench.report["turntable"][f"turntable-{axis}"][axis]
    table = PAPER_TURNTABLE[axis]
    omega = 2 * math.pi * table.frequency_hz
    explained = table.amplitude_deg * math.sin(omega * tracking["lag_ms"] / 1e3) / math.sqrt(2)
    assert tracking["rms_error_deg"] >= explained
