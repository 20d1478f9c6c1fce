"""Attitude fusion and sensor calibration after Peng et al. 2015: pure math, no I/O.

Frames: navigation East-North-Up, body Right-Forward-Up; quaternions (q0, q1, q2, q3) rotate body
vectors into the navigation frame; Euler angles (pitch, roll, yaw) per the paper's eq. 8-10.
See docs/fusion.md.
"""

from fusion.accel_mag import accel_mag_euler, accel_mag_euler_array, accel_mag_quaternion
from fusion.accel_mag_estimator import AccelMagEstimator
from fusion.errors import FusionConfigError
from fusion.filter_base import AttitudeFilter
from fusion.gyro_integrator import GyroIntegrator
from fusion.madgwick2011 import Madgwick2011
from fusion.mahony import Mahony
from fusion.paper_filter import PaperFilter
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
    "Float32Ops",
    "FusionConfigError",
    "FusionStatus",
    "GyroIntegrator",
    "Madgwick2011",
    "Mahony",
    "MathOps",
    "PaperFilter",
    "accel_mag_euler",
    "accel_mag_euler_array",
    "accel_mag_quaternion",
    "dcm_to_euler",
    "euler_deg_to_quaternion",
    "euler_to_dcm",
    "euler_to_quaternion",
    "fast_inv_sqrt_f32",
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
]
