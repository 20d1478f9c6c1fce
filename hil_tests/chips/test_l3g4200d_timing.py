"""L3G4200D behaviour over virtual time: ODR/BW, FS, power modes, axes, BDU, STATUS, temperature.

Timing-exact checks read through ``chip.read_register`` (what both front ends call) so that no
bus time moves the clock between the instants under test.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from emulator.chips.l3g4200d_regs import LPF1_CUTOFF_HZ, LPF2_CUTOFF_HZ, ODR_HZ

from .test_l3g4200d_rig import fit_amplitude, make_rig

MS = 1_000_000
DR_BW = list(itertools.product(range(4), range(4)))


def sine_input(amplitude_dps: float, freq_hz: float):
    a = math.radians(amplitude_dps)
    w = 2 * math.pi * freq_hz * 1e-9
    return lambda t: (0.0, 0.0, a * math.sin(w * t))


# -- ODR and LPF2 ---------------------------------------------------------------------------------
@pytest.mark.parametrize(("dr", "bw"), DR_BW)
def test_output_data_rate(dr: int, bw: int) -> None:
    """Section 5.1: DR selects 100/200/400/800 Hz (BW does not change the rate)."""
    rig = make_rig(ideal=True, turn_on_ms=0.0)
    rig.write(0x24, 0x40)
    rig.write(0x2E, 0x20)  # FIFO mode: count the samples
    rig.chip.write_register(0x20, dr << 6 | bw << 4 | 0x0F)
    t0 = rig.clock.now_ns
    period = 1_000_000_000 // ODR_HZ[dr]
    rig.clock.advance_to(t0 + 20 * period - 1)
    assert rig.chip.read_register(0x2F) & 0x1F == 19
    rig.clock.advance(1)
    assert rig.chip.read_register(0x2F) & 0x1F == 20
    assert rig.chip.odr_hz == ODR_HZ[dr]


@pytest.mark.parametrize(("dr", "bw"), DR_BW)
def test_lpf2_cut_off_is_minus_3_db(dr: int, bw: int) -> None:
    """Section 5.1: the BW column is LPF2's cut-off; Out_Sel = 1x puts LPF2 in the path."""
    odr, fc = ODR_HZ[dr], LPF2_CUTOFF_HZ[dr][bw]
    amplitudes = []
    for out_sel in (0b00, 0b10):
        rig = make_rig(ideal=True, turn_on_ms=0.0)
        rig.chip.connect_input(sine_input(200.0, fc))
        rig.write(0x24, out_sel)
        rig.write(0x20, dr << 6 | bw << 4 | 0x0F)
        rows = rig.collect(700)[100:, 2]
        amplitudes.append(fit_amplitude(rows, fc, odr))
    assert amplitudes[1] / amplitudes[0] == pytest.approx(1 / math.sqrt(2), abs=0.005)


@pytest.mark.parametrize("dr", range(4))
def test_lpf1_cut_off_is_the_configured_one(dr: int) -> None:
    """Section 5.1 [C/I]: LPF1 is first order at the option's cut-off (default AN4505 values)."""
    odr, fc = ODR_HZ[dr], LPF1_CUTOFF_HZ[dr]
    rig = make_rig(ideal=True, turn_on_ms=0.0)
    rig.chip.connect_input(sine_input(200.0, fc))
    rig.write(0x20, dr << 6 | 0x0F)
    rows = rig.collect(600)[50:, 2]
    assert fit_amplitude(rows, fc, odr) * 8.75e-3 == pytest.approx(200 / math.sqrt(2), rel=0.005)


def test_lpf1_cut_off_option() -> None:
    rig = make_rig(ideal=True, turn_on_ms=0.0, lpf1_cutoff_hz=(10.0, 54.0, 78.0, 93.0))
    rig.chip.connect_input(sine_input(200.0, 10.0))
    rig.write(0x20, 0x0F)
    rows = rig.collect(600)[50:, 2]
    assert fit_amplitude(rows, 10.0, 100) * 8.75e-3 == pytest.approx(200 / math.sqrt(2), rel=0.005)
    assert rig.chip.describe()["config"]["lpf1_cutoff_hz"] == 10.0


# -- full scale ---------------------------------------------------------------------------------
@pytest.mark.parametrize(("dr", "bw", "fs"), [(dr, bw, fs) for dr, bw in DR_BW for fs in range(4)])
def test_every_rate_bandwidth_and_scale(dr: int, bw: int, fs: int) -> None:
    """Sections 3.4, 5.4: 8.75/17.5/70 mdps/digit; FS = 11 is 2000 dps as FS = 10."""
    full_scale = (250, 500, 2000, 2000)[fs]
    sensitivity = {250: 8.75e-3, 500: 17.5e-3, 2000: 70e-3}[full_scale]
    rates = (0.8 * full_scale, -0.5 * full_scale, 0.25 * full_scale)
    rig = make_rig(ideal=True, turn_on_ms=0.0)
    rig.chip.set_constant_input(tuple(math.radians(r) for r in rates))
    rig.write(0x23, fs << 4)
    rig.write(0x24, 0x02)  # LPF2 in the path
    rig.power_on(dr << 6 | bw << 4 | 0x0F, settle_samples=60)
    assert rig.chip.full_scale_dps == full_scale
    for raw, rate in zip(rig.raw(), rates, strict=True):
        assert abs(raw - rate / sensitivity) <= 0.5 + 1e-6


@pytest.mark.parametrize(("fs", "limit"), [(0, 32767 * 8.75e-3), (1, 32767 * 17.5e-3),
                                           (2, 32767 * 70e-3)])
def test_saturation_at_the_int16_limits(fs: int, limit: float) -> None:
    """Section 3.9: about +-286.7 / +-573.4 / +-2293.7 dps."""
    rig = make_rig(ideal=True, turn_on_ms=0.0)
    rig.chip.set_constant_input((math.radians(1.2 * limit), math.radians(-1.2 * limit), 0.0))
    rig.write(0x23, fs << 4)
    rig.power_on()
    assert rig.raw()[:2] == (32767, -32768)


def test_new_scale_applies_to_new_samples_only() -> None:
    """Section 3.16 [I]: FIFO words already stored are not rescaled."""
    rig = make_rig(ideal=True, turn_on_ms=0.0)
    rig.chip.set_constant_input((0.0, 0.0, math.radians(100.0)))
    rig.power_on()
    rig.write(0x24, 0x40)
    rig.write(0x2E, 0x20)
    rig.chip.clock.advance(rig.period_ns * 3)
    rig.write(0x23, 0x10)  # 500 dps
    rig.chip.clock.advance(rig.period_ns * 20)
    z = [rig.raw()[2] for _ in range(8)]
    old, new = round(100 / 8.75e-3), round(100 / 17.5e-3)
    assert z == sorted(z, reverse=True)
    assert set(z) == {old, new}
    assert z.count(old) in (3, 4)  # stored before the write, at the old scale


# -- power modes --------------------------------------------------------------------------------
def test_power_down_default_reads_zero_and_never_sets_zyxda() -> None:
    """Section 9 item 4: CTRL_REG1 resets to 0x07 (PD = 0)."""
    rig = make_rig()
    rig.chip.set_constant_input((1.0, 1.0, 1.0))
    rig.clock.advance(1_000 * MS)
    assert rig.chip.mode == "power-down"
    assert rig.read1(0x27) == 0x00
    assert rig.raw() == (0, 0, 0)


@pytest.mark.parametrize("turn_on_ms", [100.0, 20.0, 0.0])
def test_turn_on_time(turn_on_ms: float) -> None:
    """Section 5.2 [C/I]: power-down to normal takes the turn-on time (configurable)."""
    rig = make_rig(turn_on_ms=turn_on_ms)
    chip = rig.chip
    t0 = rig.clock.now_ns
    chip.write_register(0x20, 0x0F)
    first = t0 + max(10 * MS, round(turn_on_ms * MS))
    rig.clock.advance_to(first - 1)
    assert chip.read_register(0x27) == 0x00
    rig.clock.advance(1)
    assert chip.read_register(0x27) == 0x0F
    assert chip.mode == "normal"


@pytest.mark.parametrize(("out_sel", "periods"), [(0b00, 1), (0b10, 6)])
def test_sleep_and_wake_up(out_sel: int, periods: int) -> None:
    """Section 5.2: sleep (PD = 1, no axis) makes no data; waking takes 1/ODR, 6/ODR with LPF2."""
    rig = make_rig(turn_on_ms=10.0)
    chip = rig.chip
    chip.write_register(0x24, out_sel)
    chip.write_register(0x20, 0x08)
    assert chip.mode == "sleep"
    rig.clock.advance(500 * MS)
    assert chip.read_register(0x27) == 0x00
    t0 = rig.clock.now_ns
    chip.write_register(0x20, 0x0F)
    rig.clock.advance_to(t0 + periods * 10 * MS - 1)
    assert chip.read_register(0x27) == 0x00
    rig.clock.advance(1)
    assert chip.read_register(0x27) == 0x0F


def test_registers_stay_writable_in_power_down_and_outputs_hold() -> None:
    rig = make_rig(ideal=True, turn_on_ms=0.0)
    rig.chip.set_constant_input((0.0, math.radians(50.0), 0.0))
    rig.power_on()
    held = rig.raw()
    rig.write(0x20, 0x07)
    rig.chip.set_constant_input((0.0, math.radians(-50.0), 0.0))
    rig.write(0x32, 0x12)
    rig.clock.advance(100 * MS)
    assert rig.read1(0x32) == 0x12
    assert rig.raw() == held
    assert rig.read1(0x27) == 0x00


def test_rate_change_restarts_sample_timing() -> None:
    """Section 3.16: an ODR change restarts the sample timing at the write."""
    rig = make_rig(turn_on_ms=0.0)
    chip = rig.chip
    chip.write_register(0x20, 0x0F)
    rig.clock.advance(15 * MS)
    chip.read_block(0x28, 6, True)
    chip.write_register(0x20, 0xCF)  # 800 Hz from now: the next sample 1.25 ms later
    rig.clock.advance(1_250_000 - 1)
    assert chip.read_register(0x27) & 0x08 == 0
    rig.clock.advance(1)
    assert chip.read_register(0x27) & 0x08


# -- axes ---------------------------------------------------------------------------------------
def test_disabled_axis_holds_and_drops_out_of_status() -> None:
    """Section 3.16 [I]: a disabled axis holds its last value; ZYXDA needs the enabled axes."""
    rig = make_rig(ideal=True, turn_on_ms=0.0)
    rig.chip.set_constant_input(tuple(math.radians(v) for v in (10.0, 20.0, 30.0)))
    rig.power_on()
    before = rig.raw()
    rig.write(0x20, 0x0D)  # Y off
    rig.chip.set_constant_input(tuple(math.radians(v) for v in (-10.0, -20.0, -30.0)))
    rig.wait_samples(40)
    x, y, z = rig.raw()
    assert y == before[1]
    assert (x, z) == (round(-10 / 8.75e-3), round(-30 / 8.75e-3))
    rig.wait_samples(1)
    assert rig.read1(0x27) == 0x0D  # ZYXDA ZDA XDA
    rig.read(0x80 | 0x28, 2)
    assert rig.read1(0x27) == 0x0C  # X read: ZYXDA waits for Z
    rig.read(0x80 | 0x2C, 2)
    assert rig.read1(0x27) == 0x00


@pytest.mark.parametrize(("order", "bit_of_x"), [("xyz", 0), ("yxz", 1), ("zyx", 2)])
def test_axis_bit_order_option(order: str, bit_of_x: int) -> None:
    """Section 3.1 [C]: only X enabled, by the bit this order gives X."""
    rig = make_rig(ideal=True, turn_on_ms=0.0, axis_bit_order=order)
    rig.chip.set_constant_input(tuple(math.radians(v) for v in (10.0, 20.0, 30.0)))
    rig.power_on(0x08 | 1 << bit_of_x)
    assert rig.raw() == (round(10 / 8.75e-3), 0, 0)
    assert rig.read1(0x27) == 0x00
    rig.wait_samples(1)
    assert rig.read1(0x27) == 0x09


# -- BDU and STATUS ------------------------------------------------------------------------------
def _stepping_rig(bdu: bool):
    """X reads 255 LSB, then 256 LSB from the next sample on (LPF1 settled, ideal)."""
    rig = make_rig(ideal=True, turn_on_ms=0.0)
    rig.write(0x23, 0x80 if bdu else 0x00)
    rig.chip.set_constant_input((math.radians(255 * 8.75e-3), 0.0, 0.0))
    rig.power_on(settle_samples=60)
    return rig


def test_without_bdu_separate_byte_reads_tear() -> None:
    """Sections 5.3, 9 item 2: L from one sample and H from the next."""
    rig = _stepping_rig(bdu=False)
    low = rig.read1(0x28)
    rig.chip.set_constant_input((math.radians(256 * 8.75e-3), 0.0, 0.0))
    rig.wait_samples(40)
    high = rig.read1(0x29)
    assert (high << 8 | low) == 0x01FF  # neither 255 nor 256


def test_with_bdu_a_pair_holds_until_both_bytes_are_read() -> None:
    """Section 5.3: the locked pair keeps its sample; the newest arrives at the release."""
    rig = _stepping_rig(bdu=True)
    low = rig.read1(0x28)
    rig.chip.set_constant_input((math.radians(256 * 8.75e-3), 0.0, 0.0))
    rig.wait_samples(40)
    assert rig.read1(0x27) & 0x11 == 0x11  # XDA, XOR: samples came while the pair was locked
    high = rig.read1(0x29)
    assert (high << 8 | low) == 255
    assert rig.read1(0x27) & 0x11 == 0  # the completed pair clears both
    assert rig.read(0xA8, 2) == bytes([0x00, 0x01])  # released: the newest sample


def test_bdu_locks_each_pair_separately() -> None:
    """Section 5.3 [I]: a per-pair lock; Y, Z keep updating while X is locked."""
    rig = _stepping_rig(bdu=True)
    rig.read1(0x29)
    rig.chip.set_constant_input((math.radians(256 * 8.75e-3), math.radians(1.0), 0.0))
    rig.wait_samples(40)
    assert rig.read(0xAA, 2) == round(1.0 / 8.75e-3).to_bytes(2, "little")
    assert rig.read1(0x28) == 0xFF


def _sample_log(seed_rig, n: int) -> set[int]:
    """Every X value the chip produces, from a twin rig that bursts once per sample."""
    values = set()
    for _ in range(n):
        seed_rig.clock.advance(seed_rig.period_ns)
        values.add(int.from_bytes(seed_rig.chip.read_block(0x28, 6, True)[0][:2], "little",
                                  signed=True))
    return values


def _ramp(t: int) -> tuple[float, float, float]:
    return (math.radians(0.5 + 1e-9 * t * 40.0), 0.0, 0.0)  # 40 dps/s, crossing bytes often


@given(steps=st.lists(st.tuples(st.sampled_from([0x28, 0x29]), st.integers(0, 3_000_000)),
                      min_size=2, max_size=40))
def test_bdu_pairs_always_come_from_one_sample(steps: list[tuple[int, int]]) -> None:
    """Invariant: with BDU, any L/H single-byte reads, at any times, assemble a real sample."""
    rigs = []
    for bdu in (True, False):
        rig = make_rig(ideal=True, turn_on_ms=0.0)
        rig.chip.connect_input(_ramp)
        rig.write(0x23, 0x80 if bdu else 0x00)
        rig.chip.write_register(0x20, 0xCF)
        rigs.append(rig)
    chip = rigs[0].chip
    t0 = rigs[0].clock.now_ns
    pending: dict[int, int] = {}
    assembled = []
    for addr, wait in steps:
        rigs[0].clock.advance(wait)
        byte = chip.read_register(addr)
        other = addr ^ 1
        if other in pending:
            low, high = (pending.pop(other), byte) if addr == 0x29 else (byte, pending.pop(other))
            assembled.append(int.from_bytes(bytes([low, high]), "little", signed=True))
        else:
            pending[addr] = byte
    twin = rigs[1]
    twin.clock.advance_to(t0)
    produced = _sample_log(twin, (rigs[0].clock.now_ns - t0) // twin.period_ns + 1) | {0}
    assert set(assembled) <= produced


def test_status_flags_set_overrun_and_clear_per_axis() -> None:
    """Section 3.8 [I rules]: DA per new sample, OR when unread data is overwritten."""
    rig = make_rig(turn_on_ms=0.0)
    chip = rig.chip
    chip.write_register(0x20, 0x0F)
    rig.clock.advance(10 * MS)
    assert chip.read_register(0x27) == 0x0F
    rig.clock.advance(10 * MS)
    assert chip.read_register(0x27) == 0xFF
    chip.read_register(0x28)
    assert chip.read_register(0x27) == 0xFF  # the L byte alone does not complete X
    chip.read_register(0x29)
    assert chip.read_register(0x27) == 0xEE
    chip.read_block(0x2A, 4, True)
    assert chip.read_register(0x27) == 0x00


def test_zyxda_polling_sees_every_sample_once() -> None:
    """A driver polling ZYXDA and reading the block gets exactly one sample per period."""
    rig = make_rig(turn_on_ms=0.0)
    rig.write(0x20, 0x4F)
    fresh = 0
    end = rig.clock.now_ns + 102_500_000  # between the 20th and the 21st sample
    while rig.clock.now_ns < end:
        if rig.read1(0x27) & 0x08:
            rig.read(0xA8, 6)
            fresh += 1
    assert fresh == 20  # 200 Hz for 100 ms
    assert not rig.read1(0x27) & 0x80


# -- temperature ---------------------------------------------------------------------------------
def test_temperature_output_slope_sign_and_refresh() -> None:
    """Section 3.7: int8, -1 LSB/degC, uncalibrated offset, 1 Hz refresh."""
    rig = make_rig(ideal=True, turn_on_ms=0.0)
    chip = rig.chip
    rig.write(0x20, 0x0F)
    assert rig.read1(0x26) == 15  # ideal reference 40 degC at 25 degC
    chip.temperature_c = 30.0
    assert rig.read1(0x26) == 15  # refreshed once per second only
    rig.clock.advance(1000 * MS)
    assert rig.read1(0x26) == 10
    chip.temperature_c = 60.0
    rig.clock.advance(1000 * MS)
    assert rig.read1(0x26) == 0xEC  # -20 as int8
    rig.write(0x20, 0x07)
    chip.temperature_c = 20.0
    rig.clock.advance(3000 * MS)
    assert rig.read1(0x26) == 0xEC  # power-down: the sensor holds


def test_temperature_offset_is_drawn_per_chip() -> None:
    offsets = set()
    for seed in range(6):
        rig = make_rig(seed, turn_on_ms=0.0)
        rig.write(0x20, 0x0F)
        reference = rig.chip.errors.temperature_reference_c
        assert 35.0 <= reference <= 45.0
        assert rig.read1(0x26) == round(reference - 25.0)
        offsets.add(rig.read1(0x26))
    assert len(offsets) > 1


@pytest.mark.parametrize("dr", range(4))
def test_long_unobserved_gap_is_exact(dr: int) -> None:
    """Skipping unobserved samples changes nothing a register can show (ideal chip).

    One chip lets 105 s pass at once (most samples skipped); its twin syncs every 40 samples,
    below the skip threshold, so it computes every one.
    """
    rigs = []
    for _ in range(2):
        rig = make_rig(ideal=True, turn_on_ms=0.0)
        rig.chip.connect_input(sine_input(100.0, 0.05))
        rig.write(0x24, 0x02)
        rig.write(0x20, dr << 6 | 0x3F)
        rigs.append(rig)
    gap = 105_000 * MS  # a quarter past the fifth cycle: the sine at its peak
    rigs[0].clock.advance(gap)
    step = rigs[1].period_ns * 40
    while rigs[1].clock.now_ns + step < gap:
        rigs[1].clock.advance(step)
        rigs[1].chip.sync()
    rigs[1].clock.advance_to(rigs[0].clock.now_ns)
    assert rigs[0].chip.read_register(0x27) == rigs[1].chip.read_register(0x27) == 0xFF
    a, b = np.array(rigs[0].raw()), np.array(rigs[1].raw())
    assert np.abs(a - b).max() <= 1
    assert np.abs(a).max() > 1000  # the sine is somewhere away from zero
