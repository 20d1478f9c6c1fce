"""Bit error rate of the nRF24L01+ receiver as a function of received power.

The GFSK at 250 kbps has a modulation index h = 2 x 160 kHz / 250 kbps = 1.28 (datasheet
section 5), close to orthogonal FSK, so the curve is that of non-coherent orthogonal FSK
(timing-notes section 3.4): BER = 1/2 exp(-gamma / 2), gamma = Eb/N0. Eb/N0 is proportional to
the received power, and the datasheet's sensitivity (the power at which BER = 0.1 %) fixes the
constant, which folds in the noise figure and the implementation loss of each data rate:

    gamma(P) = gamma_s 10^((P - S) / 10),  gamma_s = 2 ln(1 / (2 BER_s))
    BER(P)   = 1/2 (2 BER_s) ^ (10^((P - S) / 10))

The same curve shape is used at 1 and 2 Mbps (h = 0.32, not orthogonal; the anchor at each
rate's own sensitivity keeps the power scale right). The functions use arithmetic operators
only, so they take floats on the per-packet path and numpy arrays in the calibration.
"""

from __future__ import annotations

from typing import TypeVar

Number = TypeVar("Number")


def bit_error_rate(rx_power_dbm: Number, sensitivity_dbm: float,
                   sensitivity_ber: float) -> Number:
    """BER at ``rx_power_dbm``, for BER ``sensitivity_ber`` at ``sensitivity_dbm``."""
    return 0.5 * (2.0 * sensitivity_ber) ** (10.0 ** ((rx_power_dbm - sensitivity_dbm) / 10.0))


def packet_success(ber: Number, nbits: int) -> Number:
    """Probability that ``nbits`` independent bits all arrive right: (1 - BER)^N."""
    return (1.0 - ber) ** nbits
