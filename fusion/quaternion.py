"""Quaternion and attitude helpers on numpy arrays (any leading shape, last axis = components).

Conventions (docs/fusion.md): a quaternion q = (q0, q1, q2, q3), scalar first, rotates body vectors
into the navigation frame, v_n = q (x) v_b (x) q*. Navigation frame East-North-Up, body frame
Right-Forward-Up. Euler angles are the paper's: C_b^n = Rz(yaw) Rx(pitch) Ry(roll) (eq. 8), so
pitch (rho) is nose-up positive, roll (theta) is right-wing-down positive, and yaw (psi) is positive
for a turn to the left (counter-clockwise seen from above). Angles are in radians unless a
function says ``deg``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from fusion.errors import FusionConfigError

Array = NDArray[np.float64]


def _last_axis(name: str, value: ArrayLike, size: int) -> Array:
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim == 0 or arr.shape[-1] != size:
        raise FusionConfigError(
            f"{name} has shape {arr.shape}; allowed: last axis of length {size}"
        )
    return arr


def quaternion_product(p: ArrayLike, q: ArrayLike) -> Array:
    """Hamilton product p (x) q."""
    p = _last_axis("p", p, 4)
    q = _last_axis("q", q, 4)
    p0, p1, p2, p3 = np.moveaxis(p, -1, 0)
    q0, q1, q2, q3 = np.moveaxis(q, -1, 0)
    return np.stack(
        (
            p0 * q0 - p1 * q1 - p2 * q2 - p3 * q3,
            p0 * q1 + p1 * q0 + p2 * q3 - p3 * q2,
            p0 * q2 - p1 * q3 + p2 * q0 + p3 * q1,
            p0 * q3 + p1 * q2 - p2 * q1 + p3 * q0,
        ),
        axis=-1,
    )


def quaternion_conjugate(q: ArrayLike) -> Array:
    """q* = (q0, -q1, -q2, -q3); the inverse rotation of a unit quaternion."""
    q = _last_axis("q", q, 4)
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def quaternion_normalise(q: ArrayLike) -> Array:
    """q / |q|; raises for a zero or non-finite quaternion."""
    q = _last_axis("q", q, 4)
    norm = np.linalg.norm(q, axis=-1, keepdims=True)
    if not np.all(np.isfinite(norm) & (norm > 0.0)):
        raise FusionConfigError(
            "q contains a zero-length or non-finite quaternion; allowed: finite, |q| > 0"
        )
    return q / norm


def quaternion_to_dcm(q: ArrayLike) -> Array:
    """Direction cosine matrix C_b^n of a unit quaternion (eq. 13), shape (..., 3, 3)."""
    q = _last_axis("q", q, 4)
    q0, q1, q2, q3 = np.moveaxis(q, -1, 0)
    rows = (
        (1 - 2 * (q2 * q2 + q3 * q3), 2 * (q1 * q2 - q0 * q3), 2 * (q1 * q3 + q0 * q2)),
        (2 * (q1 * q2 + q0 * q3), 1 - 2 * (q1 * q1 + q3 * q3), 2 * (q2 * q3 - q0 * q1)),
        (2 * (q1 * q3 - q0 * q2), 2 * (q2 * q3 + q0 * q1), 1 - 2 * (q1 * q1 + q2 * q2)),
    )
    return np.stack([np.stack(row, axis=-1) for row in rows], axis=-2)


def rotate_body_to_nav(q: ArrayLike, v_body: ArrayLike) -> Array:
    """v_n = C_b^n(q) v_b."""
    dcm = quaternion_to_dcm(q)
    v = _last_axis("v_body", v_body, 3)
    return np.einsum("...ij,...j->...i", dcm, v)


def rotate_nav_to_body(q: ArrayLike, v_nav: ArrayLike) -> Array:
    """v_b = C_n^b(q) v_n = (C_b^n)^T v_n."""
    dcm = quaternion_to_dcm(q)
    v = _last_axis("v_nav", v_nav, 3)
    return np.einsum("...ji,...j->...i", dcm, v)


def quaternion_from_axis_angle(axis: ArrayLike, angle: ArrayLike) -> Array:
    """Rotation by ``angle`` (rad, right-handed) about the unit direction of ``axis``."""
    axis = _last_axis("axis", axis, 3)
    norm = np.linalg.norm(axis, axis=-1, keepdims=True)
    if not np.all(norm > 0.0):
        raise FusionConfigError("axis has zero length; allowed: a non-zero 3-vector")
    half = 0.5 * np.asarray(angle, dtype=np.float64)[..., None]
    return np.concatenate((np.cos(half), np.sin(half) * axis / norm), axis=-1)


def quaternion_angle(p: ArrayLike, q: ArrayLike) -> Array:
    """Angle (rad, in [0, pi]) of the rotation taking attitude p to attitude q (sign-blind)."""
    d = quaternion_product(quaternion_conjugate(p), q)
    return 2.0 * np.arctan2(np.linalg.norm(d[..., 1:], axis=-1), np.abs(d[..., 0]))


def dcm_to_euler(dcm: ArrayLike) -> Array:
    """(pitch, roll, yaw) from C_b^n per eq. 10, quadrants by atan2; shape (..., 3)."""
    c = np.asarray(dcm, dtype=np.float64)
    if c.shape[-2:] != (3, 3):
        raise FusionConfigError(f"dcm has shape {c.shape}; allowed: (..., 3, 3)")
    pitch = np.arcsin(np.clip(c[..., 2, 1], -1.0, 1.0))
    roll = np.arctan2(-c[..., 2, 0], c[..., 2, 2])
    yaw = np.arctan2(-c[..., 0, 1], c[..., 1, 1])
    return np.stack((pitch, roll, yaw), axis=-1)


def quaternion_to_euler(q: ArrayLike) -> Array:
    """(pitch, roll, yaw) in rad of a unit quaternion: eq. 10 applied to eq. 13."""
    return dcm_to_euler(quaternion_to_dcm(q))


def quaternion_to_euler_deg(q: ArrayLike) -> Array:
    """(pitch, roll, yaw) in degrees."""
    return np.degrees(quaternion_to_euler(q))


def euler_to_dcm(pitch: ArrayLike, roll: ArrayLike, yaw: ArrayLike) -> Array:
    """C_b^n = Rz(yaw) Rx(pitch) Ry(roll), the paper's matrix (8)."""
    rho, theta, psi = np.broadcast_arrays(
        *(np.asarray(a, dtype=np.float64) for a in (pitch, roll, yaw))
    )
    cr, sr = np.cos(rho), np.sin(rho)
    ct, st = np.cos(theta), np.sin(theta)
    cp, sp = np.cos(psi), np.sin(psi)
    return np.stack(
        (
            np.stack((cp * ct - sp * st * sr, -cr * sp, cp * st + ct * sp * sr), -1),
            np.stack((ct * sp + cp * st * sr, cp * cr, sp * st - cp * ct * sr), -1),
            np.stack((-st * cr, sr, ct * cr), -1),
        ),
        axis=-2,
    )


def euler_to_quaternion(pitch: ArrayLike, roll: ArrayLike, yaw: ArrayLike) -> Array:
    """q = qz(yaw) (x) qx(pitch) (x) qy(roll), the quaternion of matrix (8); angles in rad."""
    rho, theta, psi = np.broadcast_arrays(
        *(0.5 * np.asarray(a, dtype=np.float64) for a in (pitch, roll, yaw))
    )
    cz, sz = np.cos(psi), np.sin(psi)
    cx, sx = np.cos(rho), np.sin(rho)
    cy, sy = np.cos(theta), np.sin(theta)
    # p = qz (x) qx = (cz cx, cz sx, sz sx, sz cx); then p (x) qy.
    p0, p1, p2, p3 = cz * cx, cz * sx, sz * sx, sz * cx
    return np.stack(
        (p0 * cy - p2 * sy, p1 * cy - p3 * sy, p0 * sy + p2 * cy, p3 * cy + p1 * sy), axis=-1
    )


def euler_deg_to_quaternion(pitch_deg: ArrayLike, roll_deg: ArrayLike, yaw_deg: ArrayLike) -> Array:
    """euler_to_quaternion with angles in degrees."""
    return euler_to_quaternion(np.radians(pitch_deg), np.radians(roll_deg), np.radians(yaw_deg))


def quaternion_rate(q: ArrayLike, omega_body: ArrayLike) -> Array:
    """q_dot = 1/2 q (x) (0, w) for body rates w in rad/s (eq. 11, third row corrected)."""
    q = _last_axis("q", q, 4)
    w = _last_axis("omega_body", omega_body, 3)
    zero = np.zeros((*w.shape[:-1], 1))
    return 0.5 * quaternion_product(q, np.concatenate((zero, w), axis=-1))
