"""Compute costs come from the code that runs: counted once per code version, never per frame."""

import inspect
import textwrap

import pytest

import fusion.paper_filter as paper_filter_module
from emulator.clock import VirtualClock
from emulator.mcu import MCU
from emulator.opcount import CountingOps
from fusion import PaperFilter
from hil import costs

from .helpers import mean_filter


def test_attitude_counts_follow_the_paper_filter_code():
    counts = costs.attitude_counts(PaperFilter, inv_sqrt="exact")
    # normalisations: the new accelerometer and field samples, the gradient of each RK2 stage
    # (eq. 12 with eq. 23 at both stages) and the final quaternion: five 1/sqrt
    assert counts["sqrt"] == 5
    # Euler extraction: pitch = asin(T32), roll and yaw by atan2 (eq. 10)
    assert counts["atan2"] == 2 and counts["asin"] == 1
    # calls of the firmware's functions: update, step, correction twice, euler
    assert counts["call"] == 5
    fast = costs.attitude_counts(PaperFilter, inv_sqrt="fast")
    assert "sqrt" not in fast and fast["call"] == counts["call"] + 5  # five invSqrt() calls
    assert fast["mul"] == counts["mul"] + 5 * 4  # each fast invSqrt: four multiplies


def test_counts_match_a_direct_count_of_one_update():
    ops = CountingOps("exact")
    filt = PaperFilter(0.8, ops=ops)
    filt.update(costs.SAMPLE_GYRO, costs.SAMPLE_ACCEL, costs.SAMPLE_MAG)
    _, direct = ops.count(filt.update, costs.SAMPLE_GYRO, costs.SAMPLE_ACCEL, costs.SAMPLE_MAG)
    counted = costs.attitude_counts(PaperFilter, inv_sqrt="exact")
    assert {op: n for op, n in counted.items() if op != "call"} == direct


def _modified_paper_filter(old: str, new: str) -> type:
    """A copy of PaperFilter whose source has ``old`` replaced by ``new``."""
    source = textwrap.dedent(inspect.getsource(PaperFilter))
    assert old in source
    namespace = dict(vars(paper_filter_module))
    exec(compile(source.replace(old, new), paper_filter_module.__file__, "exec"), namespace)
    return namespace["PaperFilter"]


def test_a_change_to_the_fusion_code_changes_its_modelled_cost():
    base = costs.attitude_counts(PaperFilter, inv_sqrt="exact")
    # one more addition per sample after the accelerometer normalisation
    heavier = _modified_paper_filter("            az *= r\n",
                                     "            az *= r\n            az = az + zero\n")
    counts = costs.attitude_counts(heavier, inv_sqrt="exact")
    assert counts["add"] == base["add"] + 1
    assert {op: n for op, n in counts.items() if op != "add"} == \
        {op: n for op, n in base.items() if op != "add"}
    mcu = MCU(VirtualClock())
    assert mcu.cycles(counts) - mcu.cycles(base) == pytest.approx(mcu.table.per_op["add"])


def test_the_two_gradient_corrections_are_most_of_the_step():
    """Eq. 12 with eq. 23 at both RK2 stages: two corrections (PaperFilter.correction)."""
    ops = CountingOps("exact")
    filt = PaperFilter(0.8, ops=ops)
    filt.update(costs.SAMPLE_GYRO, costs.SAMPLE_ACCEL, costs.SAMPLE_MAG)
    _, update = ops.count(filt.update, costs.SAMPLE_GYRO, costs.SAMPLE_ACCEL, costs.SAMPLE_MAG)
    _, euler = ops.count(filt.euler, filt.quaternion)
    q = [ops.number(v) for v in (0.99, 0.05, -0.08, 0.1)]
    ref = [ops.number(v) for v in (-0.08, 0.05, -0.99, 0.1, 0.8, -0.55)]
    _, correction = ops.count(filt.correction, *q, *ref)
    mcu = MCU(VirtualClock(), arithmetic="gcc-double", optimisation="O0")
    step = mcu.cycles(update) - mcu.cycles(euler)
    assert 0.5 * step < 2 * mcu.cycles(correction) < step


def test_counts_are_cached_per_code_version():
    costs.attitude_counts(PaperFilter, inv_sqrt="exact")
    size = costs.cache_size()
    first = costs.attitude_counts(PaperFilter, inv_sqrt="exact")
    assert costs.attitude_counts(PaperFilter, inv_sqrt="exact") is first
    assert costs.cache_size() == size


def test_a_changed_helper_invalidates_the_cached_count(monkeypatch):
    from . import cache_helper as helpers

    def routine(samples):
        return helpers.total(samples) / len(samples)

    first = costs.mean_filter_counts(routine, 4)
    assert costs.mean_filter_counts(routine, 4) is first

    def total_with_extra_work(samples):
        s = 0
        for x, _, _ in samples:
            s = s + x + x - x
        return s

    monkeypatch.setattr(helpers, "total", total_with_extra_work)
    second = costs.mean_filter_counts(routine, 4)
    assert second["iadd"] > first["iadd"]


def test_mean_filter_counts_integer_sums_and_one_conversion_and_division_per_axis():
    n = 5
    counts = costs.mean_filter_counts(mean_filter, n)
    assert counts["iadd"] == 3 * n  # sx += x for each axis and sample
    assert counts["i2f"] == counts["div"] == 3
    assert counts["call"] == 1
    assert costs.mean_filter_counts(mean_filter, 2 * n)["iadd"] == 2 * counts["iadd"]


def test_delay_loop_counts_follow_the_loop():
    for i in (0, 1, 6, 30):
        counts = costs.delay_loop_counts(i)
        assert counts == {"iadd": i, "icmp": i + 1, "call": 1}


def test_cost_table_covers_the_firmware_routines():
    table = costs.cost_table(mean_filter=mean_filter, mean_samples=2, delay_loop_count=6)
    assert set(table) == {costs.ATTITUDE, costs.CALIBRATE, costs.ACCEL_MAG_ATTITUDE,
                          costs.MEAN_FILTER, costs.I2C_DELAY}
    calibration = table[costs.CALIBRATE]
    assert calibration["sub"] == 9 and calibration["mul"] == 6  # eq. 3 and 7 scale, eq. 4 none
