"""The generic channel check on the ADXL345, read through its real driver (adxl345.md 3)."""

from __future__ import annotations

import pytest

from drivers.adxl345 import ADXL345Driver

from .channel_check import check_channels
from .test_adxl345_support import G, make_bench


@pytest.mark.parametrize("range_g", [2, 4, 8, 16])
@pytest.mark.parametrize("full_resolution", [False, True])
@pytest.mark.parametrize("rate_hz, justify_left", [(100.0, False), (3200.0, False),
                                                   (400.0, True)])
def test_every_channel_reads_back_within_one_lsb(range_g, full_resolution, rate_hz,
                                                 justify_left):
    bench = make_bench(ideal=True)
    driver = ADXL345Driver(bench.bus)
    driver.probe()
    driver.configure(range_g=range_g, full_resolution=full_resolution, rate_hz=rate_hz,
                     justify_left=justify_left)
    settle_us = 1100 + 2e6 / rate_hz  # turn-on time tau + 1.1 ms, and a sample after (4.2)
    checked = check_channels(bench.chip, driver.read_si, lambda: bench.advance_us(settle_us))
    assert checked == 27
    specs = bench.chip.channels()
    assert [s.name for s in specs] == ["accel_x", "accel_y", "accel_z"]
    assert specs[0].maximum == pytest.approx(range_g * G, rel=0.01)  # the configured range
    lsb = (1 if full_resolution else range_g / 2) / 256 * G
    assert specs[0].resolution == pytest.approx(lsb * (2 if rate_hz == 3200.0 and (
        full_resolution or range_g == 2) else 1))
