"""Statistics the paper reports, computed the way it computes them.

* Table 1: standard deviation and mean of each angle over a run (yaw is arbitrary on the
  board, so it is judged against its own mean; angles are unwrapped about the run's circular
  mean first so a yaw near +-180 deg does not split in two).
* Turntable tracking: RMS and maximum error against truth, and the lag of the estimate behind
  the input (the delay that best aligns them, by cross-correlation refined to sub-sample).
"""

from __future__ import annotations

import math

import numpy as np


def wrap_deg(a: np.ndarray) -> np.ndarray:
    """Angles to (-180, 180]."""
    return -((-np.asarray(a, dtype=float) + 180.0) % 360.0 - 180.0)


def unwrap_about_mean(a: np.ndarray) -> np.ndarray:
    """Angles expressed continuously around their circular mean (for yaw near +-180)."""
    a = np.asarray(a, dtype=float)
    r = np.radians(a)
    centre = math.degrees(math.atan2(np.sin(r).mean(), np.cos(r).mean()))
    return centre + wrap_deg(a - centre)


def angle_stats(angle_deg: np.ndarray) -> dict[str, float]:
    """``std_deg`` and ``mean_deg`` of one angle (population std, as the paper's 均方差)."""
    a = unwrap_about_mean(angle_deg)
    return {"std_deg": float(a.std()), "mean_deg": float(wrap_deg(a.mean())),
            "min_deg": float(a.min() - a.mean()), "max_deg": float(a.max() - a.mean())}


def tracking_error(estimate_deg: np.ndarray, truth_deg: np.ndarray,
                   period_s: float) -> dict[str, float]:
    """RMS and maximum error of an estimate against truth, and its lag (ms, > 0: behind)."""
    est = np.asarray(estimate_deg, dtype=float)
    tru = np.asarray(truth_deg, dtype=float)
    err = wrap_deg(est - tru)
    return {"rms_error_deg": float(np.sqrt(np.mean(err * err))),
            "max_error_deg": float(np.max(np.abs(err))),
            "lag_ms": float(lag_seconds(est, tru, period_s) * 1e3)}


def lag_seconds(estimate: np.ndarray, truth: np.ndarray, period_s: float,
                max_lag_s: float = 0.5) -> float:
    """Delay of ``estimate`` behind ``truth`` maximising their cross-correlation.

    Both are detrended about their means; the integer-sample peak is refined with a parabola
    through its neighbours, so the lag is resolved below one sample period.
    """
    e = unwrap_about_mean(estimate)
    t = unwrap_about_mean(truth)
    e = e - e.mean()
    t = t - t.mean()
    n = len(e)
    max_lag = max(1, min(n // 2, int(round(max_lag_s / period_s))))
    lags = np.arange(-max_lag, max_lag + 1)
    corr = np.array([np.dot(e[k:], t[:n - k]) if k >= 0 else np.dot(e[:n + k], t[-k:])
                     for k in lags]) / n
    i = int(np.argmax(corr))
    shift = float(lags[i])
    if 0 < i < len(corr) - 1:
        y0, y1, y2 = corr[i - 1], corr[i], corr[i + 1]
        denom = y0 - 2 * y1 + y2
        if denom != 0:
            shift += 0.5 * (y0 - y2) / denom
    return shift * period_s
