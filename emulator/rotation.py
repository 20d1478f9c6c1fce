"""Rotations for the world model, in plain floats (quaternions w, x, y, z; matrices row-major).

Conventions (docs/conventions.md): navigation frame East-North-Up, body frame Right-Forward-Up,
``C_b^n = Rz(yaw) Rx(pitch) Ry(roll)`` (NOTES section 3, the paper's eq. 8). A quaternion rotates
body vectors into the navigation frame: ``v_n = q v_b q*``.
"""

from __future__ import annotations

import math

Quaternion = tuple[float, float, float, float]
Matrix = tuple[tuple[float, float, float], tuple[float, float, float], tuple[float, float, float]]
Vector = tuple[float, float, float]


def quat_multiply(a: Quaternion, b: Quaternion) -> Quaternion:
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw)


def quat_normalise(q: Quaternion) -> Quaternion:
    n = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    w, x, y, z = (c / n for c in q)
    return (w, x, y, z) if w >= 0 else (-w, -x, -y, -z)


def axis_angle(axis: Vector, angle_rad: float) -> Quaternion:
    s = math.sin(angle_rad / 2)
    return (math.cos(angle_rad / 2), axis[0] * s, axis[1] * s, axis[2] * s)


def rotation_vector(v: Vector) -> Quaternion:
    """exp(v/2): the rotation by |v| radians about v."""
    angle = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    if angle == 0.0:
        return (1.0, 0.0, 0.0, 0.0)
    return axis_angle((v[0] / angle, v[1] / angle, v[2] / angle), angle)


def from_euler(pitch_rad: float, roll_rad: float, yaw_rad: float) -> Quaternion:
    """Quaternion of ``C_b^n = Rz(yaw) Rx(pitch) Ry(roll)``.

    The product of the three axis rotations, ``quat_multiply(quat_multiply(axis_angle(z, yaw),
    axis_angle(x, pitch)), axis_angle(y, roll))``, written out with the very same floating-point
    operations (the zero components included) but without the calls: the world evaluates it
    for every sensor sample.
    """
    s = math.sin(yaw_rad / 2)
    aw, ax, ay, az = math.cos(yaw_rad / 2), 0.0 * s, 0.0 * s, 1.0 * s
    s = math.sin(pitch_rad / 2)
    bw, bx, by, bz = math.cos(pitch_rad / 2), 1.0 * s, 0.0 * s, 0.0 * s
    aw, ax, ay, az = (aw * bw - ax * bx - ay * by - az * bz,
                      aw * bx + ax * bw + ay * bz - az * by,
                      aw * by - ax * bz + ay * bw + az * bx,
                      aw * bz + ax * by - ay * bx + az * bw)
    s = math.sin(roll_rad / 2)
    bw, bx, by, bz = math.cos(roll_rad / 2), 0.0 * s, 1.0 * s, 0.0 * s
    return (aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw)


def to_matrix(q: Quaternion) -> Matrix:
    """``C_b^n`` of a unit quaternion (the paper's eq. 13)."""
    w, x, y, z = q
    return ((1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)),
            (2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)),
            (2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)))


def to_euler(q: Quaternion) -> tuple[float, float, float]:
    """(pitch, roll, yaw) in radians from ``C_b^n`` (eq. 10, quadrants resolved by atan2)."""
    c = to_matrix(q)
    pitch = math.asin(max(-1.0, min(1.0, c[2][1])))
    roll = math.atan2(-c[2][0], c[2][2])
    yaw = math.atan2(-c[0][1], c[1][1])
    return pitch, roll, yaw


def transpose_apply(c: Matrix, v: Vector) -> Vector:
    """``C^T v``: a navigation-frame vector in body axes when ``c`` is ``C_b^n``."""
    return (c[0][0] * v[0] + c[1][0] * v[1] + c[2][0] * v[2],
            c[0][1] * v[0] + c[1][1] * v[1] + c[2][1] * v[2],
            c[0][2] * v[0] + c[1][2] * v[1] + c[2][2] * v[2])


def apply(c: Matrix, v: Vector) -> Vector:
    return (c[0][0] * v[0] + c[0][1] * v[1] + c[0][2] * v[2],
            c[1][0] * v[0] + c[1][1] * v[1] + c[1][2] * v[2],
            c[2][0] * v[0] + c[2][1] * v[1] + c[2][2] * v[2])


def matmul(a: Matrix, b: Matrix) -> Matrix:
    return tuple(tuple(sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3))
                 for i in range(3))  # type: ignore[return-value]
