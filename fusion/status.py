"""Per-update status flags reported by every filter as ``last_status``.

A flag marks an input that was unusable; the filter still returns a valid quaternion: it skips the
correction that needed the input and integrates the gyro (or holds the attitude), as firmware does.
"""

from enum import IntFlag


class FusionStatus(IntFlag):
    """Which inputs of the last update were unusable (zero length, NaN or infinite)."""

    OK = 0
    GYRO_INVALID = 1  # rate replaced by zero (or the step would overflow): attitude held
    ACCEL_INVALID = 2  # no gravity correction (and so no correction at all for gradient filters)
    MAG_INVALID = 4  # no heading correction; the gravity correction still runs


# Plain ints for the hot paths (IntFlag arithmetic is slow in CPython).
GYRO_INVALID = int(FusionStatus.GYRO_INVALID)
ACCEL_INVALID = int(FusionStatus.ACCEL_INVALID)
MAG_INVALID = int(FusionStatus.MAG_INVALID)
