"""The paper's calibration procedures, run on the emulated bench (paper section 2).

The coefficients come out of the emulated procedure through the firmware's own drivers, never
from the chips' hidden error parameters:

* accelerometer, six positions: the world holds the board on each face in turn (each body axis
  up, then down); the ADXL345 driver averages each face (eq. 1-3);
* gyroscope: the board rests; the L3G4200D driver averages its output (eq. 4);
* magnetometer: the world tumbles the board; the HMC5883L driver records per-axis min and max
  (eq. 5-7, with the corrected eq. 6). The raw and calibrated samples are kept for the
  point-cloud plot (the paper's Fig. 2), and a least-squares ellipsoid fit of the same samples
  is reported beside the min/max fit.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from drivers.hmc5883l import MinMaxCalibrator
from drivers.uav_firmware import Calibration
from emulator import motion
from fusion import GyroBiasCalibration, compare_mag_fits

# Body attitude (pitch, roll, yaw degrees) that puts each accelerometer face up (adxl345.md).
FACE_ATTITUDES = {"+x": (0.0, -90.0, 0.0), "-x": (0.0, 90.0, 0.0), "+y": (90.0, 0.0, 0.0),
                  "-y": (-90.0, 0.0, 0.0), "+z": (0.0, 0.0, 0.0), "-z": (0.0, 180.0, 0.0)}
FACE_SETTLE_S = 0.3  # after the move, before averaging
MAG_RATE_HZ = 75.0


class RecordingCalibrator(MinMaxCalibrator):
    """The driver's min/max accumulator, keeping every sample for the point cloud."""

    def __init__(self) -> None:
        super().__init__()
        self.readings: list[tuple[float, float, float]] = []

    def add(self, m: Any) -> None:
        self.readings.append(tuple(m))
        super().add(m)


@dataclass
class CalibrationRun:
    """Coefficients and what they were fitted from."""

    calibration: Calibration
    mag_raw: np.ndarray = field(repr=False)
    report: dict[str, Any] = field(default_factory=dict)


def calibrate(chain: Any, settings: dict[str, Any]) -> CalibrationRun:
    """Run the enabled procedures of ``settings`` (a scenario's [calibration]) on ``chain``."""
    uav = chain.uav
    world = chain.rig.world
    mcu = chain.mcu
    report: dict[str, Any] = {}
    accel_cal = gyro_cal = mag_cal = None
    mag_raw = np.zeros((0, 3))

    if settings["accel"]:
        hold_s = settings["face_hold_s"]
        odr = uav.settings.sensors.accel_hz
        samples = max(1, int((hold_s - FACE_SETTLE_S) * odr * 0.8))

        def position(face: str) -> None:
            world.set_motion(motion.static(*FACE_ATTITUDES[face]))
            mcu.delay_us(FACE_SETTLE_S * 1e6)

        accel_cal = uav.accel.calibrate_six_position(position, samples=samples)
        report["accel"] = {"bias_lsb": list(accel_cal.bias), "scale": list(accel_cal.scale),
                           "samples_per_face": samples}

    world.set_motion(motion.static())
    if settings["gyro"]:
        samples = max(1, int(settings["gyro_still_s"] * uav.settings.sensors.gyro_hz))
        bias = uav.gyro.calibrate_bias(samples)
        gyro_cal = GyroBiasCalibration(bias.raw)
        report["gyro"] = {"bias_lsb": list(bias.raw), "bias_dps": [
            float(np.degrees(v)) for v in bias.rad_s], "samples": samples}

    if settings["mag"]:
        mag = uav.mag
        mode = mag.mode
        if mode != "continuous":
            mag.configure(rate_hz=MAG_RATE_HZ, gain=mag.gain, mode="continuous")
        samples = int(settings["mag_tumble_s"] * MAG_RATE_HZ)
        world.set_motion(motion.tumble(settings["mag_tumble_s"]), local_time=True)
        recording = RecordingCalibrator()
        mag_cal = mag.calibrate_min_max(samples, calibrator=recording)
        mag_raw = np.array(recording.readings)
        fits = compare_mag_fits(mag_raw)
        report["mag"] = {"bias_gauss": list(mag_cal.bias), "scale": list(mag_cal.scale),
                         "samples": len(mag_raw),
                         "field_norm_error_min_max": fits.min_max_norm_error,
                         "field_norm_error_ellipsoid": fits.ellipsoid_norm_error}
        if mode != "continuous":
            mag.configure(rate_hz=uav.settings.sensors.mag_hz, gain=mag.gain, mode=mode)
        world.set_motion(motion.static())
    calibration = Calibration(accel_cal, gyro_cal, mag_cal)
    uav.calibration = calibration
    return CalibrationRun(calibration, mag_raw, report)
