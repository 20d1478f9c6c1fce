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
    # three normalisations (accel, mag, gradient) and the final quaternion: four 1/sqrt
    assert counts["sqrt"] == 4 and counts["div"] == 4
    # Euler extraction: pitch = asin(T32), roll and yaw by atan2 (eq. 10)
    assert counts["atan2"] == 2 and counts["asin"] == 1
    assert counts["call"] == 1  # entering the routine
    fast = costs.attitude_counts(PaperFilter, inv_sqrt="fast")
    assert "sqrt" not in fast and fast["call"] == 1 + 4  # four invSqrt() calls
    assert fast["mul"] == counts["mul"] + 4 * 4  # each fast invSqrt: four multiplies


def test_counts_match_a_direct_count_of_one_update():
    ops = CountingOps("exact")
    filt = PaperFilter(0.8, ops=ops)
    filt.update(costs.SAMPLE_GYRO, costs.SAMPLE_ACCEL, costs.SAMPLE_MAG)
    _, direct = ops.count(filt.update, costs.SAMPLE_GYRO, costs.SAMPLE_ACCEL, costs.SAMPLE_MAG)
    assert costs.attitude_counts(PaperFilter, inv_sqrt="exact") == direct + costs._ENTRY


def _modified_paper_filter(old: str, new: str) -> type:
    """A copy of PaperFilter whose source has ``old`` replaced by ``new``."""
    source = textwrap.dedent(inspect.getsource(PaperFilter))
    assert old in source
    namespace = dict(vars(paper_filter_module))
    exec(compile(source.replace(old, new), paper_filter_module.__file__, "exec"), namespace)
    return namespace["PaperFilter"]


def test_a_change_to_the_fusion_code_changes_its_modelled_cost():
    base = costs.attitude_counts(PaperFilter, inv_sqrt="exact")
    # one more multiply per sample in the accelerometer normalisation
    heavier = _modified_paper_filter("            az *= r\n", "            az *= r * one\n")
    counts = costs.attitude_counts(heavier, inv_sqrt="exact")
    assert counts["mul"] == base["mul"] + 1
    assert {op: n for op, n in counts.items() if op != "mul"} == \
        {op: n for op, n in base.items() if op != "mul"}
    mcu = MCU(VirtualClock())
    assert mcu.cycles(counts) - mcu.cycles(base) == pytest.approx(mcu.table.per_op["mul"])


def test_the_gradient_correction_is_the_larger_part_of_the_step():
    """Without a usable accelerometer the step skips the gradient: the difference is its cost.

    A literal reading of eq. 12 with eq. 23 (the correction evaluated again at q + K1 T) would
    add that difference once more; docs/timing-model.md uses this count.
    """
    ops = CountingOps("exact")
    filt = PaperFilter(0.8, ops=ops)
    _, with_gradient = ops.count(filt.update, costs.SAMPLE_GYRO, costs.SAMPLE_ACCEL,
                                 costs.SAMPLE_MAG)
    _, without = ops.count(filt.update, costs.SAMPLE_GYRO, (0.0, 0.0, 0.0), costs.SAMPLE_MAG)
    _, euler = ops.count(filt.euler, filt.quaternion)
    mcu = MCU(VirtualClock(), arithmetic="gcc-double", optimisation="O0")
    gradient = mcu.cycles(with_gradient) - mcu.cycles(without)
    step = mcu.cycles(with_gradient) - mcu.cycles(euler)
    assert 0.5 * step < gradient < step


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
    sensors = 3
    assert counts["iadd"] == sensors * 3 * n  # sx += x for each axis and sample
    assert counts["i2f"] == counts["div"] == sensors * 3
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
