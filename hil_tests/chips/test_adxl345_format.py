"""ADXL345 output encoding in every range and mode (adxl345.md 3.1-3.5, 4.5)."""

from __future__ import annotations

import math
import struct

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from emulator.chips.adxl345 import ADXL345
from emulator.chips.adxl345_format import NATIVE_MAX, NATIVE_MIN, OutputFormat
from emulator.chips.base import NoiseStream
from emulator.clock import VirtualClock

from .test_adxl345_support import make_bench, signed16

RANGES = (0, 1, 2, 3)


def words(bench, data_format: int, bw_rate: int = 0x0A, g=(0.0, 0.0, 1.0)):
    """The three data words of the first sample after measuring starts with ``g`` applied."""
    bench.chip.set_constant_input(tuple(v * 9.80665 for v in g))
    bench.measure(data_format=data_format, bw_rate=bw_rate)
    bench.advance_ms(1.1 + 1e3 / (3200 / 2 ** (15 - (bw_rate & 0x0F))) + 0.01)
    return struct.unpack("<HHH", bench.rd(0x32, 6))


def expected_word(g: float, full_res: bool, range_code: int, left: bool) -> int:
    """Datasheet encoding: 256 LSB/g (full-res) or 256/2^range (10-bit), clipped, justified.

    The 10-bit value is the 13-bit count with its low bits dropped (the documented choice where
    3.9 leaves rounding open).
    """
    bits = 10 + range_code if full_res else 10
    code = math.floor(g * 256 + 0.5) >> (0 if full_res else range_code)
    code = max(-(1 << (bits - 1)), min((1 << (bits - 1)) - 1, code))
    return ((code << (16 - bits)) if left else code) & 0xFFFF


def test_datasheet_examples():
    assert words(make_bench(ideal=True), 0x08)[2] == 0x0100  # full-res +1 g: X0 0x00, X1 0x01
    assert words(make_bench(ideal=True), 0x08, g=(0, 0, -1))[2] == 0xFF00  # -1 g
    assert words(make_bench(ideal=True), 0x0F)[2] == 0x0800  # full-res +-16 g left +1 g
    assert words(make_bench(ideal=True), 0x04)[2] == 0x4000  # 10-bit +-2 g left +1 g


@pytest.mark.parametrize("range_code", RANGES)
@pytest.mark.parametrize("full_res", [False, True])
@pytest.mark.parametrize("left", [False, True])
def test_encoding_in_every_range_and_mode(range_code, full_res, left):
    lsb_g = 1 / 256 if full_res else (1 << range_code) / 256
    span = 2 << range_code  # +-2, 4, 8, 16 g
    for g in (0.0, 1.0, -1.0, 13 * lsb_g, -27 * lsb_g, span * 0.9, -span * 0.9, span * 1.5,
              -span * 1.5):
        fmt = (0x08 if full_res else 0) | (0x04 if left else 0) | range_code
        got = words(make_bench(ideal=True), fmt, g=(g, -g, 0.0))
        code_g = max(-16.0, min(4095 / 256, g))  # the sensor's own 13-bit span
        neg_g = max(-16.0, min(4095 / 256, -g))
        assert got[0] == expected_word(code_g, full_res, range_code, left), g
        assert got[1] == expected_word(neg_g, full_res, range_code, left), g


def test_right_justified_words_are_sign_extended():
    x, y, _ = words(make_bench(ideal=True), 0x08, g=(-0.5, -1.9, 0))
    assert signed16(x) == -128 and signed16(y) == round(-1.9 * 256)
    assert x & 0xFE00 == 0xFE00  # sign bits above the 10 data bits


def test_clipping_instead_of_rollover():
    assert words(make_bench(ideal=True), 0x08, g=(5, -5, 0))[:2] == (0x01FF, 0xFE00)
    assert words(make_bench(ideal=True), 0x01, g=(5, -5, 0))[:2] == (0x01FF, 0xFE00)
    assert words(make_bench(ideal=True), 0x0B, g=(40, -40, 0))[:2] == (0x0FFF, 0xF000)


@pytest.mark.parametrize("code", [0x0E, 0x0F])
def test_lsb_is_zero_at_1600_and_3200_hz_in_full_res_and_2g(code):
    odd = 3 / 256  # code 3 at 256 LSB/g
    assert signed16(words(make_bench(ideal=True), 0x0B, code, g=(odd, 0, 1))[0]) == 2
    assert signed16(words(make_bench(ideal=True), 0x00, code, g=(odd, 0, 1))[0]) == 2
    assert words(make_bench(ideal=True), 0x0C, code, g=(odd, 0, 1))[0] & 0x0008 == 0
    odd4 = 3 / 128  # code 3 in 10-bit +-4 g: LSB valid there
    assert signed16(words(make_bench(ideal=True), 0x01, code, g=(odd4, 0, 1))[0]) == 3


def test_lsb_is_valid_at_800_hz():
    assert signed16(words(make_bench(ideal=True), 0x0B, 0x0D, g=(3 / 256, 0, 1))[0]) == 3


@pytest.mark.parametrize("range_code, lsbs_per_offset", [(0, 4), (1, 2), (2, 1)])
def test_offset_registers_add_15_6_mg_per_lsb_in_10_bit_ranges(range_code, lsbs_per_offset):
    bench = make_bench(ideal=True)
    bench.wr(0x1E, 0x05, 0xFD, 0x00)  # +5, -3, 0 offset LSBs
    x, y, z = (signed16(w) for w in words(bench, range_code, g=(0, 0, 0)))
    assert (x, y, z) == (5 * lsbs_per_offset, -3 * lsbs_per_offset, 0)


def test_offset_registers_in_full_res_and_16g_10_bit():
    bench = make_bench(ideal=True)
    bench.wr(0x1E, 0x7F, 0x80, 0x02)  # +127, -128, +2
    x, y, z = (signed16(w) for w in words(bench, 0x0B, g=(0, 0, 0)))
    assert (x, y, z) == (508, -512, 8)  # 4 full-res LSBs per offset LSB, any range (3.5)
    bench = make_bench(ideal=True)
    bench.wr(0x1E, 0x02, 0x03, 0xFF)
    x, y, z = (signed16(w) for w in words(bench, 0x03, g=(0, 0, 0)))
    assert (x, y, z) == (1, 1, -1)  # half an LSB each: 10-bit values are floored (docs)


def test_offset_is_added_before_clipping():
    bench = make_bench(ideal=True)
    bench.wr(0x1E, 0x7F)
    assert words(bench, 0x08, g=(1.9, 0, 0))[0] == 0x01FF


def test_self_test_shifts_x_up_y_down_z_up_after_settling():
    bench = make_bench(ideal=True)
    base = [signed16(w) for w in words(bench, 0x0B)]
    window = bench.chip.errors.self_test_g
    bench.wr(0x31, 0x8B)
    period_ms = 10.0
    samples = []
    for _ in range(6):
        bench.advance_ms(period_ms)
        samples.append([signed16(w) for w in struct.unpack("<HHH", bench.rd(0x32, 6))])
    final = [round(256 * window[i]) for i in range(3)]
    assert [s - b for s, b in zip(samples[-1], base, strict=True)] == pytest.approx(final, abs=1)
    assert samples[0][0] - base[0] < final[0]  # still settling (about 4 samples, 4.2)
    assert window[0] > 0 > window[1] and window[2] > 0  # signs X +, Y -, Z + (4.5)


@given(counts=st.integers(NATIVE_MIN - 600, NATIVE_MAX + 600), data_format=st.integers(0, 15),
       code=st.integers(0, 15))
def test_fast_encoder_equals_the_reference_encoding(counts, data_format, code):
    fmt = OutputFormat.from_registers(data_format, code)
    packed = fmt.encoder()(counts, -counts, 0)
    assert struct.unpack("<HHH", packed) == (fmt.word(counts), fmt.word(-counts), fmt.word(0))


@given(st.lists(st.tuples(st.integers(0, 0x0F) | st.sampled_from([0x08, 0x0B, 0x2B]),
                          st.integers(0x06, 0x1F), st.tuples(*[st.integers(0, 255)] * 3)),
                min_size=1, max_size=3),
       st.tuples(*[st.floats(-300.0, 300.0, allow_nan=False)] * 3),
       st.integers(0, 3), st.booleans(), st.integers(0, 10**10))
def test_the_data_bytes_in_one_step_are_the_encoded_counts(settings_seq, force, level, ideal, t):
    """``_data_of`` (counts and encoding in one function, for samples no detector looks at)
    gives ``_encode(*_counts(...))``'s bytes and draws the same noise, in every format, rate
    and offset, also after DATA_FORMAT, BW_RATE and OFSx writes (which build it again)."""
    chip = ADXL345(VirtualClock(), rng=np.random.default_rng(5), ideal=ideal)
    chip.set_constant_input(force)
    for data_format, bw_rate, offsets in settings_seq:
        chip.write_register(0x31, data_format)
        chip.write_register(0x2C, bw_rate)
        for reg, value in zip((0x1E, 0x1F, 0x20), offsets, strict=True):
            chip.write_register(reg, value)
        one_step, general = (NoiseStream(np.random.default_rng(9)) for _ in range(2))
        sigma = chip._sigma_output
        for _ in range(2):
            assert chip._data_of(t, level, one_step, sigma) == \
                chip._encode(*chip._counts(t, level, general, sigma))
