"""The error model of one L3G4200D instance, drawn once from the datasheet's ranges (section 5.4).

Per axis, uniformly within the typical limits the datasheet gives:

* zero-rate level: a fraction in [-1, 1] of the typical level of the configured full scale
  (+-10 / +-15 / +-75 dps), so the offset is about the same number of LSB at every scale, as the
  table implies (about 1100 LSB);
* zero-rate change with temperature: a fraction in [-1, 1] of +-0.03 / +-0.03 / +-0.04 dps/degC;
* sensitivity error: within +-``sensitivity_tolerance`` (default 2 %; the datasheet gives only the
  typical sensitivity, so its +-2 % change over temperature is taken as the tolerance band);
* sensitivity change with temperature: within +-2 % over the 65 degC from 25 degC to either end of
  -40..+85 degC;
* self-test output change: within +-10 % of the typical 130 / 200 / 530 dps.

The rate noise density is the typical 0.03 dps/sqrt(Hz). The temperature sensor's offset is
uncalibrated (section 3.7): OUT_TEMP = reference - T with the reference drawn in 40 +- 5 degC
(PX4 reads T = 40 - raw). ``ideal`` gives no offset, no sensitivity error, no temperature
dependence, no noise, the typical self-test change and a 40 degC reference.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from .l3g4200d_regs import (
    RATE_NOISE_DENSITY,
    SELF_TEST_CHANGE_DPS,
    SENSITIVITY_TEMP_CHANGE,
    ZERO_RATE_LEVEL_DPS,
    ZERO_RATE_TEMPCO_DPS,
)

Triple = tuple[float, float, float]
TEMPERATURE_SPAN_C = 65.0  # from 25 degC to -40 degC (the larger half of the operating range)
SELF_TEST_SPREAD = 0.10
TEMPERATURE_REFERENCE_C = 40.0
TEMPERATURE_REFERENCE_SPREAD_C = 5.0


@dataclass(frozen=True)
class L3G4200DErrors:
    """What this instance's errors are (frozen at construction; see the module docstring)."""

    zero_rate_fraction: Triple
    zero_rate_tempco_fraction: Triple
    sensitivity_error: Triple
    sensitivity_tempco_per_c: Triple
    self_test_scale: Triple
    noise_density_dps_rthz: float
    temperature_reference_c: float

    @classmethod
    def ideal(cls) -> L3G4200DErrors:
        zero = (0.0, 0.0, 0.0)
        return cls(zero, zero, zero, zero, (1.0, 1.0, 1.0), 0.0, TEMPERATURE_REFERENCE_C)

    @classmethod
    def draw(cls, rng: np.random.Generator, sensitivity_tolerance: float = 0.02) -> L3G4200DErrors:
        def triple(low: float, high: float) -> Triple:
            a, b, c = rng.uniform(low, high, 3).tolist()
            return (a, b, c)

        tempco = SENSITIVITY_TEMP_CHANGE / TEMPERATURE_SPAN_C
        return cls(
            zero_rate_fraction=triple(-1.0, 1.0),
            zero_rate_tempco_fraction=triple(-1.0, 1.0),
            sensitivity_error=triple(-sensitivity_tolerance, sensitivity_tolerance),
            sensitivity_tempco_per_c=triple(-tempco, tempco),
            self_test_scale=triple(1.0 - SELF_TEST_SPREAD, 1.0 + SELF_TEST_SPREAD),
            noise_density_dps_rthz=RATE_NOISE_DENSITY,
            temperature_reference_c=float(rng.uniform(
                TEMPERATURE_REFERENCE_C - TEMPERATURE_REFERENCE_SPREAD_C,
                TEMPERATURE_REFERENCE_C + TEMPERATURE_REFERENCE_SPREAD_C)),
        )

    # -- values at an operating point -------------------------------------------------------------
    def zero_rate_dps(self, full_scale: int, temperature_c: float) -> Triple:
        """Zero-rate level per axis, dps, at this full scale and temperature."""
        level = ZERO_RATE_LEVEL_DPS[full_scale]
        tempco = ZERO_RATE_TEMPCO_DPS[full_scale]
        dt = temperature_c - 25.0
        f, g = self.zero_rate_fraction, self.zero_rate_tempco_fraction
        return (f[0] * level + g[0] * tempco * dt, f[1] * level + g[1] * tempco * dt,
                f[2] * level + g[2] * tempco * dt)

    def gain(self, temperature_c: float) -> Triple:
        """Output per input rate (1 + sensitivity error) at this temperature, per axis."""
        dt = temperature_c - 25.0
        e, c = self.sensitivity_error, self.sensitivity_tempco_per_c
        return ((1.0 + e[0]) * (1.0 + c[0] * dt), (1.0 + e[1]) * (1.0 + c[1] * dt),
                (1.0 + e[2]) * (1.0 + c[2] * dt))

    def self_test_dps(self, full_scale: int) -> Triple:
        """Output change of self-test 0 (positive) per axis, dps."""
        typ = SELF_TEST_CHANGE_DPS[full_scale]
        s = self.self_test_scale
        return (typ * s[0], typ * s[1], typ * s[2])

    def as_dict(self) -> dict:
        return asdict(self)
