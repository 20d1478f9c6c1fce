"""Euler extraction for the scalar filters, generic over the number type.

pitch = asin(T32), roll = atan2(-T31, T33), yaw = atan2(-T12, T22) (eq. 10, quadrants by atan2)
with the T entries of the quaternion matrix (eq. 13); results in degrees, as firmware scales them.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

EulerFunction = Callable[[tuple[Any, Any, Any, Any]], tuple[Any, Any, Any]]


def make_euler_deg(ops: Any) -> EulerFunction:
    """Return ``euler(q) -> (pitch, roll, yaw)`` in degrees computed with ``ops``."""
    asin = ops.asin
    atan2 = ops.atan2
    one = ops.const(1.0)
    minus_one = ops.const(-1.0)
    two = ops.const(2.0)
    deg = ops.const(180.0 / math.pi)

    def euler(q: tuple[Any, Any, Any, Any]) -> tuple[Any, Any, Any]:
        q0, q1, q2, q3 = q
        q1q1 = q1 * q1
        t32 = two * (q2 * q3 + q0 * q1)  # sin(pitch); rounding can push |T32| past 1
        if t32 > one:
            t32 = one
        elif t32 < minus_one:
            t32 = minus_one
        pitch = asin(t32) * deg
        roll = atan2(two * (q0 * q2 - q1 * q3), one - two * (q1q1 + q2 * q2)) * deg  # -T31, T33
        yaw = atan2(two * (q0 * q3 - q1 * q2), one - two * (q1q1 + q3 * q3)) * deg  # -T12, T22
        return pitch, roll, yaw

    return euler


def make_quaternion_from_euler(ops: Any) -> Callable[[Any, Any, Any], tuple[Any, Any, Any, Any]]:
    """Return ``q(pitch, roll, yaw)`` (rad) = qz(yaw) (x) qx(pitch) (x) qy(roll), matrix (8)."""
    sin = ops.sin
    cos = ops.cos
    half = ops.const(0.5)

    def quaternion(pitch: Any, roll: Any, yaw: Any) -> tuple[Any, Any, Any, Any]:
        hz, hx, hy = half * yaw, half * pitch, half * roll
        cz, sz, cx, sx, cy, sy = cos(hz), sin(hz), cos(hx), sin(hx), cos(hy), sin(hy)
        p0, p1, p2, p3 = cz * cx, cz * sx, sz * sx, sz * cx  # qz (x) qx
        return p0 * cy - p2 * sy, p1 * cy - p3 * sy, p0 * sy + p2 * cy, p3 * cy + p1 * sy

    return quaternion
