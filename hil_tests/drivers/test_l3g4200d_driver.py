"""The L3G4200D driver against the emulated part, and Raspberry Pi style user-space scripts."""

from __future__ import annotations

import errno
import math
import struct

import numpy as np
import pytest
import smbus2

from drivers.l3g4200d import (
    ChipNotFoundError,
    DataTimeoutError,
    GyroBias,
    L3G4200DDriver,
    L3GD20Driver,
    WrongChipError,
)
from drivers.linux import LinuxI2C, LinuxSPI
from emulator.board import Board
from emulator.chips.l3g4200d import L3G4200D
from emulator.chips.l3g4200d_error_model import L3G4200DErrors
from emulator.clock import VirtualClock
from emulator.errors import MisuseLog
from emulator.i2c import I2CTiming
from emulator.world import World

ADDRESS = 0x69
SCALES = {250: 8.75e-3, 500: 17.5e-3, 2000: 70e-3}


class GyroBoard:
    """A board with the gyro on IIC bus 1 at 0x69, on SPI bus 0 CS 0, and its DRDY line."""

    def __init__(self, seed: int = 1, **options) -> None:
        options.setdefault("power_on_ns", -1_000_000_000)
        options.setdefault("turn_on_ms", 0.0)
        self.clock = VirtualClock()
        self.misuse = MisuseLog()
        self.board = Board("uav", self.clock, self.misuse)
        self.bus = self.board.add_i2c(1, I2CTiming.hardware(400_000))
        self.spi = self.board.add_spi(0, hz=8_000_000, mode=3)
        self.drdy = self.board.add_pin("L3G_DRDY")
        rng = np.random.default_rng(np.random.SeedSequence(seed))
        self.chip = L3G4200D(self.clock, rng=rng, misuse=self.misuse, **options)
        self.bus.attach(ADDRESS, self.chip.i2c_port())
        self.spi.attach(0, self.chip.spi_port(), mode=3)
        self.chip.connect_pin("DRDY", self.drdy)
        self.world = World(self.clock)
        self.chip.connect_input(self.world.source("angular_rate"))

    def driver(self, cls=L3G4200DDriver, **kw) -> L3G4200DDriver:
        return cls(self.bus, ADDRESS, delay=self.board, clock=self.board, **kw)


def mean_dps(driver: L3G4200DDriver, n: int, discard: int = 10) -> np.ndarray:
    """Average of ``n`` fresh samples, after ``discard`` to let the filters settle."""
    rows = []
    for i in range(discard + n):
        driver.wait_data_ready()
        reading = driver.read_dps()
        if i >= discard:
            rows.append(reading)
    return np.array(rows).mean(axis=0)


class FakeMaster:
    """An IIC master with a look-alike answering WHO_AM_I."""

    def __init__(self, ident: int) -> None:
        self.ident = ident

    def write(self, address: int, data: bytes) -> None:
        pass

    def read(self, address: int, length: int) -> bytes:
        return bytes(length)

    def write_read(self, address: int, data: bytes, length: int) -> bytes:
        return bytes([self.ident] * length)


# -- identity -------------------------------------------------------------------------------------
def test_probe_reads_d3() -> None:
    assert GyroBoard().driver().probe() == 0xD3


def test_wrong_id_is_a_clear_error() -> None:
    with pytest.raises(WrongChipError) as info:
        L3G4200DDriver(FakeMaster(0xD4), ADDRESS).probe()
    message = str(info.value)
    assert "0xD4" in message and "L3GD20" in message and "expected 0xD3" in message
    assert "0x69" in message


def test_l3gd20_driver_refuses_this_chip() -> None:
    """Section 10: the L3GD20 reads 0xD4; its driver must not accept an L3G4200D."""
    bench = GyroBoard()
    with pytest.raises(WrongChipError) as info:
        bench.driver(L3GD20Driver).configure()
    assert info.value.found == 0xD3 and info.value.expected == 0xD4
    assert bench.chip.read_register(0x20) == 0x07  # nothing was written


def test_absent_chip_is_not_found() -> None:
    bench = GyroBoard()
    with pytest.raises(ChipNotFoundError) as info:
        L3G4200DDriver(bench.bus, 0x68).probe()
    assert info.value.errno == errno.EREMOTEIO
    assert "0x68" in str(info.value)


def test_driver_needs_exactly_one_bus() -> None:
    with pytest.raises(ValueError, match="exactly one bus"):
        L3G4200DDriver()


# -- configuration --------------------------------------------------------------------------------
@pytest.mark.parametrize(("kw", "regs"), [
    ({}, {0x20: 0x0F, 0x21: 0x00, 0x22: 0x00, 0x23: 0x80, 0x24: 0x00, 0x2E: 0x00}),
    ({"odr_hz": 800, "full_scale_dps": 2000, "bandwidth_hz": 110.0},
     {0x20: 0xFF, 0x23: 0xA0, 0x24: 0x02}),
    ({"odr_hz": 200, "bandwidth_hz": 50.0, "bdu": False, "big_endian": True},
     {0x20: 0x6F, 0x23: 0x40, 0x24: 0x02}),
    ({"odr_hz": 400, "high_pass_code": 3}, {0x20: 0x8F, 0x21: 0x23, 0x24: 0x11}),
    ({"fifo": "stream", "watermark": 7, "drdy_on_int2": True},
     {0x22: 0x08, 0x24: 0x40, 0x2E: 0x47}),
])
def test_configure_programs_the_registers(kw: dict, regs: dict[int, int]) -> None:
    bench = GyroBoard()
    bench.driver().configure(**kw)
    for reg, value in regs.items():
        assert bench.chip.read_register(reg) == value, hex(reg)
    assert bench.misuse.records == []


@pytest.mark.parametrize(("odr", "bandwidth", "samples"), [
    (100, None, 8), (800, None, 64), (100, 12.5, 23), (800, 110.0, 77)])
def test_settle_samples(odr: int, bandwidth: float | None, samples: int) -> None:
    assert L3G4200DDriver.settle_samples(odr, bandwidth) == samples


def test_configure_order() -> None:
    """AN3393 section 3 (reference section 8): CTRL_REG1, the power-on write, after the other
    control registers; the FIFO through bypass once the turn-on samples are dropped."""
    bench = GyroBoard()
    bench.bus.enable_log()
    bench.driver().configure(fifo="fifo", discard=3)
    writes = [t.messages[0].data[0] for t in bench.bus.log if len(t.messages) == 1]
    assert writes == [0x21, 0x22, 0x23, 0x24, 0x2E, 0x20, 0x2E, 0x24, 0x2E]
    reads = [t.messages[0].data[0] for t in bench.bus.log if len(t.messages) == 2]
    assert reads.count(0xA8) == 3


@pytest.mark.parametrize(("kw", "name"), [
    ({"odr_hz": 95}, "odr_hz"), ({"full_scale_dps": 1000}, "full_scale_dps"),
    ({"bandwidth_hz": 110.0}, "bandwidth_hz"), ({"fifo": "ring"}, "fifo"),
    ({"watermark": 32}, "watermark"), ({"high_pass_code": 10}, "high_pass_code")])
def test_bad_configuration_names_the_argument(kw: dict, name: str) -> None:
    with pytest.raises(ValueError, match=f"{name}=.* is not allowed"):
        GyroBoard().driver().configure(**kw)


# -- data -----------------------------------------------------------------------------------------
def test_one_sample_is_one_auto_increment_burst() -> None:
    bench = GyroBoard()
    driver = bench.driver()
    driver.configure()
    bench.bus.enable_log()
    driver.read_raw()
    (transaction,) = bench.bus.log
    assert transaction.messages[0].data == b"\xa8"
    assert len(transaction.messages[1].data) == 6


@pytest.mark.parametrize("fs", [250, 500, 2000])
def test_90_dps_about_z_through_the_driver(fs: int) -> None:
    """The bar: 90 deg/s about body Z reads 90 deg/s within the datasheet's tolerances."""
    bench = GyroBoard(seed=fs)
    driver = bench.driver()
    driver.configure(odr_hz=200, full_scale_dps=fs, bandwidth_hz=50.0)
    bias = driver.calibrate_bias(200)
    bench.world.spin(z=90.0)
    x, y, z = mean_dps(driver, 100)
    raw_z = z + bias.raw[2] * SCALES[fs]
    zero_rate = {250: 10.0, 500: 15.0, 2000: 75.0}[fs]
    margin = 0.1 + 2 * SCALES[fs]
    assert abs(raw_z - 90.0) <= zero_rate + 0.02 * 90 + margin  # uncorrected
    assert abs(z - 90.0) <= 0.02 * 90 + margin  # eq. 4 corrected: sensitivity band only
    assert abs(x) <= margin and abs(y) <= margin
    si = driver.read_si()
    assert si[2] == pytest.approx(math.radians(z), abs=math.radians(1.0))


def test_calibration_is_the_mean_at_rest() -> None:
    """Paper eq. 4 (NOTES section 2): the bias is the average of N readings at rest."""
    bench = GyroBoard(seed=4)
    driver = bench.driver()
    driver.configure(full_scale_dps=500)
    bias = driver.calibrate_bias(64)
    assert isinstance(bias, GyroBias) and bias.samples == 64 and bias.full_scale_dps == 500
    expected = np.array(bench.chip.errors.zero_rate_dps(500, 25.0)) / 17.5e-3
    assert np.allclose(bias.raw, expected, atol=5.0)  # 64 samples of ~10 LSB rms noise
    assert bias.rad_s == pytest.approx(tuple(math.radians(b * 17.5e-3) for b in bias.raw))
    assert np.abs(mean_dps(driver, 50, discard=0)).max() < 0.1
    with pytest.raises(ValueError):
        driver.calibrate_bias(0)


def test_big_endian_data_is_decoded() -> None:
    bench = GyroBoard(ideal=True)
    bench.world.spin(x=-100.0, y=50.0, z=200.0)
    driver = bench.driver()
    driver.configure(big_endian=True)
    driver.wait_data_ready()
    assert driver.read_dps() == pytest.approx((-100.0, 50.0, 200.0), abs=8.75e-3)


def test_spi_driver_reads_the_same_chip() -> None:
    """Section 2.2: over SPI the driver sets R/W and MS, not IIC's bit 7 alone."""
    bench = GyroBoard(ideal=True)
    bench.world.spin(x=10.0, y=-20.0, z=30.0)
    bench.spi.enable_log()
    driver = L3G4200DDriver(spi=bench.spi.device(0), delay=bench.board, clock=bench.board)
    driver.configure()
    driver.wait_data_ready()
    assert driver.read_dps() == pytest.approx((10.0, -20.0, 30.0), abs=8.75e-3)
    assert bench.spi.log[-1][3][0] == 0xE8


def test_data_ready_from_the_drdy_line() -> None:
    bench = GyroBoard()
    driver = bench.driver(drdy=bench.board.pin("L3G_DRDY"))
    driver.configure(drdy_on_int2=True)
    assert not driver.data_ready()
    driver.wait_data_ready()
    assert bench.drdy.value == 1
    driver.read_raw()
    assert not driver.data_ready()


def test_waiting_on_a_powered_down_chip_times_out() -> None:
    bench = GyroBoard()
    driver = bench.driver()
    driver.configure()
    driver.power_down()
    driver.read_raw()
    t0 = bench.clock.now_ns
    with pytest.raises(DataTimeoutError, match=r"no new sample within 50\.0 ms"):
        driver.wait_data_ready(timeout_ms=50.0)
    assert 50 <= (bench.clock.now_ns - t0) / 1e6 < 51


def test_temperature_is_signed() -> None:
    bench = GyroBoard(ideal=True)
    driver = bench.driver()
    driver.configure()
    bench.chip.temperature_c = 60.0
    bench.clock.advance(1_000_000_000)
    assert driver.read_temperature_raw() == -20


# -- FIFO -----------------------------------------------------------------------------------------
@pytest.mark.parametrize("burst", [False, True])
def test_drain_a_full_fifo(burst: bool) -> None:
    bench = GyroBoard(ideal=True)
    bench.world.spin(z=30.0)
    driver = bench.driver()
    driver.configure(odr_hz=800, fifo="fifo")
    bench.clock.advance(100_000_000)
    level = driver.fifo_level()
    assert (level.count, level.overrun, level.empty) == (32, True, False)
    entries = driver.drain_fifo(burst=burst)
    assert len(entries) == 32
    assert all(e == pytest.approx((0, 0, 30.0 / 8.75e-3), abs=1) for e in entries)
    assert driver.fifo_level().empty


def test_without_discard_the_turn_on_is_visible() -> None:
    """Section 9 item 16: LPF1 starts at rest, so the first samples are low."""
    bench = GyroBoard(ideal=True)
    bench.world.spin(z=30.0)
    driver = bench.driver()
    driver.configure(discard=0)
    first = [(driver.wait_data_ready(), driver.read_raw()[2])[1] for _ in range(6)]
    assert first[0] < first[1] < first[2] < first[5]
    assert abs(first[5] - 30.0 / 8.75e-3) < 1
    assert first[0] < 0.9 * first[5]


def test_stream_fifo_with_watermark() -> None:
    bench = GyroBoard()
    driver = bench.driver()
    driver.configure(odr_hz=400, fifo="stream", watermark=9)
    assert driver.fifo_level().empty
    bench.clock.advance(9 * 2_500_000 + 1_000_000)
    assert not driver.fifo_level().watermark
    bench.clock.advance(2_500_000)
    level = driver.fifo_level()
    assert level.watermark and level.count == 10
    assert len(driver.drain_fifo(burst=True)) == 10
    driver.set_fifo("bypass")
    assert driver.fifo_level().empty and bench.chip.read_register(0x24) & 0x40 == 0


# -- self-test -----------------------------------------------------------------------------------
@pytest.mark.parametrize("fs", [250, 500, 2000])
def test_self_test_passes_on_a_good_part(fs: int) -> None:
    bench = GyroBoard(seed=fs)
    driver = bench.driver()
    driver.configure(full_scale_dps=fs)
    result = driver.self_test()
    assert result.passed
    expected = bench.chip.errors.self_test_dps(fs)
    assert result.positive_dps == pytest.approx(expected, abs=0.5)
    assert result.negative_dps == pytest.approx(expected, abs=0.5)
    assert bench.chip.read_register(0x23) & 0x06 == 0  # self-test switched off again


def test_self_test_fails_on_a_weak_part() -> None:
    weak = L3G4200DErrors.ideal()
    weak = L3G4200DErrors(weak.zero_rate_fraction, weak.zero_rate_tempco_fraction,
                          weak.sensitivity_error, weak.sensitivity_tempco_per_c, (0.3, 1.0, 1.0),
                          weak.noise_density_dps_rthz, weak.temperature_reference_c)
    bench = GyroBoard(errors=weak)
    driver = bench.driver()
    driver.configure()
    result = driver.self_test()
    assert not result.passed
    assert result.positive_dps[0] == pytest.approx(0.3 * 130, abs=0.1)


# -- user space: scripts written for a Raspberry Pi -----------------------------------------------
def test_smbus2_script_on_the_board() -> None:
    """smbus2 calls through board.smbus(1), as `python3 gyro.py` on a Pi would make them."""
    bench = GyroBoard(ideal=True)
    bench.world.spin(x=100.0, y=-100.0, z=200.0)
    bus = bench.board.smbus(1)
    assert bus.read_byte_data(ADDRESS, 0x0F) == 0xD3
    bus.write_byte_data(ADDRESS, 0x23, 0x80)
    bus.write_byte_data(ADDRESS, 0x20, 0x0F)
    bench.clock.advance(200_000_000)
    block = bus.read_i2c_block_data(ADDRESS, 0x28 | 0x80, 6)
    x, y, z = struct.unpack("<hhh", bytes(block))
    assert (x, y, z) == (round(100 / 8.75e-3), round(-100 / 8.75e-3), round(200 / 8.75e-3))
    # the classic mistake: no auto-increment bit, six copies of OUT_X_L
    assert bus.read_i2c_block_data(ADDRESS, 0x28, 6) == [x & 0xFF] * 6
    word = bus.read_word_data(ADDRESS, 0x2C | 0x80)
    assert word == z & 0xFFFF
    write = smbus2.i2c_msg.write(ADDRESS, [0xA8])
    read = smbus2.i2c_msg.read(ADDRESS, 6)
    bus.i2c_rdwr(write, read)
    assert struct.unpack("<hhh", bytes(read)) == (x, y, z)
    bus.write_i2c_block_data(ADDRESS, 0x32 | 0x80, [0x01, 0x02, 0x03])
    assert bus.read_i2c_block_data(ADDRESS, 0x32 | 0x80, 3) == [0x01, 0x02, 0x03]
    with pytest.raises(OSError) as info:
        bus.read_byte_data(0x68, 0x0F)
    assert info.value.errno == errno.EREMOTEIO
    bus.write_byte_data(ADDRESS, 0x0F, 0x00)
    assert bus.read_byte_data(ADDRESS, 0x0F) == 0xD3
    assert any("read-only WHO_AM_I" in m for m in bench.misuse.messages())


def test_spidev_script_on_the_board() -> None:
    bench = GyroBoard(ideal=True)
    bench.world.spin(z=-50.0)
    spi = bench.board.spidev()
    spi.open(0, 0)
    spi.mode = 3
    spi.max_speed_hz = 5_000_000
    assert spi.xfer2([0x8F, 0x00])[1] == 0xD3
    spi.xfer2([0x20, 0x0F])
    bench.clock.advance(200_000_000)
    data = spi.xfer2([0xE8] + [0] * 6)[1:]
    assert struct.unpack("<hhh", bytes(data))[2] == round(-50 / 8.75e-3)
    spi.mode = 0  # the wrong mode garbles and is reported
    spi.xfer2([0x8F, 0x00])
    assert any("mode 0" in m for m in bench.misuse.messages())


def test_firmware_driver_over_the_linux_hal_backends() -> None:
    """The same driver code a Pi would run: LinuxI2C/LinuxSPI over the board's front ends."""
    bench = GyroBoard(ideal=True)
    bench.world.spin(x=12.5)
    for hal in (LinuxI2C(1, smbus=bench.board.smbus(1)),
                LinuxSPI(0, 0, mode=3, spi=_opened(bench.board.spidev()))):
        driver = (L3G4200DDriver(hal, ADDRESS, delay=bench.board) if isinstance(hal, LinuxI2C)
                  else L3G4200DDriver(spi=hal, delay=bench.board))
        driver.configure()
        driver.wait_data_ready()
        assert driver.read_dps()[0] == pytest.approx(12.5, abs=8.75e-3)


def _opened(spi):
    spi.open(0, 0)
    return spi


@pytest.mark.parametrize("big_endian", [False, True])
@pytest.mark.parametrize("transport", ["i2c", "spi"])
def test_a_per_register_sample_is_six_one_register_reads_of_the_burst_bytes(
        transport: str, big_endian: bool) -> None:
    """The GY-80 demo's read: OUT_X_L..OUT_Z_H one by one (IIC without sub-address bit 7,
    section 2.1; SPI without MS, section 2.2); with BDU the pairs stay whole (section 5.3), so
    at a constant rate the sample is the burst's."""
    bench = GyroBoard(ideal=True)
    bench.world.spin(x=-100.0, y=50.0, z=200.0)
    if transport == "i2c":
        driver = bench.driver()
    else:
        driver = L3G4200DDriver(spi=bench.spi.device(0), delay=bench.board, clock=bench.board)
    driver.configure(big_endian=big_endian)
    driver.wait_data_ready()
    burst = driver.read_raw()
    log = bench.bus if transport == "i2c" else bench.spi
    log.enable_log()
    assert driver.read_raw(per_register=True) == burst
    if transport == "i2c":
        assert [t.messages[0].data for t in log.log] == [bytes((r,)) for r in range(0x28, 0x2E)]
        assert [len(t.messages[1].data) for t in log.log] == [1] * 6
    else:
        assert [frame[3][0] for frame in log.log] == [0x80 | r for r in range(0x28, 0x2E)]
