"""Argument checks for filter and fit configuration; failures raise FusionConfigError."""

from __future__ import annotations

import math
from typing import Any

from fusion.errors import FusionConfigError


def _as_real(name: str, value: Any, allowed: str) -> float:
    if isinstance(value, bool):
        raise FusionConfigError(f"{name}={value!r} is a bool; allowed: {allowed}")
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise FusionConfigError(f"{name}={value!r} is not a number; allowed: {allowed}") from None
    if not math.isfinite(number):
        raise FusionConfigError(f"{name}={value!r} is not finite; allowed: {allowed}")
    return number


def positive(name: str, value: Any) -> float:
    """A finite number > 0."""
    allowed = "a finite number > 0"
    number = _as_real(name, value, allowed)
    if number <= 0.0:
        raise FusionConfigError(f"{name}={value!r} is not > 0; allowed: {allowed}")
    return number


def non_negative(name: str, value: Any) -> float:
    """A finite number >= 0."""
    allowed = "a finite number >= 0"
    number = _as_real(name, value, allowed)
    if number < 0.0:
        raise FusionConfigError(f"{name}={value!r} is negative; allowed: {allowed}")
    return number


def in_closed_range(name: str, value: Any, low: float, high: float) -> float:
    """A finite number in [low, high]."""
    allowed = f"a finite number in [{low}, {high}]"
    number = _as_real(name, value, allowed)
    if not low <= number <= high:
        raise FusionConfigError(f"{name}={value!r} is outside [{low}, {high}]; allowed: {allowed}")
    return number


def unit_quaternion(name: str, value: Any) -> tuple[float, float, float, float]:
    """Four finite numbers, not all zero; returned normalised."""
    allowed = "4 finite numbers (q0, q1, q2, q3) with a non-zero norm"
    try:
        components = tuple(float(c) for c in value)
    except (TypeError, ValueError):
        raise FusionConfigError(
            f"{name}={value!r} is not a quaternion; allowed: {allowed}"
        ) from None
    if len(components) != 4 or not all(math.isfinite(c) for c in components):
        raise FusionConfigError(f"{name}={value!r} is not a quaternion; allowed: {allowed}")
    norm = math.sqrt(sum(c * c for c in components))
    if norm == 0.0:
        raise FusionConfigError(f"{name}={value!r} has zero norm; allowed: {allowed}")
    q0, q1, q2, q3 = (c / norm for c in components)
    return q0, q1, q2, q3


def rate_vector(name: str, value: Any) -> tuple[float, float, float]:
    """Three finite numbers."""
    allowed = "3 finite numbers (x, y, z)"
    try:
        x, y, z = (_as_real(name, v, allowed) for v in value)
    except (TypeError, ValueError) as exc:
        if isinstance(exc, FusionConfigError):
            raise
        raise FusionConfigError(f"{name}={value!r} is not a 3-vector; allowed: {allowed}") from None
    return x, y, z


def sample_vectors(**vectors: Any) -> FusionConfigError | None:
    """The error for update() arguments that are not 3-vectors of numbers (None if they are)."""
    allowed = "allowed: a sequence of 3 numbers (x, y, z)"
    for name, value in vectors.items():
        try:
            if len(value) != 3:
                raise TypeError
        except TypeError:
            return FusionConfigError(f"{name}={value!r} is not a 3-vector; {allowed}")
        for component in value:
            if isinstance(component, str | bytes) or not hasattr(component, "__mul__"):
                return FusionConfigError(f"{name}={value!r} holds {component!r}; {allowed}")
    return None
