"""Calibration of :class:`~.channel.ChannelModel` to the paper's packet-loss figures.

Targets (inputs, not outputs): Peng et al. 2015 report a packet loss below 0.7 % at 100 m and
below 1.9 % at 200 m, at 250 kbps with address and CRC checking on. The figures are per-packet
losses of the raw link (timing-notes section 3.6: ten retransmissions of 1.2 ms each would not
fit the 10 ms frame), so the configuration is: 250 kbps, 5-byte address, 2-byte CRC (the driver
family the firmware follows uses 16 bits; a 1-byte CRC would let 1 in 256 corrupted packets
through to the PC), the firmware's telemetry payload, Enhanced ShockBurst framing with the 9-bit
control field, no retransmission, 0 dBm.

The model's loss for an N-bit packet at distance d is

    loss(d) = 1 - S_int(u) S_fade(d; G)

S_int: survival of the foreign occupancy (:func:`.interference.survival_probability`), the
same at every distance; S_fade: E over the Rician gain g of (1 - BER(P(d) + 10 log10 g))^N,
with P(d) the mean received power, which contains the antenna gain G of each end. Two targets
fix the two free parameters; everything else (K, path-loss exponent, sensitivity, burst length)
keeps its physical value. Procedure:

1. G solves S_fade(d1; G) (1 - L2) = S_fade(d2; G) (1 - L1): the rise of the loss between the
   two distances comes from fading alone, the floor cancels.
2. u solves S_int(u) = (1 - L1) / S_fade(d1; G).

The per-packet channel (:class:`~.channel.RadioChannel`) runs the same functions; the tests
check that its simulated loss over tens of thousands of CRC-checked packets meets the targets.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from ..errors import ConfigError
from .channel import ChannelModel
from .fading import expect_over_fading
from .interference import survival_probability
from .receiver import packet_success


@dataclass(frozen=True)
class LinkConfiguration:
    """What the loss of a packet depends on besides the channel: its length, rate, channel."""

    payload_bytes: int
    data_rate_bps: int = 250_000
    address_bytes: int = 5
    crc_bytes: int = 2
    with_control_field: bool = True
    rf_channel: int = 40
    tx_power_dbm: float = 0.0

    @property
    def nbits(self) -> int:
        """Bits after the preamble: address, 9-bit control field, payload, CRC (datasheet 4.1)."""
        pcf = 9 if self.with_control_field else 0
        return 8 * (self.address_bytes + self.payload_bytes + self.crc_bytes) + pcf

    @property
    def bit_s(self) -> float:
        return 1.0 / self.data_rate_bps


# The firmware's telemetry payload (drivers/telemetry.py, PAYLOAD_SIZE; a test keeps them equal).
PAPER_LINK = LinkConfiguration(payload_bytes=10)


@dataclass(frozen=True)
class CalibrationTarget:
    """A measured per-packet loss at a distance: an input of the calibration."""

    distance_m: float
    loss: float
    source: str


PAPER_TARGETS = (
    CalibrationTarget(100.0, 0.007, "Peng et al. 2015, section 4: loss < 0.7 % at 100 m"),
    CalibrationTarget(200.0, 0.019, "Peng et al. 2015, section 4: loss < 1.9 % at 200 m"),
)


def fading_survival(model: ChannelModel, link: LinkConfiguration, distance_m: float) -> float:
    """S_fade: probability that thermal noise leaves all bits right, averaged over the fade."""
    mean_dbm = model.mean_rx_power_dbm(link.tx_power_dbm, distance_m, link.rf_channel)

    def success(g: np.ndarray) -> np.ndarray:
        ber = model.bit_error_rate(mean_dbm + 10.0 * np.log10(g), link.data_rate_bps)
        return packet_success(ber, link.nbits)

    return expect_over_fading(success, model.rician_k_db)


def interference_survival(model: ChannelModel, link: LinkConfiguration) -> float:
    """S_int: probability that no bit is sampled during a foreign burst and changed by it."""
    return survival_probability(model.interference_duty, model.interference_burst_s,
                                link.bit_s, link.nbits)


def packet_loss(model: ChannelModel, link: LinkConfiguration, distance_m: float) -> float:
    """Expected per-packet loss (no retransmission) of ``link`` at ``distance_m``."""
    return 1.0 - interference_survival(model, link) * fading_survival(model, link, distance_m)


@dataclass(frozen=True)
class Calibration:
    """The fitted model and how its loss splits at each target distance."""

    model: ChannelModel
    link: LinkConfiguration
    targets: tuple[CalibrationTarget, ...]
    interference_loss: float
    fading_loss: tuple[float, ...]


def _bisect(func, lo: float, hi: float, iterations: int = 80) -> float:
    """Root of ``func`` between ``lo`` and ``hi`` (func(lo) and func(hi) of opposite sign)."""
    f_lo = func(lo)
    for _ in range(iterations):
        mid = 0.5 * (lo + hi)
        f_mid = func(mid)
        if (f_mid > 0.0) == (f_lo > 0.0):
            lo, f_lo = mid, f_mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def _check_targets(targets: tuple[CalibrationTarget, ...]) -> None:
    near, far = targets if len(targets) == 2 else (None, None)
    if near is None or not (0.0 < near.distance_m < far.distance_m
                            and 0.0 < near.loss < far.loss < 1.0):
        raise ConfigError("targets", targets, "two targets at increasing distances with losses "
                          "rising between 0 and 1")


def calibrate(link: LinkConfiguration = PAPER_LINK,
              targets: tuple[CalibrationTarget, ...] = PAPER_TARGETS,
              base: ChannelModel | None = None) -> Calibration:
    """Fit ``antenna_gain_dbi`` and ``interference_duty`` of ``base`` to ``targets``."""
    _check_targets(targets)
    base = base or ChannelModel()
    near, far = targets

    def with_gain(gain_dbi: float) -> ChannelModel:
        return replace(base, antenna_gain_dbi=gain_dbi, interference_duty=0.0)

    def mismatch(gain_dbi: float) -> float:
        model = with_gain(gain_dbi)
        return (fading_survival(model, link, near.distance_m) * (1.0 - far.loss)
                - fading_survival(model, link, far.distance_m) * (1.0 - near.loss))

    # With ample gain only the floor is left (mismatch < 0); scan down to the first sign change.
    high = 40.0
    if mismatch(high) >= 0.0:
        raise ConfigError("targets", targets, "a rise of loss with distance that fading can give")
    step = 0.5
    low = high - step
    while mismatch(low) < 0.0:
        low -= step
        if low < -30.0:
            raise ConfigError("targets", targets,
                              "losses reachable with an antenna gain from -30 to 40 dBi")
    gain = _bisect(mismatch, low, low + step)
    fading_model = with_gain(gain)
    near_fading = 1.0 - fading_survival(fading_model, link, near.distance_m)
    floor_survival = (1.0 - near.loss) / (1.0 - near_fading)

    def duty_mismatch(duty: float) -> float:
        return survival_probability(duty, base.interference_burst_s, link.bit_s,
                                    link.nbits) - floor_survival

    duty = _bisect(duty_mismatch, 0.0, 0.99)
    model = replace(base, antenna_gain_dbi=gain, interference_duty=duty)
    far_fading = 1.0 - fading_survival(model, link, far.distance_m)
    return Calibration(model, link, tuple(targets), 1.0 - floor_survival,
                       (near_fading, far_fading))


def rounded(value: float, digits: int = 4) -> float:
    """``value`` to ``digits`` significant digits, as the fitted defaults are stored."""
    if value == 0.0:
        return 0.0
    return round(value, digits - 1 - math.floor(math.log10(abs(value))))
