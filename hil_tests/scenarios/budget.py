"""Error budgets of the whole chain: the tolerances of the scenario tests, from first principles.

Every tolerance is built from the sensors' datasheet figures (or the part's own drawn errors,
which the report lists beside the run), the calibration's measured quality, the Earth's field and
the filter's step; docs/hil-suite.md derives each term. Angles are radians inside, degrees out.

Static attitude, mean error (systematic):
  tilt (pitch, roll)  cross-axis coupling of the accelerometer, |C| (Frobenius norm of the part's
                      drawn cross-axis matrix, adxl345.md 4.4: +-1 % typ.) -- the six-position fit
                      removes bias and scale, not coupling -- plus the magnetometer's direction
                      error (the filter weighs the field into the tilt as well) plus half an
                      accelerometer count (1 / 256 g per count, adxl345.md 3.1)
  magnetometer        2 e + half a count: e is the min/max fit's RMS field-norm error (the
                      report's ``field_norm_error_min_max``); a residual bias b or scale error k
                      gives a norm spread of about b / sqrt(3) or 0.3 k and a direction error of
                      at most b or k / 2, so the direction error is below 2 e
  yaw                 the magnetometer's direction error over the horizontal share of the field
                      (cos of the inclination), plus the tilt error levelled into the horizontal
                      (tan of the inclination); about the truth plus the declination, since the
                      firmware, as the paper's, reports the magnetic heading
Static attitude, standard deviation (random):
  the filter can move its estimate 2 beta T (0.92 deg at beta 0.8, 100 Hz) per frame, more than
  the noise of one reading, so it follows the readings: tilt std <= the accelerometer's noise
  (adxl345.md 4.3) as an angle, averaged over the mean filter's samples, plus the dither of a
  rate-limited step (uniform over one step: 2 beta T / sqrt(12)); yaw std <= the magnetometer's
  noise (hmc5883l.md 3.1) over the horizontal field, plus the tilt std levelled in, plus the dither
Largest error: mean tolerance plus five standard-deviation tolerances (a Gaussian passes 5 sigma
  once in 1.7 million samples).
Turntable: an estimate lagging a sinusoid A sin(w t) by tau is off by A w tau cos(.), RMS
  A w tau / sqrt(2). The lag is at least the fusion step (the estimate is stamped after it, so its
  data are at least that old; a smaller lag is an estimate ahead of its data) and at most the data
  age (acquisition and fusion) plus one output period of the slowest sensor (a reading can be
  that old when fetched) plus one frame (the filter's own step). The RMS and largest errors add
  the static tolerances (the RMS of a sum is at most the sum of the RMS).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from emulator.chips.hmc5883l_map import GAINS_LSB_PER_GAUSS, NOISE_MILLIGAUSS
from emulator.motion import PAPER_TURNTABLE
from hil.testing import ScenarioRun

ACCEL_LSB_PER_G = 256.0  # FULL_RES, 3.9 mg/LSB at every range (adxl345.md 3.1)
MAG_AVERAGES = (1, 2, 4, 8)  # CRA MA rows of the noise table (hmc5883l.md 2.1, 3.1)
EXCURSION_SIGMAS = 5.0
AXES = ("pitch", "roll", "yaw")


@dataclass(frozen=True)
class StaticBudget:
    """Tolerances of a static attitude's error (degrees)."""

    mean_deg: dict[str, float]
    std_deg: dict[str, float]
    yaw_offset_deg: float  # the expected yaw error: the declination (magnetic heading)

    def max_deg(self, axis: str) -> float:
        return self.mean_deg[axis] + EXCURSION_SIGMAS * self.std_deg[axis]


@dataclass(frozen=True)
class TrackingBudget:
    """Tolerances of a turntable run (degrees, milliseconds)."""

    lag_min_ms: float
    lag_max_ms: float
    rms_deg: dict[str, float]
    max_deg: dict[str, float]


def filter_step_rad(run: ScenarioRun) -> float:
    """The most the filter's correction turns the estimate in one frame: 2 beta T."""
    settings = run.bench.chain.uav.settings
    return 2.0 * settings.beta * settings.frame_period_ns / 1e9


def static_budget(run: ScenarioRun) -> StaticBudget:
    chain = run.bench.chain
    report = run.report
    earth = chain.rig.world.earth
    inclination = math.radians(earth.inclination_deg)
    horizontal_gauss = earth.field_gauss * math.cos(inclination)
    accel_n, _, mag_n = report["timing"]["mean_samples"]

    adxl = report["chips"]["adxl345"]
    coupling = float(np.linalg.norm(np.array(adxl["errors"]["cross_axis"])))
    accel_count = 0.5 / ACCEL_LSB_PER_G
    gain = chain.uav.settings.sensors.mag_gain
    mag_count = 0.5 / gain / earth.field_gauss
    mag_direction = 2.0 * report["calibration"]["mag"]["field_norm_error_min_max"] + mag_count
    tilt_mean = coupling + mag_direction + accel_count
    yaw_mean = mag_direction * earth.field_gauss / horizontal_gauss + tilt_mean * math.tan(
        inclination)

    dither = filter_step_rad(run) / math.sqrt(12.0)
    accel_noise = max(adxl["config"]["noise_lsb_rms"]) / ACCEL_LSB_PER_G / math.sqrt(accel_n)
    tilt_std = accel_noise + dither
    mag_noise_gauss = NOISE_MILLIGAUSS[MAG_AVERAGES.index(chain.uav.mag.averaging)][
        GAINS_LSB_PER_GAUSS.index(gain)] * 1e-3
    yaw_std = (mag_noise_gauss / horizontal_gauss / math.sqrt(mag_n)
               + tilt_std * math.tan(inclination) + dither)

    def deg(tilt: float, yaw: float) -> dict[str, float]:
        return {"pitch": math.degrees(tilt), "roll": math.degrees(tilt), "yaw": math.degrees(yaw)}

    return StaticBudget(deg(tilt_mean, yaw_mean), deg(tilt_std, yaw_std), earth.declination_deg)


def tracking_budget(run: ScenarioRun) -> TrackingBudget:
    timing = run.report["timing"]
    sensors = run.bench.chain.uav.settings.sensors
    slowest_period_ms = 1e3 / min(sensors.accel_hz, sensors.gyro_hz, sensors.mag_hz)
    lag_min = timing["fusion_ms"]
    lag_max = (timing["acquisition_ms"] + timing["fusion_ms"] + slowest_period_ms
               + timing["frame_period_ms"])
    static = static_budget(run)
    rms, largest = {}, {}
    for axis in AXES:
        table = PAPER_TURNTABLE[axis]
        swing = math.radians(table.amplitude_deg) * 2 * math.pi * table.frequency_hz
        lag_error = math.degrees(swing * lag_max / 1e3)
        offset = abs(static.yaw_offset_deg) if axis == "yaw" else 0.0
        rms[axis] = lag_error / math.sqrt(2) + offset + static.mean_deg[axis] + static.std_deg[axis]
        largest[axis] = lag_error + offset + static.max_deg(axis)
    return TrackingBudget(lag_min, lag_max, rms, largest)
