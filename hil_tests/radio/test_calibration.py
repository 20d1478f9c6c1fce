"""Calibration to the paper's loss figures, and the statistics of the calibrated channel.

The paper's figures enter only as the calibration's targets (PAPER_TARGETS); the channel's loss
below comes out of its physics, over tens of thousands of CRC-checked packets.
"""

import math

import pytest

from drivers.telemetry import PAYLOAD_SIZE, pack_telemetry
from emulator.errors import ConfigError
from emulator.radio.calibration import (
    PAPER_LINK,
    PAPER_TARGETS,
    CalibrationTarget,
    LinkConfiguration,
    calibrate,
    packet_loss,
    rounded,
)
from emulator.radio.channel import ChannelModel

from .air_rig import link, send_and_count

PACKETS = 20_000
# 99.9 % two-sided normal quantile; packets are spaced 100 ms apart, ten coherence times and a
# hundred foreign-burst lengths, so they are independent trials.
Z = 3.29
SPACING_NS = 100_000_000


@pytest.fixture(scope="module")
def fitted():
    return calibrate()


def test_the_paper_configuration_is_the_firmwares_telemetry_packet():
    assert PAPER_LINK.payload_bytes == PAYLOAD_SIZE
    assert (PAPER_LINK.data_rate_bps, PAPER_LINK.address_bytes, PAPER_LINK.crc_bytes) == (
        250_000, 5, 2)
    # Datasheet section 4.4: T_OA = (8 (1 + AW + N + C) + 9) / R; 612 us for 10 bytes.
    assert (8 + PAPER_LINK.nbits) / PAPER_LINK.data_rate_bps == pytest.approx(612e-6)


def test_stored_defaults_are_the_calibration_result(fitted):
    defaults = ChannelModel()
    assert defaults.antenna_gain_dbi == rounded(fitted.model.antenna_gain_dbi)
    assert defaults.interference_duty == rounded(fitted.model.interference_duty)


def test_fitted_model_meets_its_targets_and_splits_the_loss(fitted):
    for target, fading in zip(PAPER_TARGETS, fitted.fading_loss, strict=True):
        assert packet_loss(fitted.model, PAPER_LINK, target.distance_m) == pytest.approx(
            target.loss, abs=1e-7)
        assert 1 - (1 - fitted.interference_loss) * (1 - fading) == pytest.approx(target.loss)
    # The rise with distance is fading; the floor is the same at both distances.
    assert fitted.fading_loss[0] < fitted.fading_loss[1]
    assert 0 < fitted.interference_loss < PAPER_TARGETS[0].loss


def test_rounded_defaults_still_meet_the_targets():
    for target in PAPER_TARGETS:
        assert packet_loss(ChannelModel(), PAPER_LINK, target.distance_m) == pytest.approx(
            target.loss, abs=2e-6)


@pytest.mark.parametrize("k_db", [-math.inf, 3.0, 10.0])
def test_calibration_holds_for_other_fixed_parameters(k_db):
    result = calibrate(base=ChannelModel(rician_k_db=k_db))
    for target in PAPER_TARGETS:
        assert packet_loss(result.model, PAPER_LINK, target.distance_m) == pytest.approx(
            target.loss, abs=1e-7)
    # Less line of sight needs more antenna gain for the same losses.
    if k_db < ChannelModel().rician_k_db:
        assert result.model.antenna_gain_dbi > ChannelModel().antenna_gain_dbi
    else:
        assert result.model.antenna_gain_dbi < ChannelModel().antenna_gain_dbi


def test_calibration_for_another_packet_length_moves_the_parameters():
    longer = calibrate(LinkConfiguration(payload_bytes=32))
    assert longer.model.antenna_gain_dbi > ChannelModel().antenna_gain_dbi
    assert longer.model.interference_duty < ChannelModel().interference_duty


@pytest.mark.parametrize("targets", [
    (PAPER_TARGETS[1], PAPER_TARGETS[0]),
    (PAPER_TARGETS[0],),
    (CalibrationTarget(100.0, 0.007, "x"), CalibrationTarget(200.0, 0.007, "x")),
    (CalibrationTarget(100.0, 0.0, "x"), CalibrationTarget(200.0, 0.019, "x")),
])
def test_impossible_targets_are_refused(targets):
    with pytest.raises(ConfigError, match="targets"):
        calibrate(targets=targets)


def _telemetry_payloads(count):
    return [pack_telemetry(i, 1.5 * math.sin(i / 50), -2.0, 179.5 - i % 7, 0x20)
            for i in range(count)]


@pytest.mark.parametrize("target", PAPER_TARGETS, ids=lambda t: f"{t.distance_m:.0f}m")
def test_simulated_loss_matches_the_paper_within_its_confidence_interval(target):
    channel, uav, ground = link(target.distance_m, seed=2015)
    ok = send_and_count(channel, uav, ground, _telemetry_payloads(PACKETS), SPACING_NS)
    lost = PACKETS - ok
    sigma = math.sqrt(PACKETS * target.loss * (1 - target.loss))
    assert abs(lost - PACKETS * target.loss) <= Z * sigma
    # Every lost packet was delivered, with errors the CRC caught.
    assert channel.stats.deliveries == PACKETS and channel.stats.corrupted >= lost


@pytest.mark.parametrize("distance_m", [300.0, 400.0])
def test_per_packet_channel_agrees_with_the_analytic_loss_beyond_the_targets(distance_m):
    expected = packet_loss(ChannelModel(), PAPER_LINK, distance_m)
    packets = 10_000
    channel, uav, ground = link(distance_m, seed=77)
    lost = packets - send_and_count(channel, uav, ground, _telemetry_payloads(packets),
                                    SPACING_NS)
    assert abs(lost - packets * expected) <= Z * math.sqrt(packets * expected * (1 - expected))
