"""nRF24L01(+) registers and SPI commands against the reference (nrf24l01.md §1, §2)."""

from __future__ import annotations

import pytest

from emulator.chips import nrf24l01_regs as regs
from emulator.clock import VirtualClock
from emulator.errors import ConfigError
from emulator.radio.air import PerfectMedium
from emulator.regmap import Access
from hil_tests.chips.test_nrf24l01_rig import (
    CONFIG,
    DYNPD,
    FEATURE,
    FIFO_STATUS,
    MAX_RT,
    OBSERVE_TX,
    RF_CH,
    RF_SETUP,
    RPD,
    RX_ADDR_P0,
    RX_ADDR_P1,
    RX_PW_P0,
    SETUP_AW,
    STATUS,
    TX_ADDR,
    make_radio,
    settle,
    setup,
)

# §2.1 summary with the writable bits of §2.2-§2.15: addr, name, width, reset, access, writable
REFERENCE_PLUS = [
    (0x00, "CONFIG", 1, 0x08, "R/W", 0x7F),
    (0x01, "EN_AA", 1, 0x3F, "R/W", 0x3F),
    (0x02, "EN_RXADDR", 1, 0x03, "R/W", 0x3F),
    (0x03, "SETUP_AW", 1, 0x03, "R/W", 0x03),
    (0x04, "SETUP_RETR", 1, 0x03, "R/W", 0xFF),
    (0x05, "RF_CH", 1, 0x02, "R/W", 0x7F),
    (0x06, "RF_SETUP", 1, 0x0E, "R/W", 0xBF),
    (0x07, "STATUS", 1, 0x0E, "R/W1C", 0x00),
    (0x08, "OBSERVE_TX", 1, 0x00, "R", 0x00),
    (0x09, "RPD", 1, 0x00, "R", 0x00),
    (0x0A, "RX_ADDR_P0", 5, 0xE7E7E7E7E7, "R/W", 0xFFFFFFFFFF),
    (0x0B, "RX_ADDR_P1", 5, 0xC2C2C2C2C2, "R/W", 0xFFFFFFFFFF),
    (0x0C, "RX_ADDR_P2", 1, 0xC3, "R/W", 0xFF),
    (0x0D, "RX_ADDR_P3", 1, 0xC4, "R/W", 0xFF),
    (0x0E, "RX_ADDR_P4", 1, 0xC5, "R/W", 0xFF),
    (0x0F, "RX_ADDR_P5", 1, 0xC6, "R/W", 0xFF),
    (0x10, "TX_ADDR", 5, 0xE7E7E7E7E7, "R/W", 0xFFFFFFFFFF),
    *[(0x11 + p, f"RX_PW_P{p}", 1, 0x00, "R/W", 0x3F) for p in range(6)],
    (0x17, "FIFO_STATUS", 1, 0x11, "R", 0x00),
    (0x1C, "DYNPD", 1, 0x00, "R/W", 0x3F),
    (0x1D, "FEATURE", 1, 0x00, "R/W", 0x07),
]
ORIGINAL_CHANGES = {0x06: (0x06, "RF_SETUP", 1, 0x0F, "R/W", 0x3F),
                    0x09: (0x09, "CD", 1, 0x00, "R", 0x00)}
REFERENCE_ORIGINAL = [ORIGINAL_CHANGES.get(row[0], row) for row in REFERENCE_PLUS]
UNDECLARED = (0x18, 0x19, 0x1A, 0x1B, 0x1E, 0x1F)


@pytest.fixture
def clock():
    return VirtualClock()


@pytest.fixture
def radio(clock):
    return make_radio(clock, PerfectMedium(clock), "r")


def _variant_radio(clock, variant):
    return make_radio(clock, PerfectMedium(clock), variant, variant=variant)


@pytest.mark.parametrize(("regmap", "reference"), [(regs.PLUS_MAP, REFERENCE_PLUS),
                                                    (regs.ORIGINAL_MAP, REFERENCE_ORIGINAL)])
def test_declared_map_is_the_reference_table(regmap, reference):
    assert [r.addr for r in regmap] == [row[0] for row in reference]
    for addr, name, width, reset, access, writable in reference:
        reg = regmap.by_addr[addr]
        assert (reg.name, reg.width, reg.reset, reg.access.value, reg.mask) == \
            (name, width, reset, access, writable), name
        assert reg.section.startswith("§2")
    assert regmap["STATUS"].w1c == 0x70
    for addr in UNDECLARED:
        assert regmap.by_addr[addr] is None


@pytest.mark.parametrize("variant", ["nrf24l01+", "nrf24l01"])
def test_every_register_reads_its_reset_value_over_spi(clock, variant):
    radio = _variant_radio(clock, variant)
    for reg in radio.chip.register_map:
        assert radio.rreg(reg.addr, reg.width) == reg.reset.to_bytes(reg.width, "little"), \
            reg.name
    assert radio.chip.misuse.records == []


def test_status_is_shifted_out_with_every_command_byte(radio, clock):
    for payload in (b"a", b"b", b"c"):
        radio.load(payload)  # TX FIFO full: STATUS 0x0F (RX_P_NO 7, TX_FULL)
    status = radio.status()
    assert status == 0x0F
    opcodes = [*range(0x00, 0x1E), 0x60, 0x61, 0xE3, 0xFF, 0x50, 0x42, 0xFE]
    for opcode in opcodes:
        assert radio.cmd(opcode, 0xFF)[0] == status, hex(opcode)


def test_status_byte_is_sampled_at_the_start_of_the_frame(radio, clock):
    setup(radio, arc=0)  # nobody answers: MAX_RT after the only attempt
    settle(clock)
    radio.load(b"1234")
    radio.pulse()
    clock.advance(5_000_000)
    assert radio.status() & MAX_RT
    assert radio.wreg(STATUS, MAX_RT) & MAX_RT  # the clearing write still shows the flag
    assert not radio.status() & MAX_RT


def test_status_flags_are_write_one_to_clear(radio, clock):
    setup(radio, arc=0)
    settle(clock)
    radio.load(b"1234")
    radio.pulse()
    clock.advance(5_000_000)
    before = radio.status()
    radio.wreg(STATUS, 0x00)                 # writing 0 leaves the flags
    assert radio.status() == before
    radio.wreg(STATUS, 0x0E | 0x40)          # RX_DR not set, RX_P_NO/TX_FULL read-only
    assert radio.status() == before
    radio.wreg(STATUS, before)               # writing back what was read clears it (§7.2)
    assert radio.status() == before & ~0x70
    assert radio.chip.misuse.records == []


@pytest.mark.parametrize("reg", [OBSERVE_TX, RPD, FIFO_STATUS])
def test_read_only_registers_ignore_writes_and_report_them(radio, reg):
    before = radio.rreg(reg)
    radio.wreg(reg, 0xA5)
    assert radio.rreg(reg) == before
    assert any("read-only" in m for m in radio.chip.misuse.messages())


def test_address_registers_are_lsbyte_first_and_keep_unwritten_bytes(radio):
    radio.wreg(RX_ADDR_P0, 1, 2, 3, 4, 5)
    assert radio.rreg(RX_ADDR_P0, 5) == bytes([1, 2, 3, 4, 5])
    assert radio.chip.regs.values[RX_ADDR_P0] == 0x0504030201
    radio.wreg(RX_ADDR_P0, 0xAA, 0xBB)         # partial write: the upper bytes stay (§1.2)
    assert radio.rreg(RX_ADDR_P0, 5) == bytes([0xAA, 0xBB, 3, 4, 5])
    radio.wreg(TX_ADDR, 9)
    assert radio.rreg(TX_ADDR, 5) == bytes([9, 0xE7, 0xE7, 0xE7, 0xE7])
    assert radio.chip.misuse.records == []


def test_overlong_reads_give_zeros_and_overlong_writes_are_ignored(radio):
    assert radio.rreg(RX_ADDR_P1, 7) == bytes([0xC2] * 5 + [0, 0])
    assert radio.rreg(RF_CH, 3) == bytes([2, 0, 0])
    radio.wreg(RF_CH, 7, 9, 9)
    assert radio.rreg(RF_CH) == b"\x07"
    radio.wreg(TX_ADDR, 1, 2, 3, 4, 5, 6)
    assert radio.rreg(TX_ADDR, 5) == bytes([1, 2, 3, 4, 5])
    assert len([m for m in radio.chip.misuse.messages() if "beyond" in m]) == 2


def test_register_writes_split_over_several_exchanges_build_one_value(radio, clock):
    bus = radio.bus
    bus.select(0)
    bus.exchange(bytes([0x20 | TX_ADDR]))
    bus.exchange(bytes([0x11, 0x22]))
    bus.exchange(bytes([0x33, 0x44, 0x55]))
    bus.deselect()
    assert radio.rreg(TX_ADDR, 5) == bytes.fromhex("1122334455")


@pytest.mark.parametrize("addr", UNDECLARED)
def test_test_and_unused_registers_read_zero_and_ignore_writes(radio, addr):
    assert radio.rreg(addr) == b"\x00"
    radio.wreg(addr, 0x5A)
    assert radio.rreg(addr) == b"\x00"
    assert any("reserved" in m for m in radio.chip.misuse.messages())


def test_reserved_bits_stay_zero_and_are_reported(radio):
    radio.wreg(CONFIG, 0xFF)
    assert radio.rreg(CONFIG) == b"\x7f"
    radio.wreg(RF_CH, 0x80 | 5)
    assert radio.rreg(RF_CH) == b"\x05"
    assert len([m for m in radio.chip.misuse.messages() if "reserved bits" in m]) == 2


def test_odd_values_are_reported_but_stored(radio):
    radio.wreg(RX_PW_P0 + 2, 40)
    radio.wreg(SETUP_AW, 0)
    radio.wreg(RF_CH, 126)
    assert radio.rreg(RX_PW_P0 + 2) == bytes([40])
    assert radio.chip._config().rx_pw[2] == 32        # §2.12 [EMU-REC]: 33-63 act as 32
    assert radio.chip._config().aw == 2               # §2.5 / §9 #13: 2-byte addresses
    messages = " ".join(radio.chip.misuse.messages())
    assert "beyond 32 bytes" in messages and "illegal" in messages and "2525 MHz" in messages


# -- FIFOs and payload commands (§1.3, §1.5, §4.11) ------------------------------------------------
def test_tx_fifo_levels_full_and_overflow(radio):
    expected = [0x11, 0x01, 0x01, 0x21]  # FIFO_STATUS at 0..3 payloads (§2.13)
    assert radio.r8(FIFO_STATUS) == expected[0]
    for level in (1, 2, 3):
        radio.load(bytes([level]))
        assert radio.r8(FIFO_STATUS) == expected[level]
        assert radio.status() & 1 == (level == 3)
    radio.load(b"four")
    assert radio.chip.tx_fifo_level == 3
    assert any("TX FIFO full" in m for m in radio.chip.misuse.messages())
    radio.cmd(0xE1)
    assert radio.r8(FIFO_STATUS) == 0x11 and radio.status() == 0x0E


def test_payload_write_lengths(radio):
    radio.load(b"")
    assert radio.chip.tx_fifo_level == 0
    radio.load(bytes(range(40)))
    assert radio.chip.tx_fifo_level == 1
    assert radio.chip._tx_fifo[0].payload == bytes(range(32))
    messages = " ".join(radio.chip.misuse.messages())
    assert "without data" in messages and "first 32" in messages


def test_commands_behind_feature_bits(radio):
    radio.load(b"x", opcode=0xB0)        # W_TX_PAYLOAD_NOACK needs EN_DYN_ACK
    radio.load(b"x", opcode=0xA8)        # W_ACK_PAYLOAD needs EN_ACK_PAY
    assert radio.chip.tx_fifo_level == 0
    assert radio.cmd(0x60, 0xFF)[1] == 0  # R_RX_PL_WID needs EN_DPL
    radio.wreg(FEATURE, 0x07)
    radio.load(b"x", opcode=0xB0)
    radio.load(b"y", opcode=0xA8 | 5)
    radio.load(b"z", opcode=0xA8 | 6)    # pipe 6 does not exist
    fifo = radio.chip._tx_fifo
    assert [(e.payload, e.no_ack, e.pipe) for e in fifo] == [(b"x", True, None), (b"y", False, 5)]
    assert len(radio.chip.misuse.records) == 4


def test_reuse_tx_pl_sets_tx_reuse_until_a_new_payload_or_flush(radio, clock):
    radio.cmd(0xE3)
    assert not radio.r8(FIFO_STATUS) & 0x40
    assert any("REUSE_TX_PL" in m for m in radio.chip.misuse.messages())
    setup(radio, auto_ack=False)
    settle(clock)
    radio.load(b"abcd")
    radio.pulse()
    clock.advance(1_000_000)
    radio.cmd(0xE3)
    assert radio.r8(FIFO_STATUS) == 0x40 | 0x10 | 0x01
    radio.load(b"efgh")
    assert not radio.r8(FIFO_STATUS) & 0x40
    radio.cmd(0xE3)
    radio.cmd(0xE1)
    assert radio.r8(FIFO_STATUS) == 0x11


def test_rx_payload_read_with_empty_fifo(radio):
    assert radio.read_payload(4) == bytes(4)
    assert radio.status() == 0x0E
    assert any("RX FIFO empty" in m for m in radio.chip.misuse.messages())


def test_unknown_opcodes_act_as_nop(radio):
    for opcode in (0x40, 0x51, 0x62, 0xA7, 0xB1, 0xE4, 0xFE):
        assert radio.cmd(opcode, 1, 2) == bytes([0x0E, 0, 0])
    assert radio.chip.tx_fifo_level == 0
    assert len([m for m in radio.chip.misuse.messages() if "unknown SPI command" in m]) == 7


# -- variants (§0, §1.4, §2.8) ---------------------------------------------------------------------
def test_activate_unlocks_and_relocks_the_original_parts_features(clock):
    radio = _variant_radio(clock, "nrf24l01")
    radio.wreg(FEATURE, 0x07)
    radio.wreg(DYNPD, 0x3F)
    assert radio.rreg(FEATURE) == b"\x00" and radio.rreg(DYNPD) == b"\x00"
    radio.cmd(0x50, 0x73)
    radio.wreg(FEATURE, 0x05)
    assert radio.rreg(FEATURE) == b"\x05"
    radio.cmd(0x50, 0x73)                # a second ACTIVATE turns them off again (§1.4)
    assert radio.rreg(FEATURE) == b"\x00"
    radio.cmd(0x50, 0x42)                # another key does nothing
    assert radio.rreg(FEATURE) == b"\x00"
    assert len(radio.chip.misuse.records) == 3
    radio.cmd(0x50, 0x73)                # unlocked again: the stored value is back
    assert radio.rreg(FEATURE) == b"\x05"


def test_activate_is_a_nop_on_the_plus(radio):
    radio.wreg(FEATURE, 0x04)
    radio.cmd(0x50, 0x73)
    assert radio.rreg(FEATURE) == b"\x04"
    assert radio.chip.misuse.records == []


def test_rf_setup_differs_between_variants(clock):
    plus = _variant_radio(clock, "nrf24l01+")
    original = _variant_radio(clock, "nrf24l01")
    assert plus.r8(RF_SETUP) == 0x0E and original.r8(RF_SETUP) == 0x0F
    plus.wreg(RF_SETUP, 0x26)
    original.wreg(RF_SETUP, 0xA6)        # CONT_WAVE does not exist on the original
    assert plus.chip.data_rate_bps == 250_000
    assert original.r8(RF_SETUP) == 0x26
    assert original.chip.data_rate_bps == 1_000_000   # no 250 kbps: it stays at 1 Mbps
    assert any("250 kbps" in m for m in original.chip.misuse.messages())
    plus.wreg(RF_SETUP, 0x28)            # RF_DR_LOW and RF_DR_HIGH: reserved, LOW wins
    assert plus.chip.data_rate_bps == 250_000
    assert any("reserved" in m for m in plus.chip.misuse.messages())
    assert original.chip.register_map.by_addr[RPD].name == "CD"


def test_options_are_checked(clock):
    medium = PerfectMedium(clock)
    from emulator.chips.nrf24l01 import NRF24L01
    with pytest.raises(ConfigError, match="variant"):
        NRF24L01(clock, medium, variant="si24r1")
    with pytest.raises(ConfigError, match="oscillator"):
        NRF24L01(clock, medium, oscillator="rc")
    with pytest.raises(ConfigError, match="crystal_ls_mh"):
        NRF24L01(clock, medium, crystal_ls_mh=120)
    radio = NRF24L01(clock, medium)
    with pytest.raises(ConfigError, match="name"):
        radio.connect_pin("CSN", None)


# -- electrical rules (§1.2) -----------------------------------------------------------------------
@pytest.mark.parametrize(("variant", "hz", "reported"), [
    ("nrf24l01+", 10_000_000, False), ("nrf24l01+", 12_000_000, True),
    ("nrf24l01", 8_000_000, False), ("nrf24l01", 10_000_000, True)])
def test_spi_clock_above_the_maximum_is_reported(clock, variant, hz, reported):
    radio = make_radio(clock, PerfectMedium(clock), "r", variant=variant, hz=hz)
    for _ in range(3):
        radio.rreg(TX_ADDR, 5)
        radio.status()
    messages = [m for m in radio.chip.misuse.messages() if "SPI clock" in m]
    assert len(messages) == (1 if reported else 0)


def test_register_writes_outside_standby_are_applied_and_reported(radio, clock):
    setup(radio)
    settle(clock)
    radio.wreg(CONFIG, radio.r8(CONFIG) | 0x01)
    radio.ce.value = 1
    clock.advance(200_000)
    assert radio.chip.mode == "rx"
    radio.wreg(STATUS, 0x70)             # clearing flags in RX is what drivers do: not reported
    assert radio.chip.misuse.records == []
    radio.wreg(RF_CH, 33)
    assert radio.chip.rf_channel == 33
    assert any("RF_CH while in rx" in m for m in radio.chip.misuse.messages())


def test_rf_ch_write_resets_lost_packet_count(radio, clock):
    setup(radio, arc=2)
    settle(clock)
    for _ in range(2):
        radio.load(b"1234")
        radio.pulse()
        clock.advance(10_000_000)
        radio.wreg(STATUS, MAX_RT)
        radio.cmd(0xE1)
    assert radio.r8(OBSERVE_TX) == 0x22  # PLOS_CNT 2, ARC_CNT 2 (§2.10)
    radio.wreg(RF_CH, radio.r8(RF_CH))   # even the same value (§2.7)
    assert radio.r8(OBSERVE_TX) == 0x02


def test_map_size_and_access_kinds_are_consistent():
    for regmap in (regs.PLUS_MAP, regs.ORIGINAL_MAP):
        assert regmap.size == 0x20
        kinds = {r.access for r in regmap}
        assert kinds == {Access.RW, Access.RO, Access.W1C}


def test_docs_coverage_tables_are_the_declared_maps():
    from pathlib import Path

    text = (Path(__file__).parents[2] / "docs" / "chips" / "nrf24l01.md").read_text()
    assert regs.PLUS_MAP.markdown_table() in text
    original = regs.ORIGINAL_MAP.markdown_table().splitlines()
    differing = [row for row, plus in zip(original, regs.PLUS_MAP.markdown_table().splitlines(),
                                          strict=True) if row != plus]
    assert len(differing) == 2
    assert "\n".join(original[:2] + differing) in text
