"""Other users of the 2.4 GHz band at a receiver: an on/off occupancy process per RF channel.

Wi-Fi, Bluetooth and other ISM transmitters near a receiver occupy its RF channel now and then.
Each receiver sees, on each RF channel, an alternating busy/idle process with exponentially
distributed busy periods (mean T_b, the length of a foreign burst) and idle periods (mean
T_b (1 - u) / u), so the channel is busy a fraction u of the time (its duty cycle). While it is
busy the foreign signal dominates the demodulator, and each bit sampled then is a coin toss.
This is the distance-independent floor of the loss (timing-notes section 3.5): it hits short
packets (an ACK) less often than long ones, and it can last across a retry.

Survival of an N-bit packet: sampled at the bit centres, tau apart, the process is a two-state
Markov chain with P(busy -> busy) = u + (1 - u) e^(-r tau), P(idle -> busy) = u (1 - e^(-r tau)),
r = 1 / (T_b (1 - u)); a bit survives a busy sample with probability 1/2, so
P(no bit changed) = pi D (P D)^(N-1) 1 with pi = (1 - u, u) and D = diag(1, 1/2).
"""

from __future__ import annotations

import math
from collections import deque

from .draws import UniformDraws


class OccupancyProcess:
    """Busy spans of one RF channel at one receiver, generated lazily along virtual time (ns)."""

    __slots__ = ("_busy", "_busy_mean_ns", "_draws", "_duty", "_horizon_ns", "_idle_mean_ns",
                 "_rate_per_ns", "_spans")

    def __init__(self, duty: float, burst_ns: float, draws: UniformDraws) -> None:
        self._draws = draws
        self._duty = duty
        self._busy_mean_ns = burst_ns
        self._idle_mean_ns = burst_ns * (1.0 - duty) / duty if duty > 0.0 else math.inf
        self._rate_per_ns = 1.0 / (burst_ns * (1.0 - duty))
        self._spans: deque[tuple[float, float]] = deque()
        self._horizon_ns = 0.0
        self._busy = duty > 0.0 and draws.uniform() < duty

    def _jump(self, time_ns: float) -> None:
        """Move the horizon to ``time_ns`` without generating the spans in between: the state
        there is drawn from the chain's transition probability, P(busy) = u + (s - u) e^(-r t),
        and the durations are memoryless, so what follows is exact."""
        decay = math.exp(-(time_ns - self._horizon_ns) * self._rate_per_ns)
        p_busy = self._duty + ((1.0 if self._busy else 0.0) - self._duty) * decay
        self._busy = self._draws.uniform() < p_busy
        self._horizon_ns = time_ns

    def _extend(self, until_ns: float) -> None:
        draws = self._draws
        while self._horizon_ns <= until_ns:
            mean = self._busy_mean_ns if self._busy else self._idle_mean_ns
            end = self._horizon_ns - mean * math.log(draws.open_uniform())
            if self._busy:
                self._spans.append((self._horizon_ns, end))
            self._horizon_ns = end
            self._busy = not self._busy

    def busy_spans(self, start_ns: float, end_ns: float,
                   forget_before_ns: float) -> list[tuple[float, float]]:
        """Busy spans overlapping [start_ns, end_ns]; spans ended before ``forget_before_ns``
        are discarded (no later question will reach back that far), and the process is not
        generated over a silence before that time."""
        if self._idle_mean_ns == math.inf:
            return []
        if forget_before_ns > self._horizon_ns:
            self._jump(forget_before_ns)
        if self._horizon_ns <= end_ns:
            self._extend(end_ns)
        spans = self._spans
        while spans and spans[0][1] < forget_before_ns:
            spans.popleft()
        if not spans:  # (most packets: the channel is busy a small fraction of the time)
            return []
        return [span for span in spans if span[1] > start_ns and span[0] < end_ns]


def survival_probability(duty: float, burst_s: float, bit_s: float, nbits: int) -> float:
    """P(no bit of an ``nbits``-bit packet changed by the occupancy process) (module docstring)."""
    if duty <= 0.0:
        return 1.0
    decay = math.exp(-bit_s / (burst_s * (1.0 - duty)))
    to_busy_from_idle = duty * (1.0 - decay)
    stay_busy = duty + (1.0 - duty) * decay
    # Row vector (idle, busy) after D at the first bit, then (P D) per further bit.
    idle, busy = 1.0 - duty, 0.5 * duty
    for _ in range(nbits - 1):
        idle, busy = (idle * (1.0 - to_busy_from_idle) + busy * (1.0 - stay_busy),
                      0.5 * (idle * to_busy_from_idle + busy * stay_busy))
    return idle + busy
