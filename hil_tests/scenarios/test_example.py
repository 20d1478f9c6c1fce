"""The example of docs/hil-suite.md: HIL tests as a user of the fixtures writes them."""

import pytest

TILT_TOLERANCE_DEG = 2.5  # the static tilt budget (docs/hil-suite.md), rounded up


@pytest.mark.hil_chain(seed=1, calibrated=True)
def test_a_calibrated_board_held_nose_up_reports_the_pitch(chain):
    chain.rig.world.hold(pitch=30.0)
    for _ in range(300):  # 3 s at 100 Hz: the filter turns at most 0.92 deg per frame
        record = chain.frame()
    pitch, roll, _ = record.euler_deg
    assert pitch == pytest.approx(30.0, abs=TILT_TOLERANCE_DEG)
    assert roll == pytest.approx(0.0, abs=TILT_TOLERANCE_DEG)


AUDIT = {"calibration": {"accel": False, "gyro": False, "mag": False},
         "radio": {"distance_m": 100.0, "packets": 10},
         "phase": [{"name": "still", "kind": "static", "samples": 100, "prepare_s": 0.2}]}


@pytest.mark.parametrize("cpu, fits", [("stm32f103-72", False), ("stm32f407-168", True)])
def test_four_samples_per_sensor_fit_the_frame_only_on_the_faster_mcu(scenario, cpu, fits):
    run = scenario(rig={"cpu": cpu, "mean_samples": 4}, **AUDIT)
    timing = run.report["timing"]
    assert (timing["overruns"] == 0) == fits
    assert (timing["frame_busy_max_ms"] < timing["frame_period_ms"]) == fits
