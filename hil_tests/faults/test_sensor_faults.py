"""Sensor faults on the paper rig's chips, read through their own drivers."""

import itertools
import statistics

import pytest

from drivers.adxl345 import ADXL345Driver
from drivers.adxl345 import WrongChipError as AccelWrongChip
from drivers.hmc5883l import ChipNotFoundError, HMC5883LDriver
from drivers.l3g4200d import L3G4200DDriver
from emulator.errors import ConfigError
from emulator.faults import (
    BiasStep,
    BrownOut,
    Dropout,
    FaultTiming,
    NoiseBurst,
    NotAnswering,
    Saturation,
    StuckOutput,
)
from emulator.rigs import paper_rig

MS = 1_000_000


def _accel(rig, **configure):
    driver = ADXL345Driver(rig.uav.i2c(1), delay=rig.uav)
    driver.probe()
    driver.configure(**configure)
    return driver


def _gyro(rig):
    driver = L3G4200DDriver(rig.uav.i2c(1), delay=rig.uav, clock=rig.uav)
    driver.configure(odr_hz=100, full_scale_dps=250)
    return driver


def _mag(rig):
    driver = HMC5883LDriver(rig.uav.i2c(1), delay=rig.uav, clock=rig.uav)
    driver.probe()
    driver.configure(rate_hz=75.0, mode="continuous")
    return driver


def _at(rig, offset_ms):
    return FaultTiming(at_s=(rig.clock.now_ns + offset_ms * MS) / 1e9)


def test_bias_step_is_decided_by_each_sample_time_even_when_read_late():
    rig = paper_rig(1, ideal=True)
    accel = _accel(rig, rate_hz=100.0, fifo_mode="stream")
    accel.drain_fifo()
    fault = BiasStep((2.0, 0.0, 0.0), _at(rig, 150)).install(rig.chips["adxl345"])
    rig.clock.advance(250 * MS)  # the FIFO fills across the step; nobody reads meanwhile
    xs = [raw[0] for raw in accel.drain_fifo()]
    lsb = 9.80665 / accel.output.lsb_per_g
    steps = [b - a for a, b in itertools.pairwise(xs) if b != a]
    assert len(steps) == 1 and abs(steps[0] * lsb - 2.0) < 2 * lsb
    before = xs.index(xs[-1])
    assert 13 <= before <= 17  # about 150 ms of 10 ms samples without the bias
    assert fault.injected == 1 and fault.samples >= len(xs) - before


def test_saturation_pins_the_gyro_output_at_its_rail():
    rig = paper_rig(2, ideal=True)
    gyro = _gyro(rig)
    fault = Saturation(axes="z", sign=-1, timing=_at(rig, 10)).install(rig.chips["l3g4200d"])
    rig.clock.advance(60 * MS)
    x, y, z = gyro.read_raw()
    assert z == -32768 and abs(x) < 50 and abs(y) < 50
    assert fault.injected == 1


def test_saturation_needs_a_known_quantity_or_a_level():
    rig = paper_rig(2, ideal=True)
    with pytest.raises(ConfigError):
        Saturation(axes="xq")
    Saturation(level=3.0).install(rig.chips["hmc5883l"])


def test_noise_burst_widens_the_spread_in_its_window_only():
    rig = paper_rig(3, ideal=True)
    mag = _mag(rig)
    start_ns = rig.clock.now_ns + 500 * MS
    NoiseBurst(0.05, FaultTiming(at_s=start_ns / 1e9, for_s=0.5)).install(rig.chips["hmc5883l"])

    def spread():
        return statistics.pstdev(mag.read_fresh().raw[0] for _ in range(30))

    quiet = spread()
    rig.clock.advance_to(start_ns)
    noisy = spread()
    rig.clock.advance_to(start_ns + 550 * MS)
    after = spread()
    assert quiet < 1.0 and after < 1.0
    assert 0.035 * 1090 < noisy < 0.07 * 1090  # 0.05 gauss at 1090 LSB/gauss


@pytest.mark.parametrize("chip", ["adxl345", "l3g4200d", "hmc5883l"])
def test_dropout_means_no_new_data_until_the_window_ends(chip):
    rig = paper_rig(4, ideal=True)
    driver = {"adxl345": lambda: _accel(rig), "l3g4200d": lambda: _gyro(rig),
              "hmc5883l": lambda: _mag(rig)}[chip]()
    rig.clock.advance(50 * MS)
    fault = Dropout(FaultTiming(at_s=(rig.clock.now_ns + 20 * MS) / 1e9, for_s=0.2)
                    ).install(rig.chips[chip])
    driver.read_raw()  # clears data ready
    rig.clock.advance(30 * MS)
    driver.read_raw()  # the last sample before the window
    for _ in range(10):
        rig.clock.advance(15 * MS)
        assert not driver.data_ready()
    rig.clock.advance(100 * MS)
    assert driver.data_ready()
    assert fault.injected == 1


def test_dropout_removed_lets_the_chip_measure_again():
    rig = paper_rig(4, ideal=True)
    accel = _accel(rig)
    fault = Dropout().install(rig.chips["adxl345"])
    rig.clock.advance(30 * MS)
    accel.read_raw()
    rig.clock.advance(30 * MS)
    assert not accel.data_ready()
    fault.remove()
    rig.clock.advance(30 * MS)
    assert accel.data_ready()


def test_a_chip_that_stops_answering_nacks_in_its_window():
    rig = paper_rig(5, ideal=True)
    mag = _mag(rig)
    fault = NotAnswering(_at(rig, 10)).install(rig.chips["hmc5883l"])
    mag.probe()
    rig.clock.advance(20 * MS)
    with pytest.raises(ChipNotFoundError):
        mag.probe()
    fault.remove()
    assert mag.probe() == b"H43"
    assert fault.injected == 1


def test_brown_out_resets_the_configuration_and_the_id_reads_wrong_until_power_cycle():
    rig = paper_rig(6, ideal=True)
    accel = _accel(rig)
    chip = rig.chips["adxl345"]
    fault = BrownOut(id_value=0x00, timing=_at(rig, 5)).install(chip)
    rig.clock.advance(10 * MS)
    assert fault.injected == 1 and fault.wrong_id
    with pytest.raises(AccelWrongChip):
        accel.probe()
    assert accel.read_register(0x2D) == 0x00  # POWER_CTL: standby, as after power-on
    assert accel.read_register(0x31) == 0x00  # DATA_FORMAT back to its reset value
    assert not chip.measuring
    rig.clock.advance(100 * MS)
    with pytest.raises(AccelWrongChip):
        accel.probe()
    fault.power_cycle()
    assert accel.probe() == 0xE5


def test_brown_out_until_window_restores_the_id_when_it_ends():
    rig = paper_rig(6, ideal=True)
    gyro = _gyro(rig)
    chip = rig.chips["l3g4200d"]
    BrownOut(id_value=0xFF, until="window",
             timing=FaultTiming(at_s=(rig.clock.now_ns + 5 * MS) / 1e9, for_s=0.05)
             ).install(chip)
    rig.clock.advance(10 * MS)
    assert gyro.read_register(0x0F) == 0xFF and chip.mode == "power-down"
    rig.clock.advance(60 * MS)
    assert gyro.read_register(0x0F) == 0xD3


def test_stuck_output_freezes_the_data_while_status_still_says_new():
    rig = paper_rig(7)
    accel = _accel(rig)
    StuckOutput(0x53, timing=FaultTiming(at_s=(rig.clock.now_ns + 20 * MS) / 1e9, for_s=0.2)
                ).install(rig.uav.i2c(1))
    rig.clock.advance(25 * MS)
    frozen = {accel.read_fresh_raw() for _ in range(10)}
    assert len(frozen) == 1
    rig.clock.advance(200 * MS)
    assert len({accel.read_fresh_raw() for _ in range(10)}) > 1


def test_input_faults_chain_and_unchain():
    rig = paper_rig(8, ideal=True)
    chip = rig.chips["adxl345"]
    original = chip.input_source
    first = BiasStep(1.0).install(chip)
    second = BiasStep(2.0).install(chip)
    assert chip.input_source(0)[0] == pytest.approx(original(0)[0] + 3.0)
    first.remove()
    assert chip.input_source(0)[0] == pytest.approx(original(0)[0] + 2.0)
    second.remove()
    assert chip.input_source is original
