"""Attitude fusion and sensor calibration after Peng et al. 2015: pure math, no I/O.

Frames: navigation East-North-Up, body Right-Forward-Up; quaternions (q0, q1, q2, q3) rotate body
vectors into the navigation frame; Euler angles (pitch, roll, yaw) per the paper's eq. 8-10.
See docs/fusion.md.
"""

from fusion.accel_mag import accel_mag_euler, accel_mag_euler_array, accel_mag_quaternion
from fusion.accel_mag_estimator import AccelMagEstimator
from fusion.batch import BatchResult, PaperFilterBank, run_filter
from fusion.calibration_inertial import (
    GyroBiasCalibration,
    PerAxisCalibration,
    fit_accel_six_position,
    fit_gyro_bias,
)
from fusion.calibration_mag import (
    EllipsoidCalibration,
    MagFitReport,
    compare_mag_fits,
    field_norm_error,
    fit_mag_ellipsoid,
    fit_mag_min_max,
)
from fusion.errors import FusionConfigError
from fusion.filter_base import AttitudeFilter
from fusion.gyro_integrator import GyroIntegrator
from fusion.madgwick2011 import Madgwick2011
from fusion.mahony import Mahony
from fusion.paper_filter import PaperFilter
from fusion.paper_filter_printed import PaperFilterAsPrinted
from fusion.quaternion import (
    dcm_to_euler,
    euler_deg_to_quaternion,
    euler_to_dcm,
    euler_to_quaternion,
    quaternion_angle,
    quaternion_conjugate,
    quaternion_from_axis_angle,
    quaternion_normalise,
    quaternion_product,
    quaternion_rate,
    quaternion_to_dcm,
    quaternion_to_euler,
    quaternion_to_euler_deg,
    rotate_body_to_nav,
    rotate_nav_to_body,
)
from fusion.scalar_ops import MATH_OPS, Float32Ops, MathOps, fast_inv_sqrt_f32
from fusion.status import FusionStatus

__all__ = [
    "MATH_OPS",
    "AccelMagEstimator",
    "AttitudeFilter",
    "BatchResult",
    "EllipsoidCalibration",
    "Float32Ops",
    "FusionConfigError",
    "FusionStatus",
    "GyroBiasCalibration",
    "GyroIntegrator",
    "Madgwick2011",
    "MagFitReport",
    "Mahony",
    "MathOps",
    "PaperFilter",
    "PaperFilterAsPrinted",
    "PaperFilterBank",
    "PerAxisCalibration",
    "accel_mag_euler",
    "accel_mag_euler_array",
    "accel_mag_quaternion",
    "compare_mag_fits",
    "dcm_to_euler",
    "euler_deg_to_quaternion",
    "euler_to_dcm",
    "euler_to_quaternion",
    "fast_inv_sqrt_f32",
    "field_norm_error",
    "fit_accel_six_position",
    "fit_gyro_bias",
    "fit_mag_ellipsoid",
    "fit_mag_min_max",
    "quaternion_angle",
    "quaternion_conjugate",
    "quaternion_from_axis_angle",
    "quaternion_normalise",
    "quaternion_product",
    "quaternion_rate",
    "quaternion_to_dcm",
    "quaternion_to_euler",
    "quaternion_to_euler_deg",
    "rotate_body_to_nav",
    "rotate_nav_to_body",
    "run_filter",
]
