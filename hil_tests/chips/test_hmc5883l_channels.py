"""The generic channel check on the HMC5883L, read through its driver, at every gain."""

from __future__ import annotations

import pytest

from emulator.chips.hmc5883l_map import GAINS_LSB_PER_GAUSS

from .channel_check import check_channels
from .test_hmc5883l_rig import Bench


@pytest.mark.parametrize("gain", GAINS_LSB_PER_GAUSS)
def test_every_channel_reads_back_within_one_lsb(gain):
    bench = Bench(ideal=True, world_input=False)
    driver = bench.driver()
    driver.probe()
    driver.configure(gain=gain, mode="idle")
    driver.measure_single()  # the old gain's measurement (§2.2)
    specs = bench.chip.channels()
    assert [s.name for s in specs] == ["magnetic_field_x", "magnetic_field_y",
                                       "magnetic_field_z"]
    assert all(s.unit == "gauss" and s.resolution == 1 / gain for s in specs)
    assert specs[0].minimum == -2048 / gain and specs[0].maximum == 2047 / gain

    def settle() -> None:
        driver.set_mode("single")
        bench.wait_ms(7)

    assert check_channels(bench.chip, driver.read_si, settle) == 27
