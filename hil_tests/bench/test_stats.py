"""The paper's statistics: Table 1 figures and turntable tracking."""

import numpy as np
import pytest

from hil.stats import angle_stats, lag_seconds, tracking_error, wrap_deg


def test_angle_stats_of_a_known_sample():
    rng = np.random.default_rng(1)
    a = 0.3 * rng.standard_normal(20_000) - 0.15
    s = angle_stats(a)
    assert s["std_deg"] == pytest.approx(0.3, rel=0.02)
    assert s["mean_deg"] == pytest.approx(-0.15, abs=0.01)


def test_yaw_near_180_is_not_split_in_two():
    a = wrap_deg(180 + np.array([-1.0, 1.0, -1.0, 1.0]))
    s = angle_stats(a)
    assert s["std_deg"] == pytest.approx(1.0)
    assert abs(abs(s["mean_deg"]) - 180) < 1e-9


def test_lag_of_a_delayed_sinusoid_is_recovered_below_one_sample():
    period = 0.01
    t = np.arange(0, 10, period)
    truth = 25 * np.sin(2 * np.pi * 0.5 * t)
    delayed = 25 * np.sin(2 * np.pi * 0.5 * (t - 0.0237))
    assert lag_seconds(delayed, truth, period) == pytest.approx(0.0237, abs=0.002)
    report = tracking_error(delayed, truth, period)
    assert report["lag_ms"] == pytest.approx(23.7, abs=2)
    peak = 25 * 2 * np.pi * 0.5 * 0.0237
    assert report["max_error_deg"] == pytest.approx(peak, rel=0.02)
    assert report["rms_error_deg"] == pytest.approx(peak / np.sqrt(2), rel=0.02)
