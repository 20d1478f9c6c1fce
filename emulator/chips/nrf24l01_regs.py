"""The nRF24L01(+) register map as data, its bit fields, and its SPI opcodes (nrf24l01.md §1.3, §2).

Two maps: the nRF24L01+ and the original nRF24L01. They differ in RF_SETUP (reset value and which
bits exist: CONT_WAVE and RF_DR_LOW on the +, LNA_HCURR on the original) and in the name of
register 0x09 (RPD on the +, CD on the original). The test registers 0x18-0x1B and the
addresses 0x1E-0x1F are left undeclared: they read 0x00 and writes are ignored and reported
(§1.5).
"""

from __future__ import annotations

from ..regmap import Access, Register, RegisterMap

# -- opcodes (§1.3, §8) -------------------------------------------------------------------------
R_REGISTER = 0x00
W_REGISTER = 0x20
REGISTER_MASK = 0x1F
ACTIVATE = 0x50
ACTIVATE_KEY = 0x73
R_RX_PL_WID = 0x60
R_RX_PAYLOAD = 0x61
W_TX_PAYLOAD = 0xA0
W_ACK_PAYLOAD = 0xA8
W_TX_PAYLOAD_NOACK = 0xB0
FLUSH_TX = 0xE1
FLUSH_RX = 0xE2
REUSE_TX_PL = 0xE3
NOP = 0xFF

# -- register addresses -------------------------------------------------------------------------
CONFIG = 0x00
EN_AA = 0x01
EN_RXADDR = 0x02
SETUP_AW = 0x03
SETUP_RETR = 0x04
RF_CH = 0x05
RF_SETUP = 0x06
STATUS = 0x07
OBSERVE_TX = 0x08
RPD = 0x09
RX_ADDR_P0 = 0x0A
RX_ADDR_P1 = 0x0B
RX_ADDR_P2 = 0x0C
TX_ADDR = 0x10
RX_PW_P0 = 0x11
FIFO_STATUS = 0x17
DYNPD = 0x1C
FEATURE = 0x1D
MAP_SIZE = 0x20
ADDRESS_REGISTERS = (RX_ADDR_P0, RX_ADDR_P1, TX_ADDR)

# -- bits ---------------------------------------------------------------------------------------
MASK_RX_DR = 0x40
MASK_TX_DS = 0x20
MASK_MAX_RT = 0x10
EN_CRC = 0x08
CRCO = 0x04
PWR_UP = 0x02
PRIM_RX = 0x01

RX_DR = 0x40
TX_DS = 0x20
MAX_RT = 0x10
STATUS_FLAGS = 0x70
RX_P_NO_EMPTY = 7
TX_FULL = 0x01

TX_REUSE = 0x40
FIFO_TX_FULL = 0x20
TX_EMPTY = 0x10
RX_FULL = 0x02
RX_EMPTY = 0x01

CONT_WAVE = 0x80
RF_DR_LOW = 0x20
PLL_LOCK = 0x10
RF_DR_HIGH = 0x08
RF_PWR = 0x06
LNA_HCURR = 0x01

EN_DPL = 0x04
EN_ACK_PAY = 0x02
EN_DYN_ACK = 0x01

PIPES = 6
ALL_PIPES = 0x3F
FIFO_DEPTH = 3


def _common(rf_setup: Register, detector: Register) -> list[Register]:
    regs = [
        Register(CONFIG, "CONFIG", 0x08, writable=0x7F, section="§2.2",
                 description="IRQ masks, CRC, power up, PRX/PTX"),
        Register(EN_AA, "EN_AA", 0x3F, writable=ALL_PIPES, section="§2.3",
                 description="auto-acknowledge per pipe"),
        Register(EN_RXADDR, "EN_RXADDR", 0x03, writable=ALL_PIPES, section="§2.4",
                 description="enabled RX pipes"),
        Register(SETUP_AW, "SETUP_AW", 0x03, writable=0x03, section="§2.5",
                 description="address width (01 = 3 ... 11 = 5 bytes)"),
        Register(SETUP_RETR, "SETUP_RETR", 0x03, writable=0xFF, section="§2.6",
                 description="ARD (7:4), ARC (3:0)"),
        Register(RF_CH, "RF_CH", 0x02, writable=0x7F, section="§2.7",
                 description="RF channel, F = 2400 + RF_CH MHz"),
        rf_setup,
        Register(STATUS, "STATUS", 0x0E, Access.W1C, writable=0x00, w1c=STATUS_FLAGS,
                 section="§2.9", description="RX_DR, TX_DS, MAX_RT (W1C), RX_P_NO, TX_FULL"),
        Register(OBSERVE_TX, "OBSERVE_TX", 0x00, Access.RO, section="§2.10",
                 description="PLOS_CNT (7:4), ARC_CNT (3:0)"),
        detector,
        Register(RX_ADDR_P0, "RX_ADDR_P0", 0xE7E7E7E7E7, width=5, section="§2.1",
                 description="pipe 0 address, LSByte first"),
        Register(RX_ADDR_P1, "RX_ADDR_P1", 0xC2C2C2C2C2, width=5, section="§2.1",
                 description="pipe 1 address; bytes 4:1 shared by pipes 2-5"),
    ]
    for pipe in range(2, PIPES):
        regs.append(Register(RX_ADDR_P2 + pipe - 2, f"RX_ADDR_P{pipe}", 0xC1 + pipe,
                             section="§2.1", description=f"pipe {pipe} address LSByte"))
    regs.append(Register(TX_ADDR, "TX_ADDR", 0xE7E7E7E7E7, width=5, section="§2.1",
                         description="PTX destination address, LSByte first"))
    for pipe in range(PIPES):
        regs.append(Register(RX_PW_P0 + pipe, f"RX_PW_P{pipe}", 0x00, writable=0x3F,
                             section="§2.12", description=f"static payload width, pipe {pipe}"))
    regs += [
        Register(FIFO_STATUS, "FIFO_STATUS", 0x11, Access.RO, section="§2.13",
                 description="TX_REUSE, TX_FULL, TX_EMPTY, RX_FULL, RX_EMPTY"),
        Register(DYNPD, "DYNPD", 0x00, writable=ALL_PIPES, section="§2.14",
                 description="dynamic payload length per pipe"),
        Register(FEATURE, "FEATURE", 0x00, writable=0x07, section="§2.15",
                 description="EN_DPL, EN_ACK_PAY, EN_DYN_ACK"),
    ]
    return regs


PLUS_MAP = RegisterMap("nRF24L01+", _common(
    Register(RF_SETUP, "RF_SETUP", 0x0E, writable=0xBF, section="§2.8",
             description="CONT_WAVE, RF_DR_LOW, PLL_LOCK, RF_DR_HIGH, RF_PWR; bit 0 obsolete"),
    Register(RPD, "RPD", 0x00, Access.RO, section="§2.11",
             description="received power > -64 dBm")), MAP_SIZE)

# Bit 5 of the original's RF_SETUP is reserved but reported storable (§2.8): stored, no effect.
ORIGINAL_MAP = RegisterMap("nRF24L01", _common(
    Register(RF_SETUP, "RF_SETUP", 0x0F, writable=0x3F, section="§2.8",
             description="PLL_LOCK, RF_DR, RF_PWR, LNA_HCURR"),
    Register(RPD, "CD", 0x00, Access.RO, section="§2.11", description="carrier detect")),
    MAP_SIZE)

# Bits that do not exist (reserved, "only 0 allowed"): a write setting them is reported.
RESERVED_BITS = {STATUS: 0x80}
