"""Per-packet (block) Rician fading, correlated in time, and its distribution for calibration.

The complex channel gain of a link is a fixed line-of-sight part plus a scattered part
(timing-notes section 3.4):

    a = sqrt(K / (K + 1)) + sqrt(1 / (K + 1)) h,  h ~ CN(0, 1),  power gain g = |a|^2, E[g] = 1

K = 0 is Rayleigh fading. A packet (at most 1.3 ms) is far shorter than the coherence time, so
one g holds for a whole packet. Between packets the scattered part evolves as a first-order
Gauss-Markov process, h(t + dt) = rho h(t) + sqrt(1 - rho^2) w, rho = exp(-|dt| / Tc), with the
coherence time of Clarke's model Tc = 0.423 lambda / v for a relative speed v (timing-notes
section 3.4: 10 ms at 5 m/s). Retries 1.2 ms apart therefore see nearly the same fade, and an
ACK sent 130 us after its packet sees almost the same channel (reciprocity), while packets
10 ms apart are only loosely related. The marginal distribution of g is Rician whatever v is,
so the long-run loss, and with it the calibration, does not depend on v.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from .draws import UniformDraws

CLARKE_COHERENCE_FACTOR = 0.423
_sqrt, _log, _exp, _cos, _sin = math.sqrt, math.log, math.exp, math.cos, math.sin
_TWO_PI = 2.0 * math.pi


def k_factor_linear(k_db: float) -> float:
    """Rician K as a power ratio (-inf dB -> 0, Rayleigh)."""
    return 0.0 if k_db == -math.inf else 10.0 ** (k_db / 10.0)


def coherence_time_s(speed_m_s: float, wavelength: float) -> float:
    """Clarke's coherence time 0.423 lambda / v (0 for an infinite speed: independent fades)."""
    return CLARKE_COHERENCE_FACTOR * wavelength / speed_m_s


class FadingProcess:
    """The power gain of one link (both directions: the channel is reciprocal) over time."""

    __slots__ = ("_coherence_ns", "_draws", "_im", "_last_ns", "_los", "_re", "_scatter")

    def __init__(self, k_db: float, coherence_ns: float, draws: UniformDraws) -> None:
        k = k_factor_linear(k_db)
        self._los = math.sqrt(k / (k + 1.0))
        self._scatter = math.sqrt(1.0 / (k + 1.0))
        self._coherence_ns = coherence_ns
        self._draws = draws
        self._last_ns: float | None = None
        self._re = 0.0
        self._im = 0.0

    def power_gain(self, time_ns: float) -> float:
        """g = |a|^2 for a packet at ``time_ns`` (mean 1 over time)."""
        # the innovation, one CN(0, 1) draw: |w|^2 is exponential with mean 1, the phase uniform
        draws = self._draws
        r = _sqrt(-_log(draws.open_uniform()))
        phase = _TWO_PI * draws.uniform()
        w_re, w_im = r * _cos(phase), r * _sin(phase)
        last = self._last_ns
        if last is not None and self._coherence_ns > 0.0:
            rho = _exp(-abs(time_ns - last) / self._coherence_ns)
            spread = _sqrt(1.0 - rho * rho)
            w_re = rho * self._re + spread * w_re
            w_im = rho * self._im + spread * w_im
        self._re, self._im, self._last_ns = w_re, w_im, time_ns
        re = self._los + self._scatter * w_re
        im = self._scatter * w_im
        return re * re + im * im


def _log_bessel_i0(x: np.ndarray) -> np.ndarray:
    """log I0(x), switching to the asymptotic form where I0 would overflow."""
    small = np.minimum(x, 500.0)
    asymptotic = x - 0.5 * np.log(2.0 * np.pi * np.maximum(x, 1.0))
    return np.where(x < 500.0, np.log(np.i0(small)), asymptotic)


def rician_power_pdf(g: np.ndarray, k_db: float) -> np.ndarray:
    """Density of g: (K+1) exp(-K - (K+1) g) I0(2 sqrt(K (K+1) g))."""
    k = k_factor_linear(k_db)
    x = 2.0 * np.sqrt(k * (k + 1.0) * g)
    return np.exp(np.log(k + 1.0) - k - (k + 1.0) * g + _log_bessel_i0(x))


def expect_over_fading(func: Callable[[np.ndarray], np.ndarray], k_db: float,
                       points: int = 20_000, g_min: float = 1e-10,
                       g_max: float = 60.0) -> float:
    """E[func(g)] over the Rician power gain, by the trapezoidal rule in ln g.

    The mass below ``g_min`` (about (K+1) e^-K g_min) is given func(g_min); above ``g_max`` the
    density is below 1e-20 for any K.
    """
    u = np.linspace(math.log(g_min), math.log(g_max), points)
    g = np.exp(u)
    density = rician_power_pdf(g, k_db)
    body = float(np.trapezoid(func(g) * density * g, u))
    k = k_factor_linear(k_db)
    tail_mass = (k + 1.0) * math.exp(-k) * g_min
    return body + tail_mass * float(func(np.array([g_min]))[0])
