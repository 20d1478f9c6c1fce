"""Number-type namespaces for the scalar filters.

The scalar filters do all arithmetic with operators on the values they are given and take every
transcendental or irregular function from an ``ops`` object. Swapping the ops (and the number type
they create) changes how the very same filter code computes:

- ``MathOps``: Python floats and the ``math`` module (IEEE double), the fast default;
- ``Float32Ops``: numpy.float32 values, so every intermediate is rounded to single precision as
  STM32 soft-float code computes it, optionally with the fast inverse square root of common
  firmware;
- an operation-counting type (supplied by a cost model) that records each operation of one update.

An ops object provides:

``number``  converter applied to each input by ``update`` (``None``: inputs are used as given);
``const``   creates a constant of the number type (used at construction, never in a step);
``sqrt``, ``inv_sqrt``, ``atan2``, ``asin``, ``sin``, ``cos``, ``isfinite``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from fusion.errors import FusionConfigError


def _inv_sqrt(x: float) -> float:
    return 1.0 / math.sqrt(x)


class MathOps:
    """IEEE double precision through Python floats and the math module."""

    name = "float64"
    number: Callable[[Any], Any] | None = None
    const = staticmethod(float)
    sqrt = staticmethod(math.sqrt)
    inv_sqrt = staticmethod(_inv_sqrt)
    atan2 = staticmethod(math.atan2)
    asin = staticmethod(math.asin)
    sin = staticmethod(math.sin)
    cos = staticmethod(math.cos)
    isfinite = staticmethod(math.isfinite)


MATH_OPS = MathOps()

_F32 = np.float32
_MAGIC = np.int32(0x5F3759DF)


def _f32_sqrt(x: Any) -> np.float32:
    # sqrt in double then one rounding to single is the correctly rounded single sqrt.
    return _F32(math.sqrt(x))


def _f32_inv_sqrt_exact(x: Any) -> np.float32:
    # 1.0f / sqrtf(x): two single roundings, as C code computes it.
    return _F32(1.0) / _F32(math.sqrt(x))


def fast_inv_sqrt_f32(x: Any) -> np.float32:
    """The bit-trick inverse square root with one Newton step, in single precision.

    i = 0x5f3759df - (bits(x) >> 1); y = float(i); y = y * (1.5 - 0.5 x y y), every operation
    rounded to single precision. Relative error below 0.18 % for positive normal x.
    """
    x = _F32(x)
    half_x = _F32(0.5) * x
    i = _MAGIC - (np.array(x, dtype=np.float32).view(np.int32) >> 1)
    y = np.array(i, dtype=np.int32).view(np.float32)[()]
    return y * (_F32(1.5) - half_x * y * y)


def _f32_atan2(y: Any, x: Any) -> np.float32:
    return _F32(math.atan2(y, x))


def _f32_asin(x: Any) -> np.float32:
    return _F32(math.asin(x))


def _f32_sin(x: Any) -> np.float32:
    return _F32(math.sin(x))


def _f32_cos(x: Any) -> np.float32:
    return _F32(math.cos(x))


class Float32Ops:
    """Single precision: every input, constant and intermediate is a numpy.float32.

    numpy.float32 arithmetic rounds each + - * / to single precision, which is what soft-float
    single-precision code on the Cortex-M3 produces. Library functions (sqrt, atan2, asin, sin,
    cos) are evaluated in double and rounded once to single: sqrt is then exact; newlib's
    atan2f/asinf may differ from that by an ulp or two.

    ``inv_sqrt``: ``"exact"`` computes 1.0f/sqrtf(x); ``"fast"`` uses the bit-trick inverse square
    root with one Newton step found in widely used filter firmware.
    """

    name = "float32"
    number = staticmethod(_F32)
    const = staticmethod(_F32)
    sqrt = staticmethod(_f32_sqrt)
    atan2 = staticmethod(_f32_atan2)
    asin = staticmethod(_f32_asin)
    sin = staticmethod(_f32_sin)
    cos = staticmethod(_f32_cos)
    isfinite = staticmethod(math.isfinite)

    def __init__(self, inv_sqrt: str = "exact") -> None:
        if inv_sqrt == "exact":
            self.inv_sqrt = _f32_inv_sqrt_exact
        elif inv_sqrt == "fast":
            self.inv_sqrt = fast_inv_sqrt_f32
        else:
            raise FusionConfigError(
                f"inv_sqrt={inv_sqrt!r} is not a single-precision inverse square root; "
                "allowed: 'exact' (1.0f/sqrtf) or 'fast' (bit trick with one Newton step)"
            )
        self.inv_sqrt_mode = inv_sqrt
        self.name = f"float32-{inv_sqrt}"
