"""Enhanced ShockBurst frames: CRC test vectors, field layout, time on air (nrf24l01.md §4)."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from emulator.radio import esb
from hil_tests.chips.test_nrf24l01_rig import bits_on_air, toa_ns

US = 1000

# §4.3 test vectors: address in on-air order, PCF (length, PID, NO_ACK) or None, payload, CRC
VECTORS = [
    ("A", "EE03080B47", (4, 2, 0), "AAAAAAAA", 1, 0x1D),
    ("B", "C8C8C3", (0x33, 2, 0), "0B030500", 2, 0x2320),
    ("C", "C8C8C4", (4, 3, 1), "0B030500", 2, 0x24E2),
    ("D", "C8C8C4", None, "0B030502", 2, 0x8542),
    ("E", "406815", (0, 0, 0), "", 2, 0x4820),
    ("F16", "E7E7E7E7E7", (1, 0, 0), "00", 2, 0xB6F5),
    ("F8", "E7E7E7E7E7", (1, 0, 0), "00", 1, 0xB9),
    ("G", "E7E7E7E7E7", (0, 0, 0), "", 2, 0xD1E4),
    ("H", "0504030201", (3, 1, 0), "112233", 2, 0x434A),
    ("I", "0504030201", None, "112233", 2, 0x5676),
]


def _frame(addr_hex: str, pcf, payload_hex: str, crc_bytes: int) -> tuple[bytes, int, int]:
    addr = bytes.fromhex(addr_hex)
    control = None if pcf is None else esb.packet_control(*pcf)
    bits, nbits = esb.encode(int.from_bytes(addr, "big"), len(addr), control,
                             bytes.fromhex(payload_hex), crc_bytes)
    return bits, nbits, control


@pytest.mark.parametrize(("name", "addr", "pcf", "payload", "crc_bytes", "expected"), VECTORS,
                         ids=[v[0] for v in VECTORS])
def test_crc_test_vectors(name, addr, pcf, payload, crc_bytes, expected):
    bits, nbits, _ = _frame(addr, pcf, payload, crc_bytes)
    assert esb.read_bits(bits, nbits - 8 * crc_bytes, 8 * crc_bytes) == expected
    crc = esb.CRC_BY_BYTES[crc_bytes]
    assert crc.residue(bits, nbits) == 0  # data followed by its CRC leaves 0 (§4.3)


def test_crc_bitwise_definition_matches_the_reference_step():
    """The §4.3 step, written out bit by bit, over vector H's 9-bit PCF (not byte aligned)."""
    def reference(width, poly, init, bits):
        crc = init
        for b in bits:
            fb = (crc >> (width - 1) & 1) ^ b
            crc = (crc << 1) & ((1 << width) - 1)
            if fb:
                crc ^= poly
        return crc

    stream = (0x0504030201 << 9 | esb.packet_control(3, 1, 0)) << 24 | 0x112233
    nbits = 40 + 9 + 24
    bits = [stream >> i & 1 for i in range(nbits - 1, -1, -1)]
    assert esb.CRC16.update_bits(0xFFFF, stream, nbits) == reference(16, 0x1021, 0xFFFF, bits)
    assert esb.CRC8.update_bits(0xFF, stream, nbits) == reference(8, 0x07, 0xFF, bits)


def test_preamble_follows_the_first_address_bit():
    # §4.1: 0xAA if the first address bit on air is 1; vectors E and H start with a 0 bit
    for addr, expected in (("406815", 0x55), ("0504030201", 0x55), ("C8C8C3", 0xAA)):
        bits, _, _ = _frame(addr, (0, 0, 0), "", 2)
        assert esb.preamble(bits) == expected


def test_frame_layout_address_msbyte_first_then_pcf_payload_crc():
    bits, nbits, control = _frame("0504030201", (3, 1, 0), "112233", 2)
    assert nbits == 40 + 9 + 24 + 16
    assert esb.read_bits(bits, 0, 8) == 0x05          # register byte 4 goes first (§4.1)
    assert esb.read_bits(bits, 40, 9) == control
    assert esb.read_bits(bits, 40, 6) == 3            # length field
    assert esb.read_bits(bits, 46, 2) == 1            # PID
    assert esb.read_bits(bits, 48, 1) == 0            # NO_ACK
    assert esb.read_bytes(bits, 49, 3) == bytes.fromhex("112233")
    assert len(bits) == (nbits + 7) // 8 and bits[-1] & (1 << (-nbits % 8)) - 1 == 0


@pytest.mark.parametrize(("aw", "crc", "payload", "bits"), [
    (5, 2, 0, 73), (5, 2, 1, 81), (5, 2, 8, 137), (5, 2, 16, 201), (5, 2, 32, 329),
    (5, 1, 32, 321), (3, 1, 0, 49), (3, 1, 32, 305)])
def test_time_on_air_table(aw, crc, payload, bits):
    """§4.4's table, at the three rates (250 kbps 4 us, 1 Mbps 1 us, 2 Mbps 0.5 us per bit)."""
    assert bits_on_air(aw, payload, crc) == bits
    assert esb.time_on_air_ns(aw, payload, crc, 250_000) == 4 * bits * US
    assert esb.time_on_air_ns(aw, payload, crc, 1_000_000) == bits * US
    assert esb.time_on_air_ns(aw, payload, crc, 2_000_000) == bits * US // 2


def test_shockburst_has_no_packet_control_field():
    assert esb.time_on_air_ns(5, 12, 2, 250_000) - esb.time_on_air_ns(5, 12, 2, 250_000, False) \
        == 9 * 4 * US
    assert esb.time_on_air_ns(5, 12, 2, 250_000) == toa_ns(5, 12, 2, 250_000)


def test_unknown_rate_is_refused():
    with pytest.raises(ValueError, match="data_rate_bps"):
        esb.bit_time_ns(300_000)


frames = st.builds(
    lambda aw, payload, crc, pcf, addr: (aw, payload, crc, pcf, addr),
    st.integers(2, 5), st.binary(min_size=0, max_size=32), st.sampled_from([1, 2]),
    st.one_of(st.none(), st.tuples(st.integers(0, 32), st.integers(0, 3), st.booleans())),
    st.integers(0, (1 << 40) - 1))


@given(frames, st.data())
def test_any_single_or_double_bit_error_fails_the_crc(frame, data):
    aw, payload, crc_bytes, pcf, addr = frame
    control = None if pcf is None else esb.packet_control(*pcf)
    bits, nbits = esb.encode(addr, aw, control, payload, crc_bytes)
    crc = esb.CRC_BY_BYTES[crc_bytes]
    assert crc.residue(bits, nbits) == 0
    flips = data.draw(st.sets(st.integers(0, nbits - 1), min_size=1, max_size=2))
    corrupted = bytearray(bits)
    for position in flips:
        corrupted[position // 8] ^= 0x80 >> position % 8
    if crc_bytes == 2 or len(flips) == 1:
        # CRC-16-CCITT detects every 1- and 2-bit error in frames this short; CRC-8 every 1-bit
        assert crc.residue(bytes(corrupted), nbits) != 0


@given(frames)
def test_fields_read_back_from_any_frame(frame):
    aw, payload, crc_bytes, pcf, addr = frame
    control = None if pcf is None else esb.packet_control(*pcf)
    bits, nbits = esb.encode(addr, aw, control, payload, crc_bytes)
    assert nbits == esb.frame_bits(aw, len(payload), crc_bytes, control is not None)
    assert esb.read_bits(bits, 0, 8 * aw) == addr & ((1 << 8 * aw) - 1)
    head = 8 * aw
    if control is not None:
        assert esb.read_bits(bits, head, 9) == control
        head += 9
    assert esb.read_bytes(bits, head, len(payload)) == payload


@given(st.binary(min_size=1, max_size=40), st.data())
def test_a_field_is_a_shift_of_the_whole_frame(bits, data):
    # the receiver takes its fields (address, PCF, payload, CRC) as shifts of the frame read
    # once as an integer: the same bits esb.read_bits gives, wherever the field sits
    width = 8 * len(bits)
    start = data.draw(st.integers(0, width - 1))
    count = data.draw(st.integers(1, width - start))
    frame = int.from_bytes(bits, "big")
    assert frame >> (width - start - count) & ((1 << count) - 1) == \
        esb.read_bits(bits, start, count)


@given(st.integers(2, 5), st.binary(min_size=0, max_size=32), st.sampled_from([0, 1, 2]),
       st.integers(0, (1 << 40) - 1))
def test_a_shockburst_framer_gives_the_bit_assembly_of_the_frame(aw, payload, crc_bytes, addr):
    """The framer (address bytes and their CRC worked out once) against the frame put together
    bit by bit: address, payload, then the CRC shifted over all their bits (§4.2, §4.3)."""
    address = addr & ((1 << 8 * aw) - 1)
    value, nbits = address, 8 * aw
    value = value << 8 * len(payload) | int.from_bytes(payload, "big")
    nbits += 8 * len(payload)
    crc = esb.CRC_BY_BYTES[crc_bytes]
    if crc is not None:
        value = value << crc.width | crc.update_bits(crc.init, value, nbits)
        nbits += crc.width
    assembled = value.to_bytes(nbits // 8, "big")
    assert esb.shockburst_framer(addr & ((1 << 8 * aw) - 1), aw, crc_bytes)(payload) == assembled
    assert esb.encode(addr, aw, None, payload, crc_bytes) == (assembled, nbits)


def test_a_shockburst_sender_frames_with_the_address_and_crc_its_registers_hold_now():
    """The framer kept with the chip's settings is made again after a register write
    (TX_ADDR, SETUP_AW, CONFIG's CRC bits): every frame on air is encode's frame of the
    registers as they are when it goes out (§4.2, §4.3)."""
    from emulator.clock import VirtualClock
    from hil_tests.chips.test_nrf24l01_rig import (
        CONFIG,
        SETUP_AW,
        TX_ADDR,
        ScriptedMedium,
        make_radio,
        settle,
        setup,
    )

    clock = VirtualClock()
    medium = ScriptedMedium(clock)
    tx = make_radio(clock, medium, "ptx")
    setup(tx, auto_ack=False, crc=2, width=4)
    settle(clock)
    changes = [(None, None), (TX_ADDR, (9, 8, 7, 6, 5)), (CONFIG, (0x02 | 0x08,)),
               (SETUP_AW, (0x01,)), (CONFIG, (0x02,))]
    expected = []
    for register, data in changes:
        if register is not None:
            tx.wreg(register, *data)
        payload = bytes((len(expected), 0xA5, 0x5A, 0xFF))
        tx.load(payload)
        tx.pulse()
        clock.advance(2_000_000)
        tx.wreg(0x07, 0x70)
        values = tx.chip.regs.values
        aw = (values[SETUP_AW] & 3) + 2
        crc = (2 if values[CONFIG] & 0x04 else 1) if values[CONFIG] & 0x08 else 0
        expected.append(esb.encode(values[TX_ADDR], aw, None, payload, crc))
    assert [(p.bits, p.nbits) for p in medium.log] == expected
    assert len({bits for bits, _ in expected}) == len(expected)
