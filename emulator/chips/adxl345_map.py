"""The ADXL345 register map, declared once as data (datasheets/adxl345.md section 2).

Every address the part has is listed: DEVID, the reserved block 0x01-0x1C ("reserved; do not
access"), and the 29 registers 0x1D-0x39 with their reset values, access and writable bits.
Addresses 0x3A-0xFF are outside the part's map and are left undeclared: they read 0x00 and
ignore writes (section 2.2, policy for the pointer running past 0x39).

Bits the datasheet shows as 0 in writable registers (BW_RATE D7:D5, POWER_CTL D7:D6,
DATA_FORMAT D4, TAP_AXES D7:D4) are not documented to store or not (section 2.2); the map is
built in two variants, selected by the chip's ``unused_bits`` option: ``"mask"`` (they read 0)
and ``"store"`` (they read back as written, without effect).
"""

from __future__ import annotations

from ..regmap import Access, Register, RegisterMap

# -- addresses (section 2.1, DS Table 19) ------------------------------------------------------
DEVID = 0x00
RESERVED_FIRST = 0x01
RESERVED_LAST = 0x1C
THRESH_TAP = 0x1D
OFSX = 0x1E
OFSY = 0x1F
OFSZ = 0x20
DUR = 0x21
LATENT = 0x22
WINDOW = 0x23
THRESH_ACT = 0x24
THRESH_INACT = 0x25
TIME_INACT = 0x26
ACT_INACT_CTL = 0x27
THRESH_FF = 0x28
TIME_FF = 0x29
TAP_AXES = 0x2A
ACT_TAP_STATUS = 0x2B
BW_RATE = 0x2C
POWER_CTL = 0x2D
INT_ENABLE = 0x2E
INT_MAP = 0x2F
INT_SOURCE = 0x30
DATA_FORMAT = 0x31
DATAX0 = 0x32
DATAZ1 = 0x37
FIFO_CTL = 0x38
FIFO_STATUS = 0x39
LAST_REGISTER = 0x39
ADDRESS_SPACE = 0x100

DEVID_VALUE = 0xE5

# -- interrupt bits: INT_ENABLE, INT_MAP and INT_SOURCE share one layout (section 2.3) ---------
DATA_READY = 0x80
SINGLE_TAP = 0x40
DOUBLE_TAP = 0x20
ACTIVITY = 0x10
INACTIVITY = 0x08
FREE_FALL = 0x04
WATERMARK = 0x02
OVERRUN = 0x01
LATCHED_EVENTS = SINGLE_TAP | DOUBLE_TAP | ACTIVITY | INACTIVITY | FREE_FALL

# -- POWER_CTL ---------------------------------------------------------------------------------
LINK = 0x20
AUTO_SLEEP = 0x10
MEASURE = 0x08
SLEEP = 0x04
WAKEUP_MASK = 0x03

# -- BW_RATE -----------------------------------------------------------------------------------
LOW_POWER = 0x10
RATE_MASK = 0x0F

# -- DATA_FORMAT -------------------------------------------------------------------------------
SELF_TEST = 0x80
SPI_3WIRE = 0x40
INT_INVERT = 0x20
FULL_RES = 0x08
JUSTIFY = 0x04
RANGE_MASK = 0x03

# -- ACT_INACT_CTL, TAP_AXES, ACT_TAP_STATUS ---------------------------------------------------
ACT_AC = 0x80
ACT_AXES = 0x70
INACT_AC = 0x08
INACT_AXES = 0x07
TAP_SUPPRESS = 0x08
TAP_AXES_MASK = 0x07
ASLEEP = 0x08

# -- FIFO_CTL / FIFO_STATUS --------------------------------------------------------------------
FIFO_MODE_SHIFT = 6
FIFO_TRIGGER_INT2 = 0x20
FIFO_SAMPLES_MASK = 0x1F
FIFO_TRIG = 0x80
FIFO_ENTRIES_MASK = 0x3F

# Bits shown as 0 in writable registers (section 2.2): address -> bits.
UNUSED_BITS = {BW_RATE: 0xE0, POWER_CTL: 0xC0, DATA_FORMAT: 0x10, TAP_AXES: 0xF0}

_S = "adxl345.md 2.3"


def _registers(store_unused: bool) -> list[Register]:
    def rw(addr: int, name: str, reset: int = 0, writable: int = 0xFF, text: str = "") -> Register:
        if store_unused:
            writable |= UNUSED_BITS.get(addr, 0)
        return Register(addr, name, reset, Access.RW, writable, section=_S, description=text)

    def ro(addr: int, name: str, reset: int = 0, text: str = "", cor: int = 0) -> Register:
        return Register(addr, name, reset, Access.RO, clear_on_read=cor, section=_S,
                        description=text)

    regs = [ro(DEVID, "DEVID", DEVID_VALUE, "device ID, fixed 0xE5")]
    regs += [Register(a, f"RESERVED_{a:02X}", 0, Access.RSVD, section="adxl345.md 2.2",
                      description="reserved, do not access: reads 0x00, writes ignored")
             for a in range(RESERVED_FIRST, RESERVED_LAST + 1)]
    regs += [
        rw(THRESH_TAP, "THRESH_TAP", text="tap threshold, 62.5 mg/LSB"),
        rw(OFSX, "OFSX", text="X offset, two's complement, 15.6 mg/LSB"),
        rw(OFSY, "OFSY", text="Y offset, two's complement, 15.6 mg/LSB"),
        rw(OFSZ, "OFSZ", text="Z offset, two's complement, 15.6 mg/LSB"),
        rw(DUR, "DUR", text="maximum tap duration, 625 us/LSB"),
        rw(LATENT, "LATENT", text="tap latency, 1.25 ms/LSB"),
        rw(WINDOW, "WINDOW", text="second-tap window, 1.25 ms/LSB"),
        rw(THRESH_ACT, "THRESH_ACT", text="activity threshold, 62.5 mg/LSB"),
        rw(THRESH_INACT, "THRESH_INACT", text="inactivity threshold, 62.5 mg/LSB"),
        rw(TIME_INACT, "TIME_INACT", text="inactivity time, 1 s/LSB"),
        rw(ACT_INACT_CTL, "ACT_INACT_CTL", text="activity/inactivity axes and ac/dc coupling"),
        rw(THRESH_FF, "THRESH_FF", text="free-fall threshold, 62.5 mg/LSB"),
        rw(TIME_FF, "TIME_FF", text="free-fall time, 5 ms/LSB"),
        rw(TAP_AXES, "TAP_AXES", writable=0x0F, text="tap axes and suppress"),
        ro(ACT_TAP_STATUS, "ACT_TAP_STATUS", text="first axis of activity/tap, asleep"),
        rw(BW_RATE, "BW_RATE", 0x0A, 0x1F, "LOW_POWER and output data rate"),
        rw(POWER_CTL, "POWER_CTL", writable=0x3F, text="link, auto-sleep, measure, sleep, wakeup"),
        rw(INT_ENABLE, "INT_ENABLE", text="interrupt enables"),
        rw(INT_MAP, "INT_MAP", text="interrupt routing: 0 INT1, 1 INT2"),
        ro(INT_SOURCE, "INT_SOURCE", 0x02, "latched interrupt sources; reading clears D6:D2",
           cor=LATCHED_EVENTS),
        rw(DATA_FORMAT, "DATA_FORMAT", writable=0xEF,
           text="self-test, SPI 3-wire, INT polarity, full-res, justify, range"),
        ro(DATAX0, "DATAX0", text="X low byte"),
        ro(DATAX0 + 1, "DATAX1", text="X high byte"),
        ro(DATAX0 + 2, "DATAY0", text="Y low byte"),
        ro(DATAX0 + 3, "DATAY1", text="Y high byte"),
        ro(DATAX0 + 4, "DATAZ0", text="Z low byte"),
        ro(DATAZ1, "DATAZ1", text="Z high byte"),
        rw(FIFO_CTL, "FIFO_CTL", text="FIFO mode, trigger pin, samples"),
        ro(FIFO_STATUS, "FIFO_STATUS", text="trigger flag and entry count"),
    ]
    return regs


REGISTER_MAP = RegisterMap("ADXL345", _registers(store_unused=False), ADDRESS_SPACE)
REGISTER_MAP_STORING_UNUSED = RegisterMap("ADXL345", _registers(store_unused=True), ADDRESS_SPACE)
