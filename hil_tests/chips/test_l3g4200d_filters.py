"""L3G4200D digital filters: HPF modes and cut-offs, REFERENCE, output selection, noise.

Sections 4, 5.7-5.10 of l3g4200d.md; the noise density of section 5.4.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from emulator.chips.l3g4200d_regs import HPF_CUTOFF_HZ, LPF1_CUTOFF_HZ, ODR_HZ

from .test_l3g4200d_rig import fit_amplitude, make_rig

HPM_NORMAL_RESET, HPM_REFERENCE, HPM_NORMAL, HPM_AUTORESET = 0b00, 0b01, 0b10, 0b11


def sine_input(amplitude_dps: float, freq_hz: float):
    a = math.radians(amplitude_dps)
    w = 2 * math.pi * freq_hz * 1e-9
    return lambda t: (0.0, 0.0, a * math.sin(w * t))


def steady_rig(rate_dps: float, ctrl2: int, ctrl5: int, ctrl1: int = 0x0F, **options):
    rig = make_rig(ideal=True, turn_on_ms=0.0, **options)
    rig.chip.set_constant_input((0.0, 0.0, math.radians(rate_dps)))
    rig.write(0x21, ctrl2)
    rig.write(0x24, ctrl5)
    rig.write(0x20, ctrl1)
    return rig


def z_lsb(rig) -> int:
    return rig.raw()[2]


@pytest.mark.parametrize(("hpcf", "dr"), list(itertools.product(range(10), range(4))))
def test_hpf_cut_off_table(hpcf: int, dr: int) -> None:
    """Section 5.8: the HPF's -3 dB point per HPCF and ODR (output LPF1 + HPF, Out_Sel = 01)."""
    odr, fc = ODR_HZ[dr], HPF_CUTOFF_HZ[hpcf][dr]
    per_cycle = odr / fc
    amplitudes = []
    for out_sel, skip in ((0b00, 50), (0b01, round(5 * per_cycle / (2 * math.pi)) + 50)):
        rig = make_rig(ideal=True, turn_on_ms=0.0)
        rig.chip.connect_input(sine_input(200.0, fc))
        rig.write(0x21, HPM_NORMAL << 4 | hpcf)
        rig.write(0x24, out_sel)
        rig.write(0x20, dr << 6 | 0x0F)
        rows = rig.collect(skip + round(3 * per_cycle))[skip:, 2]
        amplitudes.append(fit_amplitude(rows, fc, odr))
    assert amplitudes[1] / amplitudes[0] == pytest.approx(1 / math.sqrt(2), abs=0.005)


def test_undefined_hpf_cut_off_is_reported_and_uses_the_lowest() -> None:
    """Section 5.8 [I]: HPCF 1010-1111 are undefined."""
    rig = make_rig()
    rig.write(0x21, 0x2C)
    assert any("HPCF=0b1100 is undefined" in m for m in rig.misuse.messages())
    assert rig.chip.describe()["config"]["hpf_cutoff_hz"] == HPF_CUTOFF_HZ[9][0]


@pytest.mark.parametrize(("hpm", "resets"), [(HPM_NORMAL_RESET, True), (HPM_NORMAL, False)])
def test_reading_reference_resets_the_hpf_only_in_mode_00(hpm: int, resets: bool) -> None:
    """Sections 5.7, 5.9: HPM = 00 zeroes the HPF's DC state on a REFERENCE read."""
    rig = steady_rig(50.0, hpm << 4 | 9, 0b01)  # HPF at 0.01 Hz: the DC decays very slowly
    rig.wait_samples(50)
    before = z_lsb(rig)
    assert before > 0.95 * 50 / 8.75e-3
    rig.read1(0x25)
    rig.wait_samples(1)
    after = z_lsb(rig)
    if resets:
        assert abs(after) <= 1
    else:
        assert after == pytest.approx(before, rel=0.01)


def test_register_dump_resets_the_hpf() -> None:
    """Section 5.9: a dump of every register reads REFERENCE too."""
    rig = steady_rig(50.0, 9, 0b01)
    rig.wait_samples(50)
    rig.read(0x80 | 0x20, 0x19)
    rig.wait_samples(1)
    assert abs(z_lsb(rig)) <= 1


@pytest.mark.parametrize(("reference", "weight", "expected_lsb"), [
    (0x10, 256, 5714 - 16 * 256), (0xF0, 256, 5714 + 16 * 256), (0x10, 1, 5714 - 16),
    (0x00, 256, 5714)])
def test_reference_mode_subtracts_reference(reference: int, weight: int,
                                            expected_lsb: int) -> None:
    """Section 5.7 HPM = 01 [I]: output = input - REFERENCE (int8 x the weight option, LSB)."""
    rig = steady_rig(50.0, HPM_REFERENCE << 4, 0b01, reference_weight_lsb=weight)
    rig.write(0x25, reference)
    rig.wait_samples(40)
    assert z_lsb(rig) == expected_lsb


@pytest.mark.parametrize(("hpm", "reset"), [(HPM_AUTORESET, True), (HPM_NORMAL, False)])
def test_autoreset_on_an_int1_event(hpm: int, reset: bool) -> None:
    """Section 5.7 HPM = 11 [R]: an INT1 event resets the HPF."""
    rig = make_rig(ideal=True, turn_on_ms=0.0)
    rig.write(0x21, hpm << 4 | 9)
    rig.write(0x24, 0b01)  # output LPF1 + HPF; the INT1 generator sees LPF1 (INT1_Sel = 00)
    rig.write(0x36, 0x10, 0x00)  # Z threshold 4096 LSB (about 36 dps)
    rig.write(0x30, 0x20)  # ZHIE
    rig.write(0x20, 0x0F)
    rig.wait_samples(20)
    assert abs(z_lsb(rig)) <= 1
    rig.chip.set_constant_input((0.0, 0.0, math.radians(50.0)))
    rig.wait_samples(20)
    assert rig.read1(0x31) & 0x60 == 0x60  # IA, ZH
    value = z_lsb(rig)
    if reset:
        assert abs(value) < 0.5 * 5714  # reset early in the step: most of it removed
    else:
        assert value == pytest.approx(5714, rel=0.03)  # the 0.01 Hz HPF has barely moved


@pytest.mark.parametrize(("hpen", "out_sel", "passes_dc"), [
    (0, 0b00, True), (1, 0b00, True),    # HPen with Out_Sel = 00: NOT filtered (section 5.10)
    (0, 0b01, False), (1, 0b01, False),  # Out_Sel = 01: HPF without HPen
    (0, 0b10, True), (0, 0b11, True),    # LPF1 + LPF2
    (1, 0b10, False), (1, 0b11, False),  # LPF1 + HPF + LPF2
])
def test_output_selection(hpen: int, out_sel: int, passes_dc: bool) -> None:
    """Section 5.10 (AN3393 Tables 8/9): which filters reach OUT and the FIFO."""
    rig = steady_rig(50.0, HPM_NORMAL << 4 | 0, hpen << 4 | out_sel)  # HPF 8 Hz
    rig.wait_samples(300)
    value = z_lsb(rig)
    if passes_dc:
        assert value == 5714
    else:
        assert abs(value) <= 1


def test_lpf2_only_in_the_path_when_selected() -> None:
    """Section 4: with Out_Sel = 00 the BW bits have no effect on the output."""
    results = []
    for ctrl1 in (0x0F, 0x3F):
        rig = make_rig(ideal=True, turn_on_ms=0.0)
        rig.chip.connect_input(sine_input(200.0, 20.0))
        rig.write(0x20, ctrl1)
        results.append(rig.collect(300))
    assert np.array_equal(results[0], results[1])


def test_hpf_joining_the_path_starts_settled() -> None:
    """Section 5.10 [I]: a filter switched into the path starts from its steady state."""
    rig = steady_rig(50.0, HPM_NORMAL << 4 | 9, 0b00)
    rig.wait_samples(50)
    assert z_lsb(rig) == 5714
    rig.write(0x24, 0b01)
    rig.wait_samples(1)
    assert abs(z_lsb(rig)) <= 1


# -- noise ----------------------------------------------------------------------------------------
def _welch_density(x: np.ndarray, rate: float, seg: int = 1024) -> tuple[np.ndarray, np.ndarray]:
    window = np.hanning(seg)
    scale = 1.0 / (rate * (window ** 2).sum())
    segments = [x[i:i + seg] for i in range(0, len(x) - seg + 1, seg // 2)]
    psd = np.mean([np.abs(np.fft.rfft((s - s.mean()) * window)) ** 2 for s in segments], axis=0)
    psd *= 2 * scale
    return np.fft.rfftfreq(seg, 1 / rate), psd


@pytest.mark.parametrize("dr", range(4))
def test_rate_noise_density(dr: int) -> None:
    """Section 5.4: 0.03 dps/sqrt(Hz), at rest, in the band well below every cut-off."""
    odr = ODR_HZ[dr]
    rig = make_rig(seed=10 + dr, turn_on_ms=0.0)
    rig.write(0x20, dr << 6 | 0x0F)
    rows = rig.collect(16384)[:, 0] * 8.75e-3
    freq, psd = _welch_density(rows, odr)
    band = (freq >= 1.0) & (freq <= LPF1_CUTOFF_HZ[dr] / 8)
    assert math.sqrt(psd[band].mean()) == pytest.approx(0.03, rel=0.1)


def test_narrower_bandwidth_gives_less_noise() -> None:
    """The noise follows the selected LPF2 cut-off (section 5.4 noise model)."""
    rms = []
    for bw in range(4):
        rig = make_rig(seed=3, turn_on_ms=0.0)
        rig.write(0x24, 0b10)
        rig.write(0x20, 0b11 << 6 | bw << 4 | 0x0F)  # 800 Hz: 30, 35, 50, 110 Hz
        rows = rig.collect(8000)[500:, 0] * 8.75e-3
        rms.append(rows.std())
    assert rms == sorted(rms)
    # two poles in cascade (LPF1 93 Hz, LPF2 fc) have a noise bandwidth of about
    # pi/2 x 93 fc / (93 + fc): the 110 Hz and 30 Hz settings differ by sqrt(50.4 / 22.7)
    def enbw(fc: float) -> float:
        return 93.0 * fc / (93.0 + fc)
    assert rms[3] / rms[0] == pytest.approx(math.sqrt(enbw(110.0) / enbw(30.0)), abs=0.1)


def test_ideal_chip_has_no_noise() -> None:
    rig = make_rig(ideal=True, turn_on_ms=0.0)
    rig.chip.set_constant_input((0.1, -0.2, 0.3))
    rig.power_on()
    assert np.ptp(rig.collect(500), axis=0).max() == 0
