"""Agreement with the paper where the physics says the emulation should agree.

Each test runs on the quick bench (default suite) and on the whole paper bench (``long``), both
at seed 0. The paper's figures come from ``hil.report.PAPER``, the one place they are written.
"""

import pytest

from hil.report import PAPER

from .budget import AXES, tracking_budget

FACTOR = 2.0  # the Bar: static pitch/roll std within a factor of 2 of the paper's
TIMING_TOLERANCE = 0.05  # acquisition and fusion times within 5 % of the paper's


@pytest.mark.parametrize("axis", ["pitch", "roll"])
def test_static_std_is_within_a_factor_of_two_of_the_papers(paper_run, axis):
    ours = paper_run.report["static"][axis]["std_deg"]
    paper = PAPER["static"][axis][0]
    assert paper / FACTOR <= ours <= paper * FACTOR, (ours, paper)


@pytest.mark.parametrize("axis", ["pitch", "roll"])
def test_vibration_spreads_the_attitude_more_than_rest(paper_run, axis):
    """The vibration rocks the frame in pitch and roll and adds linear acceleration the
    accelerometer reads as tilt (emulator.motion.MicroVibration), as in the paper's Table 1."""
    report = paper_run.report
    assert report["vibration"][axis]["std_deg"] > report["static"][axis]["std_deg"]


@pytest.mark.parametrize("axis", AXES)
def test_turntable_output_follows_with_a_visible_lag_and_an_error_of_a_few_degrees(paper_run,
                                                                                    axis):
    """Fig. 6: the output follows the input with ripple and lag. The lag is positive (the
    estimate trails its input by at least the fusion step) and the error is of the order of the
    lag times the table's rate, within the tracking budget."""
    budget = tracking_budget(paper_run)
    tracking = paper_run.report["turntable"][axis]
    assert tracking["lag_ms"] >= budget.lag_min_ms > 0
    assert 0 < tracking["rms_error_deg"] <= budget.rms_deg[axis]


@pytest.mark.parametrize("distance_m", sorted(PAPER["radio_loss"]))
def test_radio_loss_agrees_with_the_paper_within_the_confidence_interval(paper_run, distance_m):
    run = next(r for r in paper_run.report["radio"] if r["distance_m"] == distance_m)
    low, high = run["loss_ci95"]
    assert low <= PAPER["radio_loss"][distance_m] <= high, run


@pytest.mark.parametrize("figure", ["acquisition_ms", "fusion_ms"])
def test_timing_is_within_five_percent_of_the_paper(paper_run, figure):
    ours = paper_run.report["timing"][figure]
    assert abs(ours / PAPER[figure] - 1.0) <= TIMING_TOLERANCE, (figure, ours, PAPER[figure])


def test_no_frame_overruns_its_slot_at_100_hz(paper_run):
    timing = paper_run.report["timing"]
    assert timing["frame_period_ms"] * PAPER["frame_rate_hz"] == pytest.approx(1000.0)
    assert timing["overruns"] == 0
    assert timing["frame_busy_max_ms"] < timing["frame_period_ms"]


def test_frames_keep_the_100_hz_tick(paper_run):
    """Frames start on the tick: only the first frame after the calibration pause may start
    early on the grid (up to one period), so the mean rate is 100 Hz to within 1 / (frames - 2)
    and never below it (no frame overran)."""
    timing = paper_run.report["timing"]
    rate, frames = timing["frame_rate_hz"], timing["frames"]
    nominal = PAPER["frame_rate_hz"]
    assert nominal <= rate <= nominal * (frames - 1) / (frames - 2)
