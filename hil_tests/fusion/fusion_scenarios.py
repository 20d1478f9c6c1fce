"""Synthetic truth for the fusion tests: trajectories and the readings ideal sensors would give.

Readings are physical: the accelerometer gives the specific force C_n^b (0, 0, +g) (rotation about
the sensor, no linear acceleration), the magnetometer C_n^b of the ENU field (0, B cos I, -B sin I).
"""

from __future__ import annotations

import math

import numpy as np

from fusion.quaternion import (
    euler_deg_to_quaternion,
    quaternion_conjugate,
    quaternion_product,
    rotate_nav_to_body,
)

STANDARD_GRAVITY = 9.80665  # m/s^2
PAPER_INCLINATION_DEG = 34.17  # Guangzhou, NOTES section 6
FIELD_GAUSS = 0.45


def field_nav(inclination_deg: float = PAPER_INCLINATION_DEG, strength: float = FIELD_GAUSS):
    d = math.radians(inclination_deg)
    return np.array([0.0, strength * math.cos(d), -strength * math.sin(d)])


def readings(q, inclination_deg=PAPER_INCLINATION_DEG, gravity=STANDARD_GRAVITY,
             strength=FIELD_GAUSS):
    """(specific force, field) in body axes for body->ENU quaternions q (..., 4)."""
    accel = rotate_nav_to_body(q, [0.0, 0.0, gravity])
    mag = rotate_nav_to_body(q, field_nav(inclination_deg, strength))
    return accel, mag


def turntable_euler_deg(t, amplitude_deg=(25.0, 20.0, 20.0), frequency_hz=(0.5, 1.0, 1.0),
                        offset_deg=(0.0, 0.0, 180.0), phase=(0.0, 0.0, 0.0)):
    """(pitch, roll, yaw) sinusoids like the paper's three-axis turntable run, shape (N, 3)."""
    t = np.asarray(t, dtype=np.float64)[..., None]
    return np.asarray(offset_deg) + np.asarray(amplitude_deg) * np.sin(
        2 * np.pi * np.asarray(frequency_hz) * t + np.asarray(phase)
    )


def trajectory(t, **kwargs):
    """Quaternions (N, 4) and exact body rates (N, 3) rad/s of turntable_euler_deg(t, ...)."""
    def q_of(tt):
        e = turntable_euler_deg(tt, **kwargs)
        return euler_deg_to_quaternion(e[..., 0], e[..., 1], e[..., 2])

    t = np.asarray(t, dtype=np.float64)
    h = 1e-5
    q = q_of(t)
    # q_dot by a 4th-order central difference; w_b = 2 q* (x) q_dot (body rates).
    q_dot = (q_of(t - 2 * h) - 8 * q_of(t - h) + 8 * q_of(t + h) - q_of(t + 2 * h)) / (12 * h)
    rates = 2.0 * quaternion_product(quaternion_conjugate(q), q_dot)[..., 1:]
    return q, rates


def attitude_error_deg(q_est, q_true):
    """Rotation angle between estimate and truth, degrees (sign of q ignored)."""
    d = quaternion_product(quaternion_conjugate(np.asarray(q_true)), np.asarray(q_est))
    return np.degrees(2.0 * np.arctan2(np.linalg.norm(d[..., 1:], axis=-1), np.abs(d[..., 0])))


def wrap_deg(angle):
    """Angle wrapped into (-180, 180]."""
    return -((180.0 - np.asarray(angle)) % 360.0 - 180.0)
