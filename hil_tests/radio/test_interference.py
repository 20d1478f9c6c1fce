"""Foreign occupancy of the band: the on/off process, its survival formula, and its effect on
packets carried by the channel."""

import itertools
import math

import numpy as np
import pytest

from emulator.radio.draws import UniformDraws
from emulator.radio.interference import OccupancyProcess, survival_probability

from .air_rig import link, send_and_count


def _process(duty: float, burst_ns: float, seed: int = 2) -> OccupancyProcess:
    return OccupancyProcess(duty, burst_ns, UniformDraws(np.random.SeedSequence(seed)))


def test_busy_fraction_and_burst_length_are_the_parameters():
    duty, burst_ns, horizon_ns = 0.2, 1e6, 20e9
    spans = _process(duty, burst_ns).busy_spans(0.0, horizon_ns, 0.0)
    lengths = np.array([min(e, horizon_ns) - max(s, 0.0) for s, e in spans])
    assert lengths.sum() / horizon_ns == pytest.approx(duty, rel=0.03)
    assert lengths.mean() == pytest.approx(burst_ns, rel=0.03)


def test_spans_are_disjoint_ordered_and_forgotten_only_when_asked():
    process = _process(0.3, 2e5)
    spans = process.busy_spans(0.0, 1e8, 0.0)
    assert all(a[1] < b[0] for a, b in itertools.pairwise(spans))
    assert process.busy_spans(0.0, 1e8, 0.0) == spans
    later = process.busy_spans(5e7, 1e8, 5e7)
    assert later == [s for s in spans if s[1] > 5e7]


def test_no_duty_no_bursts():
    assert _process(0.0, 1e6).busy_spans(0.0, 1e12, 0.0) == []
    assert survival_probability(0.0, 1e-3, 4e-6, 145) == 1.0


def test_survival_falls_with_duty_and_packet_length():
    assert (survival_probability(0.01, 1e-3, 4e-6, 73)
            > survival_probability(0.01, 1e-3, 4e-6, 145)
            > survival_probability(0.01, 1e-3, 4e-6, 321)
            > survival_probability(0.02, 1e-3, 4e-6, 321))


def test_survival_limits():
    # A burst far longer than the packet: hit iff busy at the first bit, or it starts later.
    duty, burst_s, bit_s, nbits = 0.01, 1.0, 4e-6, 145
    packet_s = (nbits - 1) * bit_s
    hit = duty + (1 - duty) * (1 - math.exp(-packet_s * duty / (burst_s * (1 - duty))))
    assert survival_probability(duty, burst_s, bit_s, nbits) == pytest.approx(1 - hit, rel=1e-6)
    # One bit: busy with probability u, and then a coin toss.
    assert survival_probability(0.2, 1e-3, 4e-6, 1) == pytest.approx(0.9)


def test_channel_interference_loss_matches_the_survival_formula():
    # At 1 m thermal noise never flips a bit: every loss is a foreign burst.
    duty, packets = 0.05, 6000
    channel, uav, ground = link(1.0, seed=4, interference_duty=duty)
    payload = bytes(10)
    ok = send_and_count(channel, uav, ground, [payload] * packets, spacing_ns=20_000_000)
    expected = 1.0 - survival_probability(duty, channel.model.interference_burst_s, 4e-6, 145)
    sigma = math.sqrt(expected * (1 - expected) / packets)
    assert 1 - ok / packets == pytest.approx(expected, abs=3.3 * sigma)
    assert channel.stats.interference_hits >= packets - ok


def test_a_long_silence_is_skipped_with_the_right_state_after_it():
    # 1 us bursts half the time, queried once a second: generating every burst of the 4000 s
    # would take 2e9 steps.
    duty, burst_ns, gap_ns = 0.5, 1_000.0, 1e9
    process = _process(duty, burst_ns, seed=8)
    busy = 0
    checks = 4000
    for k in range(1, checks + 1):
        t = k * gap_ns
        busy += bool(process.busy_spans(t, t + 1.0, t))
    p = duty + (1 - duty) * (1 - math.exp(-1.0 / (burst_ns * duty)))
    assert busy / checks == pytest.approx(p, abs=3.3 * math.sqrt(p * (1 - p) / checks))
