"""Enhanced ShockBurst packets as bits, and the receiver's address and CRC checks, for the tests.

Datasheet section 4.1 (format: address MSByte first, 9-bit packet control field = 6-bit length,
2-bit PID, NO_ACK; payload; CRC MSB first) and section 4.3 (CRC-16-CCITT: polynomial 0x1021,
initial value 0xFFFF, MSB first, no reflection, no final XOR, over address + PCF + payload; the
same CRC run over the packet including its CRC leaves 0).
"""

from __future__ import annotations

import binascii

CRC16_POLY = 0x1021
CRC16_INIT = 0xFFFF


def crc16_bits(bits: bytes, nbits: int, crc: int = CRC16_INIT) -> int:
    """CRC-16-CCITT over the first ``nbits`` bits of ``bits`` (MSB first).

    Whole bytes go through ``binascii.crc_hqx`` (the same polynomial, MSB first, no reflection),
    the remaining bits one at a time with the datasheet's step.
    """
    whole = nbits // 8
    crc = binascii.crc_hqx(bits[:whole], crc)
    if nbits % 8:
        byte = bits[whole]
        for k in range(nbits % 8):
            feedback = (crc >> 15) ^ ((byte >> (7 - k)) & 1)
            crc = (crc << 1) & 0xFFFF
            if feedback:
                crc ^= CRC16_POLY
    return crc


def pack_fields(fields: list[tuple[int, int]]) -> tuple[bytes, int]:
    """Concatenate (value, width) fields MSB first, zero-padded to bytes: (bytes, nbits)."""
    value = 0
    nbits = 0
    for field, width in fields:
        value = (value << width) | field
        nbits += width
    pad = -nbits % 8
    return (value << pad).to_bytes((nbits + pad) // 8, "big"), nbits


def esb_packet(address: bytes, payload: bytes, pid: int = 0, no_ack: bool = False,
               control_field: bool = True) -> tuple[bytes, int]:
    """The bits after the preamble of one packet; ``address`` in on-air order."""
    fields = [(byte, 8) for byte in address]
    if control_field:
        fields += [(len(payload), 6), (pid, 2), (int(no_ack), 1)]
    fields += [(byte, 8) for byte in payload]
    body, nbits = pack_fields(fields)
    return pack_fields([*fields, (crc16_bits(body, nbits), 16)])


def accepted(bits: bytes, nbits: int, address: bytes) -> bool:
    """What the receiver checks: its address matches and the CRC residue is zero."""
    return bits[:len(address)] == address and crc16_bits(bits, nbits) == 0


def payload_of(bits: bytes, address_bytes: int, payload_bytes: int) -> bytes:
    """The payload of an ESB packet: it starts after the address and the 9-bit PCF."""
    start = 8 * address_bytes + 9
    value = int.from_bytes(bits, "big") >> (8 * len(bits) - start - 8 * payload_bytes)
    return (value & ((1 << (8 * payload_bytes)) - 1)).to_bytes(payload_bytes, "big")
