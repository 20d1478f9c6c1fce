"""L3G4200D register map and datasheet tables, as data (datasheets/l3g4200d.md).

Everything the model, the docs' coverage table and the property tests need to know about the
register interface lives here: every declared register with its reset value, access and writable
bits (section 3), the bit fields, and the operating tables of section 5 (ODR and LPF2 cut-off,
HPF cut-off, full scale, zero-rate level, self-test change). Undeclared addresses (0x00-0x0E,
0x10-0x1F, 0x39-0x7F) are reserved: they read 0x00 and writes to them are ignored and reported
(section 3, last row; section 9 item 14).
"""

from __future__ import annotations

from ..regmap import Access, Register, RegisterMap

DS = "l3g4200d.md"

WHO_AM_I_VALUE = 0xD3  # section 1
I2C_ADDRESSES = (0x68, 0x69)  # section 2.1: SDO/SA0 low, high

WHO_AM_I = 0x0F
CTRL_REG1 = 0x20
CTRL_REG2 = 0x21
CTRL_REG3 = 0x22
CTRL_REG4 = 0x23
CTRL_REG5 = 0x24
REFERENCE = 0x25
OUT_TEMP = 0x26
STATUS_REG = 0x27
OUT_X_L = 0x28
OUT_Z_H = 0x2D
FIFO_CTRL_REG = 0x2E
FIFO_SRC_REG = 0x2F
INT1_CFG = 0x30
INT1_SRC = 0x31
INT1_TSH_XH = 0x32
INT1_DURATION = 0x38

REGISTERS = (
    Register(WHO_AM_I, "WHO_AM_I", WHO_AM_I_VALUE, Access.RO, section=f"{DS} §1, §3",
             description="device identification, 0xD3"),
    Register(CTRL_REG1, "CTRL_REG1", 0x07, section=f"{DS} §3.1, §5.1, §5.2",
             description="DR1:0 BW1:0 PD Zen Yen Xen (power-down, all axes enabled)"),
    Register(CTRL_REG2, "CTRL_REG2", 0x00, section=f"{DS} §3.2, §5.7, §5.8",
             description="HPM1:0 HPCF3:0 (bits 7:6 must be 0)"),
    Register(CTRL_REG3, "CTRL_REG3", 0x00, section=f"{DS} §3.3, §7",
             description="I1_Int1 I1_Boot H_Lactive PP_OD I2_DRDY I2_WTM I2_ORun I2_Empty"),
    Register(CTRL_REG4, "CTRL_REG4", 0x00, section=f"{DS} §3.4, §5.3-5.5",
             description="BDU BLE FS1:0 - ST1:0 SIM (bit 3 must be 0)"),
    Register(CTRL_REG5, "CTRL_REG5", 0x00, section=f"{DS} §3.5, §5.10",
             description="BOOT FIFO_EN - HPen INT1_Sel1:0 Out_Sel1:0 (BOOT self-clears)"),
    Register(REFERENCE, "REFERENCE", 0x00, section=f"{DS} §3.6, §5.9",
             description="HPF reference; a read resets the HPF when HPM = 00"),
    Register(OUT_TEMP, "OUT_TEMP", 0x00, Access.RO, section=f"{DS} §3.7",
             description="temperature, int8, -1 LSB/degC, 1 Hz refresh"),
    Register(STATUS_REG, "STATUS_REG", 0x00, Access.RO, section=f"{DS} §3.8",
             description="ZYXOR ZOR YOR XOR ZYXDA ZDA YDA XDA"),
    Register(0x28, "OUT_X_L", 0x00, Access.RO, section=f"{DS} §3.9, §5.3"),
    Register(0x29, "OUT_X_H", 0x00, Access.RO, section=f"{DS} §3.9, §5.3"),
    Register(0x2A, "OUT_Y_L", 0x00, Access.RO, section=f"{DS} §3.9, §5.3"),
    Register(0x2B, "OUT_Y_H", 0x00, Access.RO, section=f"{DS} §3.9, §5.3"),
    Register(0x2C, "OUT_Z_L", 0x00, Access.RO, section=f"{DS} §3.9, §5.3"),
    Register(0x2D, "OUT_Z_H", 0x00, Access.RO, section=f"{DS} §3.9, §5.3, §6.2",
             description="in FIFO modes a read of 0x2D pops the FIFO"),
    Register(FIFO_CTRL_REG, "FIFO_CTRL_REG", 0x00, section=f"{DS} §3.10, §6",
             description="FM2:0 WTM4:0"),
    Register(FIFO_SRC_REG, "FIFO_SRC_REG", 0x20, Access.RO, section=f"{DS} §3.11, §6.3",
             description="WTM OVRN EMPTY FSS4:0"),
    Register(INT1_CFG, "INT1_CFG", 0x00, section=f"{DS} §3.12, §7",
             description="AND/OR LIR ZHIE ZLIE YHIE YLIE XHIE XLIE"),
    Register(INT1_SRC, "INT1_SRC", 0x00, Access.RO, section=f"{DS} §3.13, §7",
             description="IA ZH ZL YH YL XH XL; a read releases a latched request"),
    Register(0x32, "INT1_TSH_XH", 0x00, section=f"{DS} §3.14", description="THSX14:8"),
    Register(0x33, "INT1_TSH_XL", 0x00, section=f"{DS} §3.14", description="THSX7:0"),
    Register(0x34, "INT1_TSH_YH", 0x00, section=f"{DS} §3.14", description="THSY14:8"),
    Register(0x35, "INT1_TSH_YL", 0x00, section=f"{DS} §3.14", description="THSY7:0"),
    Register(0x36, "INT1_TSH_ZH", 0x00, section=f"{DS} §3.14", description="THSZ14:8"),
    Register(0x37, "INT1_TSH_ZL", 0x00, section=f"{DS} §3.14", description="THSZ7:0"),
    Register(INT1_DURATION, "INT1_DURATION", 0x00, section=f"{DS} §3.15",
             description="WAIT D6:0"),
)

# IIC sub-addresses are 7 bits (section 2.1); SPI reaches the lower half (6-bit address, 2.2).
REGISTER_MAP = RegisterMap("L3G4200D", REGISTERS, size=0x80, reserved_value=0x00)

# Bits that the datasheet asks to be written 0 (section 3.2, 3.4, 3.5).
MUST_BE_ZERO = {CTRL_REG2: 0xC0, CTRL_REG4: 0x08, CTRL_REG5: 0x20}

# -- CTRL_REG1 (section 3.1, 5.1) -----------------------------------------------------------------
PD = 0x08
ODR_HZ = (100, 200, 400, 800)
# LPF2 cut-off in Hz by [DR][BW] (section 5.1).
LPF2_CUTOFF_HZ = (
    (12.5, 25.0, 25.0, 25.0),
    (12.5, 25.0, 50.0, 70.0),
    (20.0, 25.0, 50.0, 110.0),
    (30.0, 35.0, 50.0, 110.0),
)
# LPF1 is not documented for this part (section 5.1, [C/I]); ST AN4505's figures for a similar gyro.
LPF1_CUTOFF_HZ = (32.0, 54.0, 78.0, 93.0)
# Axis-enable bit order (section 3.1 [C]): the axis named at bit 0, 1, 2.
AXIS_BIT_ORDERS = ("xyz", "yxz", "zyx")

# -- CTRL_REG2 (section 3.2, 5.7, 5.8) ------------------------------------------------------------
HPM_NORMAL_RESET, HPM_REFERENCE, HPM_NORMAL, HPM_AUTORESET = 0, 1, 2, 3
# HPF cut-off in Hz by [HPCF][DR] (section 5.8); HPCF 1010-1111 are undefined.
HPF_CUTOFF_HZ = (
    (8.0, 15.0, 30.0, 56.0),
    (4.0, 8.0, 15.0, 30.0),
    (2.0, 4.0, 8.0, 15.0),
    (1.0, 2.0, 4.0, 8.0),
    (0.5, 1.0, 2.0, 4.0),
    (0.2, 0.5, 1.0, 2.0),
    (0.1, 0.2, 0.5, 1.0),
    (0.05, 0.1, 0.2, 0.5),
    (0.02, 0.05, 0.1, 0.2),
    (0.01, 0.02, 0.05, 0.1),
)

# -- CTRL_REG3 (section 3.3) ----------------------------------------------------------------------
I1_INT1, I1_BOOT, H_LACTIVE = 0x80, 0x40, 0x20  # bit 4 PP_OD is stored only (docs)
I2_DRDY, I2_WTM, I2_ORUN, I2_EMPTY = 0x08, 0x04, 0x02, 0x01

# -- CTRL_REG4 (section 3.4, 5.4, 5.5) ------------------------------------------------------------
BDU, BLE, SIM = 0x80, 0x40, 0x01
# Full scale by FS[1:0]: FS = 10 and 11 both select 2000 dps (section 3.4, section 9 item 5).
FULL_SCALE_DPS = (250, 500, 2000, 2000)
SENSITIVITY_DPS = {250: 8.75e-3, 500: 17.5e-3, 2000: 70e-3}  # dps/digit, section 5.4
ZERO_RATE_LEVEL_DPS = {250: 10.0, 500: 15.0, 2000: 75.0}  # typ, section 5.4
SELF_TEST_CHANGE_DPS = {250: 130.0, 500: 200.0, 2000: 530.0}  # typ, section 5.4
# Zero-rate change vs temperature, dps/degC (section 5.4 gives FS 250 and 2000; 500 assumed as 250).
ZERO_RATE_TEMPCO_DPS = {250: 0.03, 500: 0.03, 2000: 0.04}
SENSITIVITY_TEMP_CHANGE = 0.02  # +-2 % over -40..+85 degC (section 5.4)
RATE_NOISE_DENSITY = 0.03  # dps/sqrt(Hz) (section 5.4)
ST_POSITIVE, ST_NOT_ALLOWED, ST_NEGATIVE = 0b01, 0b10, 0b11  # 00 is normal mode

# -- CTRL_REG5 (section 3.5, 5.10) ----------------------------------------------------------------
BOOT, FIFO_EN, HPEN = 0x80, 0x40, 0x10

# -- FIFO_CTRL_REG (section 3.10) -----------------------------------------------------------------
FM_BYPASS, FM_FIFO, FM_STREAM, FM_STREAM_TO_FIFO, FM_BYPASS_TO_STREAM = 0, 1, 2, 3, 4
FIFO_MODE_NAMES = ("bypass", "FIFO", "stream", "stream-to-FIFO", "bypass-to-stream")
FIFO_DEPTH = 32

# -- INT1_CFG (section 3.12) ----------------------------------------------------------------------
AND_OR, LIR = 0x80, 0x40
INT1_WAIT = 0x80  # INT1_DURATION bit 7 (section 3.15)
