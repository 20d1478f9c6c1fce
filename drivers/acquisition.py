"""Sensor acquisition as the paper's firmware does it: N reads per sensor, then a mean filter.

The mean filter is plain integer accumulation and one division per axis, written so the MCU
cost model can count its operations from this very code (hil/costs.py).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

RawSample = tuple[int, int, int]


def mean_filter(samples: Sequence[RawSample]) -> tuple[float, float, float]:
    """Per-axis mean of raw int16 samples (int accumulators, one division per axis)."""
    sx = sy = sz = 0
    for x, y, z in samples:
        sx += x
        sy += y
        sz += z
    n = len(samples)
    return sx / n, sy / n, sz / n


@dataclass
class SensorChannel:
    """One sensor as the acquisition loop sees it: a raw read and its scale to SI units."""

    name: str
    read_raw: Callable[[], RawSample]
    scale: tuple[float, float, float]


@dataclass
class Acquired:
    """Mean raw counts per sensor, the sample count, and when each sensor was read (ns)."""

    means: dict[str, tuple[float, float, float]]
    samples: int
    read_times_ns: dict[str, int]
