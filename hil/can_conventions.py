"""From the bench's frames to DroneCAN's: ENU / Right-Forward-Up to NED / Forward-Right-Down.

The bench (docs/conventions.md) gives attitude as a unit quaternion ``q`` with ``v_enu = q v_rfu
q*``. DroneCAN's ``uavcan.equipment.ahrs`` messages use a North-East-Down earth frame and a
Forward-Right-Down body frame, with the quaternion rotating body vectors into the earth frame.

Both changes of axes are the same matrix: NED from ENU is (N, E, D) = (y, x, -z), and FRD from
RFU is (F, R, D) = (y, x, -z). Call it ``P``: symmetric, its own inverse, and a proper rotation
(det +1), the half turn about (1, 1, 0)/sqrt(2). So

    C_frd^ned = P C_rfu^enu P,

and as quaternions ``q' = p q p*`` with ``p = (0, 1/sqrt2, 1/sqrt2, 0)``. Conjugating by a rotation
leaves the scalar part and rotates the vector part by it, so

    q' = (w, P (x, y, z)) = (w, y, x, -z).

Euler angles follow: ``C_frd^ned = Rz(-yaw) Ry(pitch) Rx(roll)``, the aerospace Z-Y-X sequence
with heading = -yaw (clockwise from north), pitch and roll unchanged in sign (nose up positive,
right wing down positive). Vectors in body axes (rates, specific force, field) map by ``P`` too.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from emulator.errors import ConfigError

Quaternion = tuple[float, float, float, float]
Vector = tuple[float, float, float]


def quaternion_ned_frd(q_enu_rfu: Sequence[float]) -> Quaternion:
    """(w, x, y, z) rotating FRD body vectors into NED, normalised, with w >= 0.

    Raises :class:`ConfigError` for a quaternion of zero or non-finite norm.
    """
    w, x, y, z = (float(c) for c in q_enu_rfu)
    norm = math.sqrt(w * w + x * x + y * y + z * z)
    if not 0.0 < norm < math.inf:
        raise ConfigError("quaternion", tuple(q_enu_rfu),
                          "a quaternion (w, x, y, z) of finite, non-zero norm")
    if w < 0.0:
        norm = -norm
    return (w / norm, y / norm, x / norm, -z / norm)


def vector_frd(v_rfu: Sequence[float]) -> Vector:
    """A body vector given in Right-Forward-Up axes, in Forward-Right-Down axes."""
    r, f, u = v_rfu
    return (float(f), float(r), -float(u))
