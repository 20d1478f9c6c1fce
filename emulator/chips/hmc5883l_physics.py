"""What one HMC5883L measurement makes of a magnetic field: the part's errors and its ADC.

The error model (:class:`HMC5883LErrors`) is drawn once per part inside the datasheet's
tolerances (``datasheets/hmc5883l.md`` §3.1) and kept on the chip instance;
:func:`convert` turns a field in the chip's axes (gauss) into the three output codes of one
measurement, in X, Y, Z order, for the configured gain, averaging and bias mode.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from . import hmc5883l_map as ds

Vector = tuple[float, float, float]
Matrix = tuple[Vector, Vector, Vector]

# Cubic coefficient giving the full linearity error (0.1 % FS) at the end of the +-2 G span:
# c * B^3 = LINEARITY_FS * B at B = 2 G (§3.1).
MAX_CUBIC_PER_GAUSS2 = ds.LINEARITY_FS / ds.LINEARITY_SPAN_GAUSS**2
# Residual zero-field offset after the set/reset cancellation (§3.2): the hysteresis bound,
# 25 ppm of the 2 G span (§3.1).
MAX_OFFSET_GAUSS = ds.HYSTERESIS * ds.LINEARITY_SPAN_GAUSS


@dataclass(frozen=True)
class HMC5883LErrors:
    """One part's deviations from the nominal transfer function (all inside §3.1's bounds).

    ``sensitivity_error`` is the fractional gain error per axis (|e| <= 5 %);
    ``cross_axis[i][j]`` the share of the field on axis j seen by axis i (|c| <= 0.2 %, zero
    diagonal); ``cubic_per_gauss2`` the odd nonlinearity ``B + c B^3`` (0.1 % FS at 2 G);
    ``offset_gauss`` the residual offset left by the set/reset cycle; ``tempco_per_c`` the
    sensitivity's temperature coefficient; ``noisy`` whether the datasheet noise is added.
    """

    sensitivity_error: Vector = (0.0, 0.0, 0.0)
    cross_axis: Matrix = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    cubic_per_gauss2: Vector = (0.0, 0.0, 0.0)
    offset_gauss: Vector = (0.0, 0.0, 0.0)
    tempco_per_c: float = 0.0
    noisy: bool = False

    @classmethod
    def ideal(cls) -> HMC5883LErrors:
        """No noise, offset, gain, cross-axis, linearity or temperature error."""
        return cls()

    @classmethod
    def draw(cls, rng: np.random.Generator) -> HMC5883LErrors:
        """A part from the production spread: each error normal with 3 sigma at its bound,
        clipped to the bound; the tempco is the datasheet's typical value."""

        def spread(bound: float, n: int) -> list[float]:
            return np.clip(rng.normal(0.0, bound / 3.0, n), -bound, bound).tolist()

        gain = spread(ds.GAIN_TOLERANCE, 3)
        cross = spread(ds.CROSS_AXIS, 6)
        matrix = ((0.0, cross[0], cross[1]), (cross[2], 0.0, cross[3]),
                  (cross[4], cross[5], 0.0))
        cubic = spread(MAX_CUBIC_PER_GAUSS2, 3)
        offset = spread(MAX_OFFSET_GAUSS, 3)
        return cls(tuple(gain), matrix, tuple(cubic), tuple(offset), ds.TEMPCO_PER_C, True)

    def as_dict(self) -> dict:
        return asdict(self)


def self_test_limits(gain_code: int) -> tuple[int, int]:
    """Pass window of the positive-bias self-test output at ``gain_code`` (§4: 243..575 LSB
    at 390 LSB/G, scaled by gain / 390)."""
    scale = ds.GAINS_LSB_PER_GAUSS[gain_code] / ds.SELF_TEST_REFERENCE_GAIN
    low, high = ds.SELF_TEST_LIMITS_COUNTS
    return round(low * scale), round(high * scale)


def _code(analog: float) -> int:
    """12-bit ADC: round to the nearest count, -4096 outside -2048..2047 (§2.4)."""
    q = math.floor(analog + 0.5)
    return q if ds.ADC_MIN <= q <= ds.ADC_MAX else ds.OVERFLOW_CODE


def convert(field: Vector, gain_code: int, averaging_code: int, bias_mode: int,
            errors: HMC5883LErrors, temperature_c: float, normals: Vector) -> tuple[int, int, int]:
    """Output codes (X, Y, Z) of one measurement of ``field`` (gauss, chip axes).

    ``normals`` are three standard-normal draws for this measurement's noise. In a bias mode the
    output is the strap field alone (M2 - M1, §3.2), but overflows if the external field plus
    the strap field leaves the ADC's range (§4, §6 item 17).
    """
    c = errors.cross_axis
    bx, by, bz = field
    sx = bx + c[0][1] * by + c[0][2] * bz
    sy = by + c[1][0] * bx + c[1][2] * bz
    sz = bz + c[2][0] * bx + c[2][1] * by
    nominal = ds.GAINS_LSB_PER_GAUSS[gain_code]
    thermal = 1.0 + errors.tempco_per_c * (temperature_c - ds.REFERENCE_TEMPERATURE_C)
    sigma_gauss = ds.NOISE_MILLIGAUSS[averaging_code][gain_code] * 1e-3 if errors.noisy else 0.0
    # per axis, written out: the field with the odd nonlinearity and the offset, the gain at
    # the temperature, the noise in counts
    kx, ky, kz = errors.cubic_per_gauss2
    ox, oy, oz = errors.offset_gauss
    ex, ey, ez = errors.sensitivity_error
    nx, ny, nz = normals
    scale = nominal * thermal
    fx, gx = sx + kx * sx * sx * sx + ox, scale * (1.0 + ex)
    fy, gy = sy + ky * sy * sy * sy + oy, scale * (1.0 + ey)
    fz, gz = sz + kz * sz * sz * sz + oz, scale * (1.0 + ez)
    noise = (sigma_gauss * gx * nx, sigma_gauss * gy * ny, sigma_gauss * gz * nz)
    if bias_mode not in (ds.MS_POSITIVE_BIAS, ds.MS_NEGATIVE_BIAS):
        return _code(fx * gx + noise[0]), _code(fy * gy + noise[1]), _code(fz * gz + noise[2])
    sign = 1.0 if bias_mode == ds.MS_POSITIVE_BIAS else -1.0
    out = [0, 0, 0]
    for i, (b, gain) in enumerate(((fx, gx), (fy, gy), (fz, gz))):
        strap = sign * ds.SELF_TEST_FIELD_GAUSS[i]
        external = _code(b * gain)
        total = _code((b + strap) * gain)
        if external == ds.OVERFLOW_CODE or total == ds.OVERFLOW_CODE:
            out[i] = ds.OVERFLOW_CODE
        else:
            out[i] = _code(strap * gain + noise[i])
    return out[0], out[1], out[2]
