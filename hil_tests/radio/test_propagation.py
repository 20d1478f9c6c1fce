"""Mean path loss and the receiver's BER curve against timing-notes section 3 and the datasheet."""

import math

import numpy as np
import pytest

from emulator.radio.channel import DATASHEET_SENSITIVITY_DBM, ChannelModel
from emulator.radio.propagation import (
    carrier_frequency_hz,
    free_space_loss_db,
    path_loss_db,
    wavelength_m,
)
from emulator.radio.receiver import bit_error_rate, packet_success

F_2440 = carrier_frequency_hz(40)


def test_carrier_is_2400_plus_rf_ch_megahertz():
    # Datasheet section 5: F0 = 2400 + RF_CH MHz.
    assert carrier_frequency_hz(0) == 2.400e9
    assert carrier_frequency_hz(125) == 2.525e9
    assert wavelength_m(F_2440) == pytest.approx(0.1229, abs=1e-4)


@pytest.mark.parametrize(("distance_m", "loss_db"),
                         [(1, 40.2), (50, 74.2), (100, 80.2), (200, 86.2), (300, 89.7),
                          (400, 92.2)])
def test_free_space_loss_matches_the_timing_notes_table(distance_m, loss_db):
    # Timing-notes section 3.3, FSPL at 2.44 GHz.
    assert free_space_loss_db(distance_m, F_2440) == pytest.approx(loss_db, abs=0.05)


def test_log_distance_law_beyond_the_reference_distance():
    assert path_loss_db(100, F_2440, 2.0, 1.0) == pytest.approx(free_space_loss_db(100, F_2440))
    assert path_loss_db(100, F_2440, 3.0, 1.0) == pytest.approx(
        free_space_loss_db(1, F_2440) + 60.0)
    # Inside the reference distance the loss is that of free space.
    assert path_loss_db(0.5, F_2440, 3.5, 1.0) == pytest.approx(free_space_loss_db(0.5, F_2440))


def test_mean_power_adds_transmit_power_and_both_antenna_gains():
    model = ChannelModel(antenna_gain_dbi=2.0)
    assert model.mean_rx_power_dbm(-6.0, 100.0, 40) == pytest.approx(
        -6.0 + 4.0 - free_space_loss_db(100, F_2440))


@pytest.mark.parametrize("rate", sorted(DATASHEET_SENSITIVITY_DBM))
def test_ber_is_one_in_a_thousand_at_the_datasheet_sensitivity(rate):
    # Datasheet section 5: sensitivity figures are at 0.1 % BER.
    model = ChannelModel()
    assert model.bit_error_rate(DATASHEET_SENSITIVITY_DBM[rate], rate) == pytest.approx(1e-3)


def test_ber_falls_with_power_and_tends_to_a_coin_toss():
    powers = np.linspace(-130.0, -80.0, 200)
    ber = bit_error_rate(powers, -94.0, 1e-3)
    assert np.all(np.diff(ber) < 0)
    assert ber[0] == pytest.approx(0.5, abs=1e-3)
    assert bit_error_rate(-80.0, -94.0, 1e-3) < 1e-30


def test_ber_is_non_coherent_fsk_in_eb_n0():
    # BER = 1/2 exp(-gamma/2); at the sensitivity gamma = 2 ln 500 = 10.9 dB (timing notes 3.4).
    gamma_s = 2.0 * math.log(500.0)
    assert 10.0 * math.log10(gamma_s) == pytest.approx(10.9, abs=0.05)
    for excess_db in (-3.0, 0.0, 2.0):
        gamma = gamma_s * 10.0 ** (excess_db / 10.0)
        assert bit_error_rate(-94.0 + excess_db, -94.0, 1e-3) == pytest.approx(
            0.5 * math.exp(-gamma / 2.0))


def _power_for_per(per: float, nbits: int) -> float:
    lo, hi = -110.0, -80.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if 1.0 - packet_success(bit_error_rate(mid, -94.0, 1e-3), nbits) > per:
            lo = mid
        else:
            hi = mid
    return mid


def test_packet_error_cliff_of_a_32_byte_packet():
    # Timing-notes section 3.4, 32 B at 250 kbps (N = 321): PER 99 % at -96.4 dBm, 50 % at
    # -94.6, 1 % at -92.1, 0.1 % at -91.2: a cliff of about 4.4 dB.
    nbits = 8 * (5 + 32 + 2) + 9
    assert _power_for_per(0.99, nbits) == pytest.approx(-96.4, abs=0.15)
    assert _power_for_per(0.50, nbits) == pytest.approx(-94.6, abs=0.15)
    assert _power_for_per(0.01, nbits) == pytest.approx(-92.1, abs=0.15)
    assert _power_for_per(0.001, nbits) == pytest.approx(-91.2, abs=0.15)
