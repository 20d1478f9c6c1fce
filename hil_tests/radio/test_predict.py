"""Predictions with retransmissions: the exchange simulation against closed forms."""

import math

import pytest

from emulator.radio.calibration import PAPER_LINK, packet_loss
from emulator.radio.channel import ChannelModel
from emulator.radio.predict import (
    ack_link,
    on_air_ns,
    raw_loss,
    raw_loss_markdown,
    simulate_retries,
)

Z = 3.29


def test_time_on_air_of_the_telemetry_packet_and_its_ack():
    # Datasheet section 4.4: 12-byte payload 676 us, so 10 bytes 612 us; empty ACK 292 us.
    assert on_air_ns(PAPER_LINK) == 612_000
    assert on_air_ns(ack_link(PAPER_LINK)) == 292_000


def test_raw_loss_rows_add_up():
    row = raw_loss(ChannelModel(), PAPER_LINK, 250.0)
    assert 1 - (1 - row.fading_loss) * (1 - row.interference_loss) == pytest.approx(row.loss)
    assert row.ack_loss < row.loss  # shorter packet, fewer bits to lose and to be hit
    assert raw_loss_markdown(ChannelModel()).count("\n") == 11


def test_without_retries_the_undelivered_share_is_the_raw_loss():
    packets = 20_000
    stats = simulate_retries(ChannelModel(), PAPER_LINK, 200.0, packets, seed=5)
    expected = packet_loss(ChannelModel(), PAPER_LINK, 200.0)
    sigma = math.sqrt(expected * (1 - expected) / packets)
    assert stats.undelivered(0) == pytest.approx(expected, abs=Z * sigma)
    # With auto-ACK, MAX_RT also counts the packets that arrived but whose ACK did not.
    assert stats.max_rt(0) > stats.undelivered(0)


def test_independent_tries_fail_together_as_the_product_says():
    # No foreign bursts and an infinite speed: every packet and ACK fades independently, so
    # an exchange fails with q = 1 - (1 - L_data)(1 - L_ack) and all of 1 + R tries with q^(1+R).
    model = ChannelModel(interference_duty=0.0, relative_speed_m_s=math.inf)
    q = 1 - (1 - packet_loss(model, PAPER_LINK, 400.0)) * (
        1 - packet_loss(model, ack_link(PAPER_LINK), 400.0))
    packets = 12_000
    stats = simulate_retries(model, PAPER_LINK, 400.0, packets, seed=6)
    for retries in (0, 1, 2):
        p = q ** (retries + 1)
        assert stats.max_rt(retries) == pytest.approx(p, abs=Z * math.sqrt(p * (1 - p) / packets))


def test_correlated_fades_make_retries_worth_less():
    stats = simulate_retries(ChannelModel(), PAPER_LINK, 300.0, 12_000, seed=7)
    first = stats.max_rt(0)
    assert stats.max_rt(1) > 5 * first ** 2
    assert stats.max_rt(15) < stats.max_rt(3) < stats.max_rt(1) < first
    assert stats.undelivered(3) <= stats.max_rt(3)
    tries = [stats.mean_tries(r) for r in (0, 1, 3, 15)]
    assert tries[0] == 1.0 and tries == sorted(tries)
    assert stats.first_ack_loss < packet_loss(ChannelModel(), ack_link(PAPER_LINK), 300.0)
