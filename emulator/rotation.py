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
_sin, _cos = math.sin, math.cos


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
    axis_angle(x, pitch)), axis_angle(y, roll))``, to the bit: the world evaluates it for every
    sensor sample, so it is written out without the calls. Each component of that product is
    one or two nonzero terms plus terms with a zero factor (+-0). Adding +-0 to a nonzero
    partial sum leaves it unchanged, and a sum that cancels to +0 stays +0, so while every
    nonzero term really is nonzero the component is those terms alone; otherwise (an angle of
    exactly 0, an underflow) the full product is evaluated, signs of zero included. (Angles are
    finite numbers; a NaN gives NaNs either way, their sign bits unspecified.)
    """
    half = yaw_rad / 2.0
    sy, cy = _sin(half), _cos(half)
    half = pitch_rad / 2.0
    sp, cp = _sin(half), _cos(half)
    half = roll_rad / 2.0
    sr, cr = _sin(half), _cos(half)
    # Rz(yaw) Rx(pitch): (cy, 0, 0, sy)(cp, sp, 0, 0)
    w1, x1, y1, z1 = cy * cp, cy * sp, sy * sp, sy * cp
    if w1 and x1 and y1 and z1:
        # ... Ry(roll): (w1, x1, y1, z1)(cr, 0, sr, 0)
        ww, wy, xx, xz = w1 * cr, y1 * sr, x1 * cr, z1 * sr
        yw, yy, zx, zz = w1 * sr, y1 * cr, x1 * sr, z1 * cr
        if ww and wy and xx and xz and yw and yy and zx and zz:
            return ww - wy, xx - xz, yw + yy, zx + zz
    return _from_euler_in_full(cy, sy, cp, sp, cr, sr)


def _from_euler_in_full(cy: float, sy: float, cp: float, sp: float, cr: float,
                        sr: float) -> Quaternion:
    """:func:`from_euler` from the half-angle sines and cosines, every term evaluated."""
    aw, ax, ay, az = cy, 0.0 * sy, 0.0 * sy, 1.0 * sy
    bw, bx, by, bz = cp, 1.0 * sp, 0.0 * sp, 0.0 * sp
    aw, ax, ay, az = (aw * bw - ax * bx - ay * by - az * bz,
                      aw * bx + ax * bw + ay * bz - az * by,
                      aw * by - ax * bz + ay * bw + az * bx,
                      aw * bz + ax * by - ay * bx + az * bw)
    bw, bx, by, bz = cr, 0.0 * sr, 1.0 * sr, 0.0 * sr
    return (aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw)


def to_matrix(q: Quaternion) -> Matrix:
    """``C_b^n`` of a unit quaternion (the paper's eq. 13); each product is formed once, and
    the constants are floats (the same numbers as the ints 1 and 2, without the conversion)."""
    w, x, y, z = q
    xx, yy, zz = x * x, y * y, z * z
    xy, xz, yz = x * y, x * z, y * z
    wx, wy, wz = w * x, w * y, w * z
    return ((1.0 - 2.0 * (yy + zz), 2.0 * (xy - wz), 2.0 * (xz + wy)),
            (2.0 * (xy + wz), 1.0 - 2.0 * (xx + zz), 2.0 * (yz - wx)),
            (2.0 * (xz - wy), 2.0 * (yz + wx), 1.0 - 2.0 * (xx + yy)))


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


def transpose_apply_rotation(q: Quaternion, v: Vector) -> Vector:
    """``transpose_apply(to_matrix(q), v)`` in one step: ``C_b^n``'s entries formed as
    :func:`to_matrix` forms them and summed as :func:`transpose_apply` sums them, so the same
    operations in the same order give the same bits, without the matrix's tuples."""
    w, x, y, z = q
    xx, yy, zz = x * x, y * y, z * z
    xy, xz, yz = x * y, x * z, y * z
    wx, wy, wz = w * x, w * y, w * z
    vx, vy, vz = v
    return ((1.0 - 2.0 * (yy + zz)) * vx + 2.0 * (xy + wz) * vy + 2.0 * (xz - wy) * vz,
            2.0 * (xy - wz) * vx + (1.0 - 2.0 * (xx + zz)) * vy + 2.0 * (yz + wx) * vz,
            2.0 * (xz + wy) * vx + 2.0 * (yz - wx) * vy + (1.0 - 2.0 * (xx + yy)) * vz)


def transpose_apply_vertical(q: Quaternion, v_z: float) -> Vector | None:
    """``transpose_apply(to_matrix(q), (+-0, +-0, v_z))`` from ``C_b^n``'s third row alone, or
    None when that needs the whole product.

    Each component of the product is two terms with a zero factor (+-0, the matrix being
    finite) and then the third row's term; added to a nonzero term the +-0s leave it as it
    is, so while all three are nonzero the components are those terms alone (the third row
    formed as :func:`to_matrix` forms it). A zero term leaves the signs of zero to the full
    product: None.
    """
    w, x, y, z = q
    fx = 2.0 * (x * z - w * y) * v_z
    fy = 2.0 * (y * z + w * x) * v_z
    fz = (1.0 - 2.0 * (x * x + y * y)) * v_z
    if fx and fy and fz:
        return fx, fy, fz
    return None


def apply(c: Matrix, v: Vector) -> Vector:
    return (c[0][0] * v[0] + c[0][1] * v[1] + c[0][2] * v[2],
            c[1][0] * v[0] + c[1][1] * v[1] + c[1][2] * v[2],
            c[2][0] * v[0] + c[2][1] * v[1] + c[2][2] * v[2])


def matmul(a: Matrix, b: Matrix) -> Matrix:
    return tuple(tuple(sum(a[i][k] * b[k][j] for k in range(3)) for j in range(3))
                 for i in range(3))  # type: ignore[return-value]
