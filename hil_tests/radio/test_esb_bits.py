"""The tests' packet builder and CRC checker against the datasheet's test vectors (section 4.3)."""

import pytest
from hypothesis import given
from hypothesis import strategies as st

from .esb_bits import accepted, crc16_bits, esb_packet, pack_fields, payload_of


def _crc_of(address, payload, pcf=None):
    fields = [(b, 8) for b in address]
    if pcf is not None:
        length, pid, no_ack = pcf
        fields += [(length, 6), (pid, 2), (no_ack, 1)]
    fields += [(b, 8) for b in payload]
    return crc16_bits(*pack_fields(fields))


@pytest.mark.parametrize(("address", "pcf", "payload", "crc"), [
    ("C8C8C3", (0b110011, 0b10, 0), "0B030500", 0x2320),          # B (capture)
    ("C8C8C4", (0b000100, 0b11, 1), "0B030500", 0x24E2),          # C (capture)
    ("C8C8C4", None, "0B030502", 0x8542),                         # D (capture, ShockBurst)
    ("406815", (0, 0, 0), "", 0x4820),                            # E (capture, empty ACK)
    ("E7E7E7E7E7", (1, 0, 0), "00", 0xB6F5),                      # F
    ("E7E7E7E7E7", (0, 0, 0), "", 0xD1E4),                        # G
    ("0504030201", (3, 0b01, 0), "112233", 0x434A),               # H
    ("0504030201", None, "112233", 0x5676),                       # I (ShockBurst)
])
def test_crc16_matches_the_datasheet_vectors(address, pcf, payload, crc):
    assert _crc_of(bytes.fromhex(address), bytes.fromhex(payload), pcf) == crc


def test_packet_layout():
    bits, nbits = esb_packet(bytes.fromhex("0504030201"), bytes.fromhex("112233"), pid=1)
    assert nbits == 8 * (5 + 3 + 2) + 9
    assert bits[:5] == bytes.fromhex("0504030201")
    assert (int.from_bytes(bits, "big") >> (8 * len(bits) - nbits)) & 0xFFFF == 0x434A
    assert payload_of(bits, 5, 3) == bytes.fromhex("112233")


@given(st.binary(max_size=32), st.integers(0, 3), st.booleans())
def test_a_packet_passes_and_any_burst_of_up_to_16_errors_fails(payload, pid, no_ack):
    address = bytes.fromhex("3443101001")
    bits, nbits = esb_packet(address, payload, pid, no_ack)
    assert accepted(bits, nbits, address)
    total = 8 * len(bits)
    value = int.from_bytes(bits, "big")
    for start in range(0, nbits - 16, 7):
        for burst in (0b1, 0b101, 0xFFFF):  # CRC-16 detects every burst of length <= 16
            width = burst.bit_length()
            flipped = value ^ (burst << (total - start - width))
            assert not accepted(flipped.to_bytes(len(bits), "big"), nbits, address)


@given(st.binary(max_size=40), st.integers(0, 0xFFFF))
def test_crc16_bytes_in_c_are_the_bitwise_shift_register(data, start):
    # update_bytes goes through binascii.crc_hqx for CRC-16; update_bits steps the register
    # (section 4.3) through its table, byte by byte; CRC-8 has no C path and must agree too
    from emulator.radio.esb import CRC8, CRC16
    bits = int.from_bytes(data, "big")
    assert CRC16.update_bytes(start, data) == CRC16.update_bits(start, bits, 8 * len(data))
    assert CRC8.update_bytes(start & 0xFF, data) == CRC8.update_bits(start & 0xFF, bits,
                                                                     8 * len(data))


@given(st.integers(0, (1 << 48) - 1), st.integers(0, 48), st.integers(0, 0xFFFF))
def test_update_bits_of_any_count_is_the_bitwise_shift_register(value, nbits, start):
    # whole bytes go through the byte table, the last 1..7 bits through the table of their
    # width: both must be the section 4.3 step applied bit by bit
    from emulator.radio.esb import CRC8, CRC16

    def stepped(crc, width, poly):
        for i in range(nbits - 1, -1, -1):
            feedback = (crc >> (width - 1) ^ value >> i) & 1
            crc = (crc << 1) & ((1 << width) - 1)
            if feedback:
                crc ^= poly
        return crc

    assert CRC16.update_bits(start, value, nbits) == stepped(start, 16, 0x1021)
    assert CRC8.update_bits(start & 0xFF, value, nbits) == stepped(start & 0xFF, 8, 0x07)


@given(st.integers(0, (1 << 40) - 1), st.sampled_from([2, 3, 4, 5]), st.binary(max_size=32),
       st.sampled_from([0, 1, 2]))
def test_shockburst_frames_are_their_fields_joined_with_the_bitwise_crc(address, aw, payload,
                                                                        crc_bytes):
    # a frame without PCF is built from whole bytes (esb._byte_aligned_frame); it must be the
    # section 4.1 field layout with the section 4.3 shift register over address and payload
    from emulator.radio.esb import CRC_BY_BYTES, encode
    on_air = (address & ((1 << 8 * aw) - 1)).to_bytes(aw, "big")
    fields = [(b, 8) for b in on_air + payload]
    body, nbits = pack_fields(fields)
    crc = CRC_BY_BYTES[crc_bytes]
    if crc is not None:
        register = crc.update_bits(crc.init, int.from_bytes(body, "big"), nbits)
        fields.append((register, 8 * crc_bytes))
    assert encode(address, aw, None, payload, crc_bytes) == pack_fields(fields)


@given(st.binary(min_size=1, max_size=40), st.integers(1, 320), st.sampled_from([0, 1, 2]))
def test_crc_check_of_whole_bytes_and_of_a_bit_tail_is_the_residue(bits, nbits, crc_bytes):
    # crc_fails takes byte-aligned frames through update_bytes and the rest through the cached
    # residue: both must be "the register after the frame's bits is not 0" (section 4.3)
    from emulator.radio.esb import CRC_BY_BYTES, crc_fails
    nbits = min(nbits, 8 * len(bits))
    crc = CRC_BY_BYTES[crc_bytes]
    assert crc_fails(crc_bytes, bits, nbits) == (crc is not None
                                                 and crc.residue(bits, nbits) != 0)
    frame, total = esb_packet(bits[:5].ljust(5, b"\x00"), bits[5:37], control_field=nbits % 2)
    assert not crc_fails(2, frame, total)
