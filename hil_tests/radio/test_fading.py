"""Rician block fading: the distribution the calibration integrates and the sampler the channel
draws from, and the time correlation between packets."""

import math

import numpy as np
import pytest

from emulator.radio.draws import UniformDraws
from emulator.radio.fading import (
    FadingProcess,
    coherence_time_s,
    expect_over_fading,
    k_factor_linear,
)

K_VALUES_DB = (-math.inf, 0.0, 6.0, 15.0)


def _rician_mgf(s: float, k_db: float) -> float:
    """E[exp(-s g)] of the Rician power gain with E[g] = 1 (closed form)."""
    k = k_factor_linear(k_db)
    return (k + 1.0) / (k + 1.0 + s) * math.exp(-k * s / (k + 1.0 + s))


def _samples(k_db: float, n: int, coherence_ns: float = 0.0, spacing_ns: float = 1e6,
             seed: int = 1) -> np.ndarray:
    process = FadingProcess(k_db, coherence_ns, UniformDraws(np.random.SeedSequence(seed)))
    return np.array([process.power_gain(i * spacing_ns) for i in range(n)])


@pytest.mark.parametrize("k_db", K_VALUES_DB)
def test_density_integrates_to_one_with_unit_mean(k_db):
    assert expect_over_fading(np.ones_like, k_db) == pytest.approx(1.0, abs=1e-6)
    assert expect_over_fading(lambda g: g, k_db) == pytest.approx(1.0, abs=1e-6)


@pytest.mark.parametrize("k_db", K_VALUES_DB)
@pytest.mark.parametrize("s", [0.5, 3.0, 30.0])
def test_density_matches_the_closed_form_moment_generating_function(k_db, s):
    assert expect_over_fading(lambda g: np.exp(-s * g), k_db) == pytest.approx(
        _rician_mgf(s, k_db), rel=1e-5)


@pytest.mark.parametrize("k_db", K_VALUES_DB)
def test_sampler_has_the_rician_distribution(k_db):
    g = _samples(k_db, 40_000)
    k = k_factor_linear(k_db)
    n = len(g)
    assert g.mean() == pytest.approx(1.0, abs=4 * g.std() / math.sqrt(n))
    assert g.var() == pytest.approx((2 * k + 1) / (k + 1) ** 2, rel=0.06)
    for s in (1.0, 10.0):
        values = np.exp(-s * g)
        assert values.mean() == pytest.approx(_rician_mgf(s, k_db),
                                              abs=4 * values.std() / math.sqrt(n))


def test_rayleigh_deep_fades_are_as_frequent_as_the_exponential_law_says():
    g = _samples(-math.inf, 100_000, seed=3)
    for level in (0.01, 0.1):
        expected = 1.0 - math.exp(-level)
        sigma = math.sqrt(expected * (1 - expected) / len(g))
        assert np.mean(g < level) == pytest.approx(expected, abs=4 * sigma)


def test_clarke_coherence_time():
    # Timing-notes section 3.4: 0.423 lambda / v = 10 ms at 5 m/s at 2.44 GHz.
    assert coherence_time_s(5.0, 0.1229) == pytest.approx(10.4e-3, rel=0.01)
    assert coherence_time_s(math.inf, 0.1229) == 0.0


def test_gain_correlation_decays_with_the_coherence_time():
    # Rayleigh: corr(g(t), g(t + dt)) = rho^2 = exp(-2 dt / Tc).
    coherence_ns = 10e6
    for spacing_ns, expected in ((1e6, math.exp(-0.2)), (5e6, math.exp(-1.0)),
                                 (50e6, math.exp(-10.0))):
        g = _samples(-math.inf, 30_000, coherence_ns, spacing_ns, seed=5)
        assert np.corrcoef(g[:-1], g[1:])[0, 1] == pytest.approx(expected, abs=0.04)


def test_same_seed_same_fades():
    assert np.array_equal(_samples(6.0, 100, 10e6, seed=9), _samples(6.0, 100, 10e6, seed=9))
    assert not np.array_equal(_samples(6.0, 100, 10e6, seed=9),
                              _samples(6.0, 100, 10e6, seed=10))
