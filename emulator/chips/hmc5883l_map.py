"""The HMC5883L's register map and datasheet tables, as data.

Section references (``§``) are to ``datasheets/hmc5883l.md`` (Honeywell HMC5883L, Rev E). The
chip model (:mod:`emulator.chips.hmc5883l`), its docs table and its property tests all read these
declarations; nothing here has behaviour.
"""

from __future__ import annotations

from ..regmap import Access, Register, RegisterMap

ADDRESS = 0x1E  # 7-bit, fixed: no address pins (§0)
IDENTIFICATION = b"H43"  # IRA, IRB, IRC (§1.1)

CRA, CRB, MR = 0x00, 0x01, 0x02
DATA_FIRST, DATA_LAST = 0x03, 0x08  # X MSB .. Y LSB, in the order X, Z, Y (§2.4)
SR = 0x09
IRA, IRC = 0x0A, 0x0C

REGISTERS = (
    Register(CRA, "CRA", 0x10, Access.RW, writable=0x7F, section="§2.1",
             description="b6:5 MA averaging, b4:2 DO output rate, b1:0 MS bias mode"),
    Register(CRB, "CRB", 0x20, Access.RW, writable=0xE0, section="§2.2",
             description="b7:5 GN gain; b4:0 must be 0"),
    Register(MR, "MR", 0x01, Access.RW, writable=0x83, section="§2.3",
             description="b7 HS, b1:0 MD operating mode"),
    Register(0x03, "DXRA", 0x00, Access.RO, section="§2.4", description="X MSB"),
    Register(0x04, "DXRB", 0x00, Access.RO, section="§2.4", description="X LSB"),
    Register(0x05, "DZRA", 0x00, Access.RO, section="§2.4", description="Z MSB"),
    Register(0x06, "DZRB", 0x00, Access.RO, section="§2.4", description="Z LSB"),
    Register(0x07, "DYRA", 0x00, Access.RO, section="§2.4", description="Y MSB"),
    Register(0x08, "DYRB", 0x00, Access.RO, section="§2.4", description="Y LSB"),
    Register(SR, "SR", 0x00, Access.RO, section="§2.5", description="b1 LOCK, b0 RDY"),
    Register(0x0A, "IRA", IDENTIFICATION[0], Access.RO, section="§1.1", description="'H'"),
    Register(0x0B, "IRB", IDENTIFICATION[1], Access.RO, section="§1.1", description="'4'"),
    Register(0x0C, "IRC", IDENTIFICATION[2], Access.RO, section="§1.1", description="'3'"),
)

# 0x0D-0xFF are invalid: reads give 0x00, writes are ignored (§2).
HMC5883L_MAP = RegisterMap("HMC5883L", REGISTERS, size=256, reserved_value=0x00)

# -- configuration fields -------------------------------------------------------------------------
AVERAGES = (1, 2, 4, 8)  # CRA MA (§2.1)
# CRA DO -> continuous output rate in Hz (§2.1); code 7 is reserved on this part.
RATES_HZ = (0.75, 1.5, 3.0, 7.5, 15.0, 30.0, 75.0)
RESERVED_RATE_CODE = 7
MS_NORMAL, MS_POSITIVE_BIAS, MS_NEGATIVE_BIAS, MS_RESERVED = 0, 1, 2, 3  # CRA MS (§2.1)
MD_CONTINUOUS, MD_SINGLE = 0, 1  # MR MD; 2 and 3 are idle (§2.3)

# CRB GN -> gain in LSB/gauss (§2.2) and the datasheet's recommended field range.
GAINS_LSB_PER_GAUSS = (1370, 1090, 820, 660, 440, 390, 330, 230)
RECOMMENDED_RANGE_GAUSS = (0.88, 1.3, 1.9, 2.5, 4.0, 4.7, 5.6, 8.1)

# -- output encoding (§0, §2.4) -------------------------------------------------------------------
ADC_MIN, ADC_MAX = -2048, 2047
OVERFLOW_CODE = -4096

# -- noise: 1 sigma of 100 readings in milligauss, read from the datasheet graphs (§3.1) ---------
# Rows: 1, 2, 4, 8 samples averaged; columns: GN 0..7.
NOISE_MILLIGAUSS = (
    (2.11, 2.20, 2.30, 2.39, 2.50, 2.60, 2.71, 2.82),
    (1.68, 1.73, 1.81, 1.88, 1.94, 2.02, 2.09, 2.17),
    (1.36, 1.43, 1.51, 1.58, 1.66, 1.73, 1.83, 1.92),
    (1.06, 1.10, 1.17, 1.23, 1.28, 1.36, 1.42, 1.49),
)

# -- tolerances (§3.1) ----------------------------------------------------------------------------
GAIN_TOLERANCE = 0.05  # +-5 % for every gain setting
LINEARITY_FS = 0.001  # 0.1 % FS over a +-2.0 G input
LINEARITY_SPAN_GAUSS = 2.0
HYSTERESIS = 25e-6  # +-25 ppm over a +-2.0 G input
CROSS_AXIS = 0.002  # +-0.2 % FS/G
TEMPCO_PER_C = -0.003  # sensitivity, -0.3 %/degC, uncompensated
REFERENCE_TEMPERATURE_C = 25.0

# -- self-test (§4) -------------------------------------------------------------------------------
SELF_TEST_FIELD_GAUSS = (1.16, 1.16, 1.08)  # X, Y, Z bias-strap field
SELF_TEST_LIMITS_COUNTS = (243, 575)  # at the reference gain below, positive bias
SELF_TEST_REFERENCE_GAIN = 390  # GN = 5; other gains scale the limits by gain / 390

# -- timing (§1.4, §3.3) --------------------------------------------------------------------------
MEASUREMENT_NS = 6_000_000  # command to data ready, single measurement
UPDATE_WINDOW_NS = 250_000  # RDY low / DRDY low while the data registers are written
I2C_READY_NS = 200_000  # power-on to ready for IIC
ANALOG_READY_NS = 50_000_000  # power-on to analog ready for measurements
