"""ADXL345 error model: what one part is, drawn once inside the datasheet's tolerances.

Figures are from adxl345.md section 4 (DS Table 1). A "typ +-x" figure is taken as one standard
deviation; where the datasheet gives min/max limits the draw is redrawn until inside them,
otherwise it is kept within three standard deviations. Supply-voltage effects interpolate the
datasheet's 2.5 V and 3.3 V figures linearly (section 4.4) and the self-test scale factors
piecewise linearly (section 4.5).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from itertools import pairwise

import numpy as np

from .adxl345_format import LOW_POWER_CODES, NOMINAL_LSB_PER_G, odr_hz

Vector = tuple[float, float, float]

SUPPLY_MIN_V = 2.0
SUPPLY_MAX_V = 3.6
SUPPLY_NOMINAL_V = 2.5

# Section 4.4 / DS Table 1 (VS = 2.5 V).
SENSITIVITY_TYP_SIGMA = 0.010  # "sensitivity deviation from ideal +-1.0 %"
SENSITIVITY_LIMITS = (230.0 / 256.0 - 1.0, 282.0 / 256.0 - 1.0)  # min/max 230 / 282 LSB/g
SENSITIVITY_TEMPCO_SIGMA = 1e-4  # +-0.01 %/degC
OFFSET_SIGMA_G = (0.035, 0.035, 0.040)  # deviation from ideal, typ
OFFSET_LIMIT_G = (0.150, 0.150, 0.250)  # 0 g output limits
OFFSET_TEMPCO_SIGMA_G = (0.4e-3, 0.4e-3, 1.2e-3)  # per degC
CROSS_AXIS_SIGMA = 0.01  # +-1 %
# Going from 2.5 V to 3.3 V: X/Y offset +25 mg, Z -20 mg; X/Y sensitivity 256 -> 265 LSB/g.
OFFSET_PER_VOLT_G = (0.025 / 0.8, 0.025 / 0.8, -0.020 / 0.8)
SENSITIVITY_PER_VOLT = ((265.0 - 256.0) / 256.0 / 0.8, (265.0 - 256.0) / 256.0 / 0.8, 0.0)

# Section 4.5: self-test change in g at 2.5 V, and the limits' supply scale factors.
SELF_TEST_WINDOW_G = ((0.20, 2.10), (-2.10, -0.20), (0.30, 3.40))
SELF_TEST_SUPPLY_FACTORS = ((2.0, 0.64, 0.80), (2.5, 1.00, 1.00), (3.3, 1.77, 1.47),
                            (3.6, 2.11, 1.69))

# Section 4.3: noise in LSB rms at 256 LSB/g (X/Y, Z): 100 Hz normal power, and LOW_POWER.
NOISE_100HZ_LSB = (0.75, 1.1)
NOISE_LOW_POWER_LSB = (1.8, 2.6)


def self_test_supply_factor(supply_v: float) -> tuple[float, float]:
    """(X/Y, Z) factors by which the self-test limits scale with VS (section 4.5)."""
    table = SELF_TEST_SUPPLY_FACTORS
    for (v0, a0, b0), (v1, a1, b1) in pairwise(table):
        if supply_v <= v1:
            f = (supply_v - v0) / (v1 - v0)
            return a0 + f * (a1 - a0), b0 + f * (b1 - b0)
    return table[-1][1], table[-1][2]


def self_test_window_g(supply_v: float) -> tuple[tuple[float, float], ...]:
    """Self-test change limits in g per axis at supply ``supply_v``."""
    fxy, fz = self_test_supply_factor(supply_v)
    factors = (fxy, fxy, fz)
    return tuple((lo * f, hi * f) for (lo, hi), f in zip(SELF_TEST_WINDOW_G, factors, strict=True))


def noise_lsb(rate_code: int, low_power: bool) -> tuple[float, float]:
    """Output noise (X/Y, Z) in LSB rms at 256 LSB/g for a rate code (section 4.3).

    Normal power: the 100 Hz figures, times sqrt(ODR / 100) above 100 Hz. LOW_POWER (where it
    has an effect, codes 0x7-0xC): the datasheet's constant figures.
    """
    if low_power and rate_code in LOW_POWER_CODES:
        return NOISE_LOW_POWER_LSB
    factor = max(1.0, odr_hz(rate_code) / 100.0) ** 0.5
    return NOISE_100HZ_LSB[0] * factor, NOISE_100HZ_LSB[1] * factor


@dataclass(frozen=True)
class ADXL345Errors:
    """The drawn (or ideal) parameters of one part, at 25 degC and its supply voltage.

    ``cross_axis[i][j]`` is the fraction of input axis j that appears on output axis i
    (diagonal 0). ``self_test_g`` is the part's self-test response, inside the datasheet
    window; it is a property of the part, not an error, so ideal parts have the window's middle.
    """

    sensitivity_lsb_per_g: Vector
    sensitivity_tempco_per_c: Vector
    zero_g_offset_g: Vector
    offset_tempco_g_per_c: Vector
    cross_axis: tuple[Vector, Vector, Vector]
    self_test_g: Vector

    def as_dict(self) -> dict:
        return asdict(self)


def _bounded_normal(rng: np.random.Generator, sigma: float, low: float, high: float) -> float:
    while True:
        value = float(rng.normal(0.0, sigma))
        if low <= value <= high:
            return value


def draw_errors(rng: np.random.Generator, supply_v: float) -> ADXL345Errors:
    """Draw one part's parameters from ``rng`` (deterministic for a seeded generator)."""
    dv = supply_v - SUPPLY_NOMINAL_V
    lo, hi = SENSITIVITY_LIMITS
    sens = tuple(NOMINAL_LSB_PER_G * (1.0 + _bounded_normal(rng, SENSITIVITY_TYP_SIGMA, lo, hi)
                                      + SENSITIVITY_PER_VOLT[i] * dv) for i in range(3))
    s_tc = tuple(_bounded_normal(rng, SENSITIVITY_TEMPCO_SIGMA, -3 * SENSITIVITY_TEMPCO_SIGMA,
                                 3 * SENSITIVITY_TEMPCO_SIGMA) for _ in range(3))
    offset = tuple(_bounded_normal(rng, OFFSET_SIGMA_G[i], -OFFSET_LIMIT_G[i], OFFSET_LIMIT_G[i])
                   + OFFSET_PER_VOLT_G[i] * dv for i in range(3))
    o_tc = tuple(_bounded_normal(rng, s, -3 * s, 3 * s) for s in OFFSET_TEMPCO_SIGMA_G)
    cross = tuple(tuple(0.0 if i == j else _bounded_normal(rng, CROSS_AXIS_SIGMA,
                                                           -3 * CROSS_AXIS_SIGMA,
                                                           3 * CROSS_AXIS_SIGMA)
                        for j in range(3)) for i in range(3))
    self_test = tuple(float(rng.uniform(lo_g, hi_g)) for lo_g, hi_g in self_test_window_g(supply_v))
    return ADXL345Errors(sens, s_tc, offset, o_tc, cross, self_test)  # type: ignore[arg-type]


def ideal_errors(supply_v: float) -> ADXL345Errors:
    """A part exactly at nominal: 256 LSB/g, no offset, no cross-axis, mid-window self-test."""
    zero = (0.0, 0.0, 0.0)
    self_test = tuple((lo + hi) / 2 for lo, hi in self_test_window_g(supply_v))
    return ADXL345Errors((NOMINAL_LSB_PER_G,) * 3, zero, zero, zero, (zero, zero, zero),
                         self_test)  # type: ignore[arg-type]
