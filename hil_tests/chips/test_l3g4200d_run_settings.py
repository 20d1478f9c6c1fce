"""L3G4200D: the filter chain's settings that ``_run`` reads in one tuple are, after any sequence
of register writes, the settings the control registers give (the tuple is rebuilt wherever they
change), and a run through the chain leaves every filter state as the registers' filters do.
"""

from __future__ import annotations

import math

from hypothesis import given, settings
from hypothesis import strategies as st

from .test_l3g4200d_rig import make_rig

# CTRL_REG1..5, REFERENCE, INT1_CFG: what the filter chain's settings come from
WRITES = st.lists(st.tuples(st.sampled_from((0x20, 0x21, 0x22, 0x23, 0x24, 0x25, 0x30)),
                            st.integers(0, 255)), min_size=1, max_size=10)


def _settings_from_attributes(chip) -> tuple:
    return (chip._a1, chip._ah, chip._a2, chip._use_h, chip._use_2, chip._hpen,
            chip._hpf_ref_mode, chip._reference_dps, chip._out_sel, chip._int_sel,
            chip._noise_sigma)


@settings(deadline=None, max_examples=60)
@given(WRITES)
def test_run_settings_follow_every_register_write(writes) -> None:
    rig = make_rig()
    chip = rig.chip
    assert chip._run_settings == _settings_from_attributes(chip)
    for addr, value in writes:
        rig.write(addr, value)
        assert chip._run_settings == _settings_from_attributes(chip)


# at most 30 samples: fewer than a catch-up skips (l3g4200d.py _skip_unobservable)
@settings(deadline=None, max_examples=40)
@given(st.sampled_from((0x00, 0x10, 0x20, 0x30)), st.integers(0, 9),
       st.sampled_from((0x00, 0x01, 0x02, 0x10, 0x11, 0x12)), st.integers(1, 30))
def test_filter_states_after_a_run_are_the_chains(hpm, hpcf, ctrl_reg5, samples) -> None:
    """States a path leaves alone keep their values; the others move as each sample says."""
    rig = make_rig(ideal=True, turn_on_ms=0.0)
    chip = rig.chip
    w = 2 * math.pi * 3.0 * 1e-9
    chip.connect_input(lambda t: (0.1 * math.sin(w * t), -0.2, 0.3 * math.cos(w * t)))
    rig.write(0x21, hpm | hpcf)
    rig.write(0x24, ctrl_reg5)
    rig.write(0x20, 0xCF)
    rig.clock.advance(5 * chip._period_ns)
    chip.sync()
    before = (list(chip._lpf1), list(chip._hps), list(chip._lpf2))
    a1, ah, a2, use_h, use_2, hpen, ref_mode, ref, _, _, _ = chip._run_settings
    expected = [list(s) for s in before]
    l1, h, m2 = expected
    for k in range(chip._k + 1, chip._k + samples + 1):
        w_t = chip._source(chip._origin_ns + k * chip._period_ns)
        for i in range(3):
            l1[i] += a1 * (w_t[i] * chip._gain[i] + chip._bias[i] - l1[i])
            p = l1[i] - ref
            if use_h and not ref_mode:
                h[i] += ah * (l1[i] - h[i])
                p = l1[i] - h[i]
            if use_2:
                m2[i] += a2 * ((p if hpen else l1[i]) - m2[i])
    rig.clock.advance(samples * chip._period_ns)
    chip.sync()
    assert [chip._lpf1, chip._hps, chip._lpf2] == expected
