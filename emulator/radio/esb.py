"""Enhanced ShockBurst and ShockBurst frames of the nRF24L01(+): bits on air, CRC, time on air.

On air, MSB first (nrf24l01.md §4.1): preamble (one byte), address (2..5 bytes, the register's
last byte first), the 9-bit packet control field (PCF: 6-bit length, 2-bit PID, NO_ACK) in
Enhanced ShockBurst only (§4.2), payload (0..32 bytes), CRC (0, 1 or 2 bytes). The CRC is a plain
MSB-first shift register over the address, PCF and payload bits in on-air order -- the PCF makes
everything after it one bit off the byte grid, so it is computed on bits, not bytes (§4.3).

Frames here are the bits *after* the preamble, packed MSB first into bytes with the last byte
padded with zeros, as :class:`emulator.radio.air.AirPacket` carries them.
"""

from __future__ import annotations

import binascii
from collections.abc import Callable
from functools import lru_cache

PREAMBLE_BITS = 8
PCF_BITS = 9
MAX_PAYLOAD = 32
DATA_RATES_BPS = (250_000, 1_000_000, 2_000_000)
# PCF length field value sent with static payload lengths (nrf24l01.md §9 #4: 0b110011 seen on air)
STATIC_LENGTH_FIELD = 0x33


class CRC:
    """An MSB-first CRC without reflection or final XOR (nrf24l01.md §4.3).

    Per bit ``b``: ``fb = msb(crc) ^ b; crc = crc << 1 (mod 2^width); if fb: crc ^= poly``.
    :meth:`update_bytes` does eight such steps per byte through a table; for the 16-bit
    register with polynomial 0x1021 it calls ``binascii.crc_hqx``, which is that same
    MSB-first shift register (no reflection, no final XOR) in C. Fewer than eight bits (the
    PCF's ninth, a frame's last bits) go through a table of their own width: k steps with
    input ``u`` are ``crc << k`` XOR the k zero-input steps of ``top_k(crc) ^ u`` (the
    register is linear), which is what ``partial_tables[k]`` holds.
    """

    __slots__ = ("_bytes_in_c", "bytes", "init", "mask", "partial_tables", "poly", "table",
                 "width")

    def __init__(self, width: int, poly: int, init: int) -> None:
        self.width = width
        self.bytes = width // 8
        self.poly = poly
        self.init = init
        self.mask = (1 << width) - 1
        self.table = tuple(self._shift_bits(byte << (width - 8), 8) for byte in range(256))
        self.partial_tables = tuple(
            tuple(self._shift_bits(top << (width - k), k) for top in range(1 << k))
            for k in range(8))
        self._bytes_in_c: Callable[[bytes, int], int] | None = (
            binascii.crc_hqx if (width, poly) == (16, 0x1021) else None)

    def _shift_bits(self, crc: int, nbits: int) -> int:
        """The register after ``nbits`` steps with zero input bits."""
        for _ in range(nbits):
            crc = ((crc << 1) ^ self.poly if crc >> (self.width - 1) & 1 else crc << 1) & self.mask
        return crc

    def update_bits(self, crc: int, value: int, nbits: int) -> int:
        """Shift the ``nbits`` low bits of ``value`` (MSB first) through the register."""
        mask, table, down = self.mask, self.table, self.width - 8
        while nbits >= 8:
            nbits -= 8
            byte = value >> nbits & 0xFF
            crc = ((crc << 8) & mask) ^ table[(crc >> down ^ byte) & 0xFF]
        if nbits:  # the last 1..7 bits in one step of their own width
            top = (crc >> (self.width - nbits) ^ value) & ((1 << nbits) - 1)
            crc = ((crc << nbits) & mask) ^ self.partial_tables[nbits][top]
        return crc

    def update_bytes(self, crc: int, data: bytes) -> int:
        """Shift whole bytes (each MSB first) through the register."""
        in_c = self._bytes_in_c
        if in_c is not None:
            return in_c(data, crc)
        table, mask, down = self.table, self.mask, self.width - 8
        for byte in data:
            crc = ((crc << 8) & mask) ^ table[(crc >> down ^ byte) & 0xFF]
        return crc

    def residue(self, bits: bytes, nbits: int) -> int:
        """The register after the first ``nbits`` bits of ``bits``, from the initial value.

        Over a frame followed by its own CRC the residue is 0.
        """
        whole, rest = divmod(nbits, 8)
        crc = self.update_bytes(self.init, bits[:whole])
        if rest:
            crc = self.update_bits(crc, bits[whole] >> (8 - rest), rest)
        return crc


# x^8 + x^2 + x + 1, initial 0xFF; x^16 + x^12 + x^5 + 1, initial 0xFFFF (nrf24l01.md §4.3)
CRC8 = CRC(8, 0x07, 0xFF)
CRC16 = CRC(16, 0x1021, 0xFFFF)
CRC_BY_BYTES: dict[int, CRC | None] = {0: None, 1: CRC8, 2: CRC16}


def bit_time_ns(data_rate_bps: int) -> int:
    """One bit on air in integer nanoseconds (exact for 250 kbps, 1 Mbps and 2 Mbps)."""
    ns, rest = divmod(10**9, data_rate_bps)
    if rest:
        raise ValueError(f"data_rate_bps={data_rate_bps!r} is not allowed: one of "
                         f"{', '.join(map(str, DATA_RATES_BPS))}")
    return ns


def frame_bits(address_bytes: int, payload_bytes: int, crc_bytes: int, esb: bool = True) -> int:
    """Bits after the preamble: address, PCF (Enhanced ShockBurst only), payload, CRC."""
    return 8 * (address_bytes + payload_bytes + crc_bytes) + (PCF_BITS if esb else 0)


def time_on_air_ns(address_bytes: int, payload_bytes: int, crc_bytes: int, data_rate_bps: int,
                   esb: bool = True) -> int:
    """T_OA = (8 (1 + AW + PL + CRC) + 9) / R, without the 9 in ShockBurst (nrf24l01.md §4.4)."""
    bits = PREAMBLE_BITS + frame_bits(address_bytes, payload_bytes, crc_bytes, esb)
    return bits * bit_time_ns(data_rate_bps)


def packet_control(length: int, pid: int, no_ack: bool) -> int:
    """The 9-bit PCF: length[8:3], PID[2:1], NO_ACK[0] (nrf24l01.md §4.1)."""
    return (length & 0x3F) << 3 | (pid & 3) << 1 | (1 if no_ack else 0)


def preamble(bits: bytes) -> int:
    """The preamble sent before ``bits``: 0xAA if the first address bit is 1, else 0x55."""
    return 0xAA if bits and bits[0] & 0x80 else 0x55


@lru_cache(maxsize=256)
def _address_crc(address: int, address_bytes: int, crc_bytes: int) -> int:
    crc = CRC_BY_BYTES[crc_bytes]
    if crc is None:
        return 0
    return crc.update_bytes(crc.init, address.to_bytes(address_bytes, "big"))


def encode(address: int, address_bytes: int, pcf: int | None, payload: bytes,
           crc_bytes: int) -> tuple[bytes, int]:
    """A frame's bits after the preamble, packed MSB first, and their number.

    ``address`` is the register value; its low ``address_bytes`` bytes go on air, the
    highest-numbered byte first. ``pcf`` is None for a ShockBurst frame. Enhanced ShockBurst
    frames that repeat (ACKs, retransmissions) come from a cache; a ShockBurst frame is its
    bytes joined (:func:`shockburst_framer`), which costs less than a look-up.
    """
    address &= (1 << 8 * address_bytes) - 1
    if pcf is None:
        frame = shockburst_framer(address, address_bytes, crc_bytes)(payload)
        return frame, 8 * len(frame)
    return _esb_frame(address, address_bytes, pcf, payload, crc_bytes)


@lru_cache(maxsize=1024)
def _esb_frame(address: int, address_bytes: int, pcf: int, payload: bytes,
               crc_bytes: int) -> tuple[bytes, int]:
    """An Enhanced ShockBurst frame of an address already cut to its width: the 9-bit PCF puts
    what follows off the byte grid, so the fields are assembled as one integer."""
    crc = CRC_BY_BYTES[crc_bytes]
    value = address << PCF_BITS | pcf
    nbits = 8 * address_bytes + PCF_BITS
    state = _address_crc(address, address_bytes, crc_bytes)
    if crc is not None:
        state = crc.update_bits(state, pcf, PCF_BITS)
    if payload:
        value = value << 8 * len(payload) | int.from_bytes(payload, "big")
        nbits += 8 * len(payload)
        if crc is not None:
            state = crc.update_bytes(state, payload)
    if crc is not None:
        value = value << crc.width | state
        nbits += crc.width
    pad = -nbits % 8
    return (value << pad).to_bytes((nbits + pad) // 8, "big"), nbits


@lru_cache(maxsize=256)
def shockburst_framer(address: int, address_bytes: int,
                      crc_bytes: int) -> Callable[[bytes], bytes]:
    """The ShockBurst frames (no PCF) of one address: ``framer(payload)`` is the frame's bytes.

    Address, payload and CRC are each whole bytes, so a frame is their bytes joined -- what
    the bit assembly of :func:`_esb_frame` gives with no padding. The address bytes and the
    CRC register after them are the same for every payload and worked out here once; a
    sender keeps its framer while its address, width and CRC length stay as they are.
    """
    address &= (1 << 8 * address_bytes) - 1
    head = address.to_bytes(address_bytes, "big")
    crc = CRC_BY_BYTES[crc_bytes]
    if crc is None:
        return head.__add__
    after_address = _address_crc(address, address_bytes, crc_bytes)
    in_c = crc._bytes_in_c
    if in_c is not None:  # CRC-16: the register's bytes step in C
        def framer(payload: bytes) -> bytes:
            return head + payload + in_c(payload, after_address).to_bytes(2, "big")
        return framer
    update, size = crc.update_bytes, crc.bytes

    def framer_by_table(payload: bytes) -> bytes:
        return head + payload + update(after_address, payload).to_bytes(size, "big")
    return framer_by_table


def crc_fails(crc_bytes: int, bits: bytes, nbits: int) -> bool:
    """True unless the first ``nbits`` bits end in a valid CRC of ``crc_bytes``.

    Frames ending off the byte grid (Enhanced ShockBurst, with its 9-bit PCF) are checked once
    per frame and kept in a cache, as ACKs and retransmissions repeat; a byte-aligned frame
    (ShockBurst) is one pass over whole bytes, cheaper than the look-up.
    """
    crc = CRC_BY_BYTES[crc_bytes]
    if crc is None:
        return False
    if nbits & 7:
        return _residue_fails(crc_bytes, bits, nbits)
    in_c = crc._bytes_in_c  # (update_bytes's own first step, taken here)
    if in_c is not None:
        return in_c(bits[:nbits >> 3], crc.init) != 0
    return crc.update_bytes(crc.init, bits[:nbits >> 3]) != 0


@lru_cache(maxsize=1024)
def _residue_fails(crc_bytes: int, bits: bytes, nbits: int) -> bool:
    return CRC_BY_BYTES[crc_bytes].residue(bits, nbits) != 0


def read_bits(bits: bytes, start: int, count: int) -> int:
    """The ``count``-bit field starting ``start`` bits into ``bits`` (MSB first)."""
    first = start >> 3
    last = (start + count + 7) >> 3
    chunk = int.from_bytes(bits[first:last], "big")
    return chunk >> (8 * (last - first) - (start - 8 * first) - count) & ((1 << count) - 1)


def read_bytes(bits: bytes, start: int, count: int) -> bytes:
    """``count`` bytes starting ``start`` bits into ``bits`` (any bit alignment)."""
    if not start & 7:
        first = start >> 3
        return bits[first:first + count]
    return read_bits(bits, start, 8 * count).to_bytes(count, "big")
