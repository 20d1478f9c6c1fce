"""Mean path loss between two antennas at the nRF24L01+'s carrier frequency.

Free space (Friis) up to a reference distance d0, then the log-distance law with exponent n
(timing-notes section 3.3): PL(d) = FSPL(d0) + 10 n log10(d / d0). With n = 2 this is free space
at every distance, the regime of a UAV a few metres up over open farmland at 100-200 m.
"""

from __future__ import annotations

import math

SPEED_OF_LIGHT_M_S = 299_792_458.0


def carrier_frequency_hz(rf_channel: int) -> float:
    """F0 = 2400 + RF_CH MHz (nRF24L01+ datasheet section 5, RF_CH register section 2.7)."""
    return (2400 + rf_channel) * 1e6


def wavelength_m(frequency_hz: float) -> float:
    return SPEED_OF_LIGHT_M_S / frequency_hz


def free_space_loss_db(distance_m: float, frequency_hz: float) -> float:
    """Friis free-space path loss 20 log10(4 pi d / lambda); 40.2 dB at 1 m and 2.44 GHz."""
    return 20.0 * math.log10(4.0 * math.pi * distance_m / wavelength_m(frequency_hz))


def path_loss_db(distance_m: float, frequency_hz: float, exponent: float,
                 reference_m: float) -> float:
    """Log-distance path loss with free space up to ``reference_m``."""
    if distance_m <= reference_m:
        return free_space_loss_db(distance_m, frequency_hz)
    return (free_space_loss_db(reference_m, frequency_hz)
            + 10.0 * exponent * math.log10(distance_m / reference_m))
