"""One HMC5883L measurement's codes (``convert``), axis by axis as §3.1/§3.2 describe them.

``convert`` writes its three axes out; the reference here takes them in a loop, term by term
in the same order: the two must give the same codes for any field, part, gain, averaging,
bias mode, temperature and noise draw.
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from emulator.chips import hmc5883l_map as ds
from emulator.chips.hmc5883l_physics import HMC5883LErrors, convert


def _code(analog: float) -> int:
    q = math.floor(analog + 0.5)
    return q if ds.ADC_MIN <= q <= ds.ADC_MAX else ds.OVERFLOW_CODE


def _reference(field, gain_code, averaging_code, bias_mode, errors, temperature_c, normals):
    c = errors.cross_axis
    bx, by, bz = field
    sensed = (bx + c[0][1] * by + c[0][2] * bz,
              by + c[1][0] * bx + c[1][2] * bz,
              bz + c[2][0] * bx + c[2][1] * by)
    nominal = ds.GAINS_LSB_PER_GAUSS[gain_code]
    thermal = 1.0 + errors.tempco_per_c * (temperature_c - ds.REFERENCE_TEMPERATURE_C)
    sigma = ds.NOISE_MILLIGAUSS[averaging_code][gain_code] * 1e-3 if errors.noisy else 0.0
    sign = 1.0 if bias_mode == ds.MS_POSITIVE_BIAS else -1.0
    out = []
    for i in range(3):
        b = sensed[i]
        b = b + errors.cubic_per_gauss2[i] * b * b * b + errors.offset_gauss[i]
        gain = nominal * thermal * (1.0 + errors.sensitivity_error[i])
        noise = sigma * gain * normals[i]
        if bias_mode in (ds.MS_POSITIVE_BIAS, ds.MS_NEGATIVE_BIAS):
            strap = sign * ds.SELF_TEST_FIELD_GAUSS[i]
            if ds.OVERFLOW_CODE in (_code(b * gain), _code((b + strap) * gain)):
                out.append(ds.OVERFLOW_CODE)
            else:
                out.append(_code(strap * gain + noise))
        else:
            out.append(_code(b * gain + noise))
    return tuple(out)


gauss = st.floats(-9.0, 9.0, allow_nan=False)


@settings(max_examples=300)
@given(st.tuples(gauss, gauss, gauss), st.integers(0, 7), st.integers(0, 3), st.integers(0, 3),
       st.one_of(st.just(None), st.integers(0, 2**32 - 1)), st.floats(-40.0, 85.0),
       st.tuples(*[st.floats(-5.0, 5.0)] * 3))
def test_convert_is_the_axis_by_axis_transfer_function(field, gain_code, averaging_code,
                                                       bias_mode, seed, temperature_c, normals):
    errors = (HMC5883LErrors.ideal() if seed is None
              else HMC5883LErrors.draw(np.random.default_rng(seed)))
    args = (field, gain_code, averaging_code, bias_mode, errors, temperature_c, normals)
    assert convert(*args) == _reference(*args)
