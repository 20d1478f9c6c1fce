"""ADXL345 output data: rates (adxl345.md 4.1) and the register encoding (adxl345.md 3).

Internally a sample is a signed count at the full-resolution scale (nominally 256 LSB/g, 13 bits
at +-16 g), offset registers already added. :class:`OutputFormat` turns such counts into the six
DATAX0..DATAZ1 bytes for one DATA_FORMAT / BW_RATE setting: range clipping, 10-bit scaling,
the 1600/3200 Hz LSB rule and justification.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass

from .adxl345_map import FULL_RES, JUSTIFY, RANGE_MASK

# ODR = 3200 / 2^(15 - code) Hz (section 4.1): period = 312.5 us * 2^(15 - code), exact in ns.
FASTEST_PERIOD_NS = 312_500
RATE_CODES = tuple(range(16))
NOMINAL_ODR_HZ = (0.10, 0.20, 0.39, 0.78, 1.56, 3.13, 6.25, 12.5, 25.0, 50.0, 100.0, 200.0,
                  400.0, 800.0, 1600.0, 3200.0)
# Sleep-mode sampling rates selected by POWER_CTL Wakeup (section 2.3): 8, 4, 2, 1 Hz.
WAKEUP_PERIOD_NS = (125_000_000, 250_000_000, 500_000_000, 1_000_000_000)
# Codes at which LOW_POWER has an effect (section 4.1: 12.5 Hz to 400 Hz).
LOW_POWER_CODES = range(0x7, 0xD)

NATIVE_MIN = -4096  # 13-bit native span (section 3.3)
NATIVE_MAX = 4095
NOMINAL_LSB_PER_G = 256.0
# OFSx: 15.6 mg/LSB = 4 full-resolution LSBs, independent of range (section 3.5).
OFFSET_COUNTS_PER_LSB = 4


def period_ns(code: int) -> int:
    """Output data period of BW_RATE rate ``code`` (section 4.1, exact)."""
    return FASTEST_PERIOD_NS << (15 - code)


def odr_hz(code: int) -> float:
    """Exact output data rate of rate ``code``: 3200 / 2^(15 - code) Hz."""
    return 3200.0 / (1 << (15 - code))


_PACK = struct.Struct("<HHH").pack


@dataclass(frozen=True)
class OutputFormat:
    """The data-register encoding of one DATA_FORMAT value at one rate code (section 3.8)."""

    full_res: bool
    range_code: int
    justify_left: bool
    lsb_zero: bool

    @classmethod
    def from_registers(cls, data_format: int, rate_code: int) -> OutputFormat:
        full_res = bool(data_format & FULL_RES)
        range_code = data_format & RANGE_MASK
        # Section 3.4: at 1600/3200 Hz the LSB is 0 in full resolution and in 10-bit +-2 g.
        lsb_zero = rate_code >= 0xE and (full_res or range_code == 0)
        return cls(full_res, range_code, bool(data_format & JUSTIFY), lsb_zero)

    @property
    def bits(self) -> int:
        """Significant bits n of the output word (section 3.1)."""
        return 10 + self.range_code if self.full_res else 10

    @property
    def shift(self) -> int:
        """Right shift from full-resolution counts to output codes (10-bit modes drop bits)."""
        return 0 if self.full_res else self.range_code

    @property
    def code_min(self) -> int:
        return -(1 << (self.bits - 1))

    @property
    def code_max(self) -> int:
        return (1 << (self.bits - 1)) - 1

    @property
    def g_per_code(self) -> float:
        """Nominal g per output code: 1/256 in full resolution, 2^range/256 in 10-bit modes."""
        return (1 << self.shift) / NOMINAL_LSB_PER_G

    @property
    def g_resolution(self) -> float:
        """Smallest step the output can show (two codes when the LSB is forced to 0)."""
        return self.g_per_code * (2 if self.lsb_zero else 1)

    def code(self, counts: int) -> int:
        """Output code (right-justified value) of full-resolution ``counts`` (section 3.8)."""
        c = counts >> self.shift  # 10-bit modes: arithmetic shift, i.e. floor
        lo, hi = self.code_min, self.code_max
        c = lo if c < lo else hi if c > hi else c
        return c & ~1 if self.lsb_zero else c

    def word(self, counts: int) -> int:
        """The 16-bit register word: right-justified and sign-extended, or left-justified."""
        c = self.code(counts)
        if self.justify_left:
            c <<= 16 - self.bits
        return c & 0xFFFF

    def encoder(self):
        """A fast ``(cx, cy, cz) -> bytes`` for this format (the six DATA bytes)."""
        shift = self.shift
        lo, hi = self.code_min, self.code_max
        keep = ~1 if self.lsb_zero else ~0
        left = 16 - self.bits if self.justify_left else 0

        def encode(cx: int, cy: int, cz: int) -> bytes:
            cx >>= shift
            cy >>= shift
            cz >>= shift
            cx = lo if cx < lo else hi if cx > hi else cx
            cy = lo if cy < lo else hi if cy > hi else cy
            cz = lo if cz < lo else hi if cz > hi else cz
            return _PACK(((cx & keep) << left) & 0xFFFF, ((cy & keep) << left) & 0xFFFF,
                         ((cz & keep) << left) & 0xFFFF)

        return encode

