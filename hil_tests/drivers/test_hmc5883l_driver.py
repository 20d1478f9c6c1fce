"""The HMC5883L driver against the emulated part, and a Raspberry Pi style user-space script."""

from __future__ import annotations

import math
import struct

import numpy as np
import pytest
import smbus2

from drivers.hmc5883l import (
    CalibrationError,
    ChipNotFoundError,
    ConfigurationError,
    FieldOverflowError,
    HMC5883LDriver,
    MagSample,
    MeasurementTimeout,
    MinMaxCalibrator,
    WrongChipError,
    self_test_window,
)
from drivers.linux import LinuxI2C
from emulator.board import Board
from emulator.chips.base import I2CRegisterPort
from emulator.chips.hmc5883l import HMC5883L
from emulator.chips.hmc5883l_physics import HMC5883LErrors
from emulator.clock import VirtualClock
from emulator.i2c import I2CBus
from emulator.motion import tumble
from emulator.world import Airframe, World
from hil_tests.chips.test_hmc5883l_rig import MS, Bench

H = 0.46 * math.cos(math.radians(34.17))


def ready(bench: Bench, **kw) -> HMC5883LDriver:
    driver = bench.driver(**kw)
    driver.probe()
    return driver


# -- identity -------------------------------------------------------------------------------------
class FakeMaster:
    """An IIC master with some other part at 0x1E."""

    def __init__(self, ident: bytes) -> None:
        self.ident = ident

    def write(self, address: int, data: bytes) -> None:
        pass

    def read(self, address: int, length: int) -> bytes:
        return bytes(length)

    def write_read(self, address: int, data: bytes, length: int) -> bytes:
        return self.ident[:length]


def test_probe_reads_H43():
    assert ready(Bench()).probe() == b"H43"


def test_wrong_id_is_a_clear_error():
    with pytest.raises(WrongChipError) as caught:
        HMC5883LDriver(FakeMaster(b"\x00\x00\x00")).probe()
    message = str(caught.value)
    assert "0x000000" in message and "H43" in message and "0x1E" in message


def test_absent_part_is_not_found():
    clock = VirtualClock()
    with pytest.raises(ChipNotFoundError, match="no HMC5883L at 0x1E"):
        HMC5883LDriver(I2CBus(clock)).probe()
    bench = Bench(settle=False)  # powered just now: no ACK for 200 us (§3.3)
    with pytest.raises(ChipNotFoundError):
        bench.driver().probe()


# -- configuration --------------------------------------------------------------------------------
def test_configure_writes_the_registers():
    bench = Bench()
    driver = ready(bench)
    driver.configure(averaging=8, rate_hz=75.0, gain=440, mode="idle", bias="negative")
    assert bench.read(0x00, 2) == bytes([0x78 | 0x02, 0x80])
    bench.chip.sync()
    assert bench.chip.regs.peek(0x02) == 0x02


@pytest.mark.parametrize(("argument", "value"), [
    ("averaging", 3), ("rate_hz", 10.0), ("gain", 1000), ("mode", "sleep"), ("bias", "up")])
def test_bad_configuration_names_the_argument(argument, value):
    driver = ready(Bench())
    with pytest.raises(ConfigurationError) as caught:
        driver.configure(**{argument: value})
    assert isinstance(caught.value, ValueError)
    assert f"{argument}={value!r}" in str(caught.value) and "one of" in str(caught.value)


# -- samples --------------------------------------------------------------------------------------
def test_sample_order_and_scale():
    # Registers hold X, Z, Y (§2.4); the driver returns X, Y, Z.
    bench = Bench(ideal=True, world_input=False)
    bench.chip.set_constant_input((0.1, -0.2, 0.3))
    driver = ready(bench)
    driver.configure(gain=1090, mode="idle")
    sample = driver.measure_single()
    assert sample.raw == (109, -218, 327)
    assert sample.gauss == pytest.approx((0.1, -0.2, 0.3), abs=1 / 1090)


def test_overflow_is_reported_per_axis():
    bench = Bench(ideal=True, world_input=False)
    bench.chip.set_constant_input((0.1, 5.0, 0.3))
    driver = ready(bench)
    driver.configure(gain=1090, mode="idle")
    sample = driver.measure_single()
    assert sample.raw[1] == -4096 and sample.overflow == (False, True, False)
    with pytest.raises(FieldOverflowError) as caught:
        driver.read_si()
    assert caught.value.axes == ("Y",)
    driver.set_gain(230)  # +-8.9 G range
    driver.measure_single()  # the old gain's measurement
    assert driver.measure_single().gauss == pytest.approx((0.1, 5.0, 0.3), abs=1 / 230)


@pytest.mark.parametrize("wait", ["time", "status", "drdy"])
def test_single_measurement_by_each_wait(wait):
    bench = Bench(seed=4)
    bench.connect_drdy()
    driver = ready(bench)
    driver.configure(gain=1090, mode="idle")
    for yaw, expected_x in ((0, 0.0), (90, H), (-90, -H)):
        bench.world.hold(yaw=yaw)
        start = bench.clock.now_ns
        x, _y, _z = driver.measure_single(wait=wait).gauss
        assert x == pytest.approx(expected_x, abs=0.03)
        assert 6 * MS <= bench.clock.now_ns - start <= 8 * MS


def test_waits_need_their_hardware():
    driver = HMC5883LDriver(Bench().bus)
    with pytest.raises(ConfigurationError, match="wait='time' needs a delay"):
        driver.measure_single(wait="time")
    with pytest.raises(ConfigurationError, match="DRDY"):
        driver.measure_single(wait="drdy")
    with pytest.raises(ConfigurationError, match="wait='soon'"):
        driver.measure_single(wait="soon")


def test_wait_times_out_when_nothing_is_measured():
    bench = Bench()
    driver = ready(bench)
    driver.configure(mode="idle")
    start = bench.clock.now_ns
    with pytest.raises(MeasurementTimeout):
        driver.wait_ready(timeout_us=20_000)
    assert 20 * MS <= bench.clock.now_ns - start <= 22 * MS


def test_single_shots_on_drdy_approach_the_datasheet_160_hz():
    # §3.3: re-triggering on DRDY reaches about 160 Hz; the 6 ms measurement plus this bus's
    # MR write and six-byte read (400 kHz) set the pace.
    bench = Bench()
    bench.connect_drdy()
    driver = ready(bench)
    driver.configure(mode="idle")
    start, count = bench.clock.now_ns, 0
    while bench.clock.now_ns - start < 1000 * MS:
        driver.measure_single(wait="drdy")
        count += 1
    assert 150 <= count <= 166


def test_continuous_reading_at_the_rate():
    bench = Bench(seed=2)
    driver = ready(bench)
    driver.configure(averaging=8, rate_hz=75.0, mode="continuous")
    start = bench.clock.now_ns
    samples = [driver.read_fresh() for _ in range(75)]
    elapsed = (bench.clock.now_ns - start) / 1e9
    assert elapsed == pytest.approx(76 / 75, abs=0.01)  # first after 2/75 s, then 75 Hz
    ys = [s.gauss[1] for s in samples]
    assert np.mean(ys) == pytest.approx(H, rel=0.06)


def test_continuous_reading_paced_by_drdy():
    bench = Bench(seed=5)
    bench.connect_drdy()
    driver = ready(bench)
    driver.configure(rate_hz=30.0, mode="continuous")
    first = driver.read_fresh(wait="drdy")
    start = bench.clock.now_ns
    for _ in range(30):
        sample = driver.read_fresh(wait="drdy")
    assert (bench.clock.now_ns - start) / 1e9 == pytest.approx(1.0, abs=0.002)
    assert sample.gauss[1] == pytest.approx(first.gauss[1], abs=0.01)
    with pytest.raises(ConfigurationError, match="wait='time'"):
        driver.read_fresh(wait="time")


# -- gain latency (§2.2) ---------------------------------------------------------------------------
def test_gain_change_in_continuous_mode_discards_the_old_gain_result():
    bench = Bench(ideal=True, world_input=False)
    bench.chip.set_constant_input((0.5, -0.4, 0.3))
    driver = ready(bench)
    driver.configure(gain=1090, rate_hz=75.0, mode="continuous")
    assert driver.read_fresh().gauss == pytest.approx((0.5, -0.4, 0.3), abs=1 / 1090)
    for gain in (660, 230, 1370):
        driver.set_gain(gain)
        sample = driver.read_fresh()
        assert sample.gain == gain
        assert sample.gauss == pytest.approx((0.5, -0.4, 0.3), abs=1 / gain)


def test_gain_change_in_single_mode_decodes_with_the_gain_used():
    bench = Bench(ideal=True, world_input=False)
    bench.chip.set_constant_input((0.5, -0.4, 0.3))
    driver = ready(bench)
    driver.configure(gain=1090, mode="idle")
    driver.measure_single()
    driver.set_gain(230)
    first = driver.measure_single()
    assert first.gain == 1090 and first.raw[0] == 545  # measured with the old gain
    second = driver.measure_single()
    assert second.gain == 230 and second.raw[0] == 115
    assert driver.read_sample().gain == 230  # re-reading keeps the data's gain


# -- self-test (§4) --------------------------------------------------------------------------------
@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("bias", ["positive", "negative"])
def test_self_test_passes_on_good_parts_and_restores_the_configuration(seed, bias):
    bench = Bench(seed=seed)
    driver = ready(bench)
    driver.configure(averaging=2, rate_hz=30.0, gain=820, mode="continuous")
    result = driver.self_test(bias=bias)
    assert result.passed and result.gain == 390 and result.attempts == 1
    low, high = self_test_window(390)
    assert result.window == ((low, high) if bias == "positive" else (-high, -low))
    s = bench.chip.errors.sensitivity_error
    assert result.scale == pytest.approx(tuple(1 / (1 + e) for e in s), abs=0.02)
    assert bench.read(0x00, 2) == bytes([1 << 5 | 5 << 2, 2 << 5])
    assert driver.mode == "continuous"
    assert driver.read_fresh().gauss[1] == pytest.approx(H, rel=0.06)  # normal mode again


def test_self_test_steps_the_gain_down_when_the_field_overflows():
    # §4 procedure step 6 and §6 item 17: external field plus strap field overflows at 390.
    bench = Bench(ideal=True, world_input=False)
    bench.chip.set_constant_input((5.0, 0.0, 0.0))
    driver = ready(bench)
    result = driver.self_test()
    assert result.passed and result.gain == 330 and result.attempts == 2
    assert result.counts == (round(1.16 * 330), round(1.16 * 330), round(1.08 * 330))


def test_self_test_fails_a_part_outside_its_limits():
    broken = HMC5883LErrors(sensitivity_error=(-0.6, 0.0, 0.0))  # far outside +-5 %
    bench = Bench(errors=broken, world_input=False)
    driver = ready(bench)
    result = driver.self_test()
    assert not result.passed and result.gain == 230 and result.attempts == 3
    assert result.counts[0] < self_test_window(230)[0]


def test_self_test_rejects_bad_arguments():
    driver = ready(Bench())
    with pytest.raises(ConfigurationError, match="bias='normal'"):
        driver.self_test(bias="normal")
    with pytest.raises(ConfigurationError, match="attempts_per_gain=0"):
        driver.self_test(attempts_per_gain=0)


# -- the paper's min/max calibration (eq. 5-7, corrected eq. 6) ------------------------------------
def test_min_max_equations():
    cal = MinMaxCalibrator()
    for point in ((-1.0, -2.0, 0.0), (3.0, 0.0, 1.0), (1.0, -1.0, 0.5)):
        cal.add(point)
    result = cal.result()
    assert result.bias == (1.0, -1.0, 0.5)  # eq. 5: (max + min) / 2
    assert result.scale == (1.0, 2.0, 4.0)  # eq. 6: M_M / (max - min), M_M = 4
    assert result.apply((3.0, 0.0, 1.0)) == (2.0, 2.0, 2.0)  # eq. 7
    assert result.samples == 3


def test_calibrator_refuses_degenerate_data():
    with pytest.raises(CalibrationError, match="no samples"):
        MinMaxCalibrator().result()
    cal = MinMaxCalibrator()
    cal.add((0.0, 1.0, 2.0))
    cal.add((1.0, 1.0, 3.0))
    with pytest.raises(CalibrationError, match="axis Y"):
        cal.result()


def test_calibration_through_a_tumble_recovers_the_hard_iron():
    bench = Bench(seed=8)
    hard = (0.12, -0.20, 0.05)
    bench.world.airframe = Airframe(hard_iron_gauss=hard,
                                    soft_iron=((1.10, 0.0, 0.0), (0.0, 0.90, 0.0),
                                               (0.0, 0.0, 1.0)))
    # a brisk tumble: at 75 Hz its 32 s bring every axis within a few mG of its extremes
    bench.world.set_motion(tumble(32.0, (113.0, 71.0, 157.0)))
    driver = ready(bench)
    driver.configure(rate_hz=75.0, mode="continuous")
    result = driver.calibrate_min_max(samples=2400)
    s = bench.chip.errors.sensitivity_error
    for axis in range(3):
        assert result.bias[axis] == pytest.approx(hard[axis] * (1 + s[axis]), abs=0.008)
    spans = [hi - lo for lo, hi in zip(result.minimum, result.maximum, strict=True)]
    corrected = [k * span for k, span in zip(result.scale, spans, strict=True)]
    assert corrected == pytest.approx([max(spans)] * 3)
    # the soft iron's 1.1 / 0.9 shows as the X / Y spans
    assert spans[0] / spans[1] == pytest.approx(1.10 * (1 + s[0]) / (0.90 * (1 + s[1])),
                                                rel=0.02)
    raw, fixed = [], []
    bench.world.set_motion(tumble(20.0, (31.0, 19.0, 47.0)))
    for _ in range(300):
        m = driver.read_fresh().gauss
        raw.append(math.dist(m, (0, 0, 0)))
        fixed.append(math.dist(result.apply(m), (0, 0, 0)))
    assert np.std(fixed) / np.mean(fixed) < 0.3 * np.std(raw) / np.mean(raw)


def test_calibration_steps_let_a_scenario_move_the_airframe():
    bench = Bench(seed=1)
    driver = ready(bench)
    driver.configure(rate_hz=75.0, mode="continuous")
    attitudes = [(p, r, y) for p in (-90, 0, 90) for r in (-90, 0, 90, 180) for y in (0, 90)]
    result = driver.calibrate_min_max(len(attitudes),
                                      step=lambda i: bench.world.hold(*attitudes[i]))
    assert result.samples == len(attitudes)
    # right-angle attitudes never align an axis with the dipping field: the largest reading
    # is its horizontal part, on X (yaw 90) and on Y (yaw 0)
    assert max(result.maximum[:2]) == pytest.approx(H, rel=0.06)
    assert min(result.minimum[:2]) == pytest.approx(-H, rel=0.06)


def test_calibration_needs_continuous_mode():
    driver = ready(Bench())
    with pytest.raises(ConfigurationError, match="mode='single'"):
        driver.calibrate_min_max(10)


def test_mag_sample_is_plain_data():
    s = MagSample((1, -4096, 3), 1090)
    assert s.overflow == (False, True, False)
    with pytest.raises(FieldOverflowError, match="Y"):
        s.gauss  # noqa: B018


# -- user space on a Raspberry Pi: smbus2 calls through board.smbus(1) -----------------------------
def pi_board(seed: int = 0) -> tuple[Board, World, HMC5883L]:
    clock = VirtualClock()
    board = Board("uav", clock)
    board.add_i2c(1)
    world = World(clock)
    chip = HMC5883L(clock, rng=np.random.default_rng(np.random.SeedSequence(seed)))
    chip.connect_input(world.source("magnetic_field"))
    board.i2c(1).attach(0x1E, I2CRegisterPort(chip, 0x1E))
    clock.advance(60 * MS)
    return board, world, chip


def test_a_raspberry_pi_script_reads_a_heading():
    board, world, _chip = pi_board()
    time = board.clock.time_module()
    bus = board.smbus(1)
    assert bytes(bus.read_i2c_block_data(0x1E, 0x0A, 3)) == b"H43"
    bus.write_byte_data(0x1E, 0x00, 0x70)  # the datasheet example: 8 averages, 15 Hz
    bus.write_byte_data(0x1E, 0x01, 0xA0)  # 390 LSB/G
    bus.write_byte_data(0x1E, 0x02, 0x00)  # continuous
    time.sleep(0.2)
    headings = []
    for yaw in (0, 90, 180, -90):
        world.hold(yaw=yaw)
        time.sleep(0.14)
        while not bus.read_byte_data(0x1E, 0x09) & 0x01:
            time.sleep(0.005)
        x, z, y = struct.unpack(">hhh", bytes(bus.read_i2c_block_data(0x1E, 0x03, 6)))
        assert z < 0
        headings.append(math.degrees(math.atan2(x, y)))  # NOTES §8 item 3: atan2(m_x, m_y)
    # that is the paper's yaw (counter-clockwise, 0 with the nose north) from magnetic north
    declination = -(1 + 32 / 60)
    for heading, yaw in zip(headings, (0, 90, 180, -90), strict=True):
        expected = (yaw + declination + 180) % 360 - 180
        assert (heading - expected + 180) % 360 - 180 == pytest.approx(0, abs=3)


def test_a_pi_script_with_i2c_rdwr_and_burst_writes():
    board, _world, _chip = pi_board()
    time = board.clock.time_module()
    with board.smbus(1) as bus:
        bus.write_i2c_block_data(0x1E, 0x00, [0x18, 0x20, 0x00])  # CRA CRB MR in one burst
        assert bus.read_i2c_block_data(0x1E, 0x00, 2) == [0x18, 0x20]
        time.sleep(0.05)
        point = smbus2.i2c_msg.write(0x1E, [0x03])
        data = smbus2.i2c_msg.read(0x1E, 7)  # data plus SR: the pointer wraps to 0x03
        bus.i2c_rdwr(point, data)
        raw = bytes(data)
        assert raw[6] & 0xFC == 0
        again = smbus2.i2c_msg.read(0x1E, 6)
        bus.i2c_rdwr(again)
        assert bytes(again) == raw[:6]
        with pytest.raises(OSError) as caught:
            bus.read_byte_data(0x3C, 0x0A)  # the 8-bit address (§6 item 10)
        assert caught.value.errno == 121


def test_the_driver_runs_on_the_linux_backend_over_smbus():
    board, _world, _chip = pi_board(seed=3)
    driver = HMC5883LDriver(LinuxI2C(1, smbus=board.smbus(1)), delay=board, clock=board)
    assert driver.probe() == b"H43"
    driver.configure(averaging=4, rate_hz=30.0, gain=820, mode="continuous")
    x, y, z = driver.read_fresh().gauss
    assert math.hypot(x, y, z) == pytest.approx(0.46, rel=0.06)
    assert driver.self_test().passed


def test_a_per_register_sample_is_six_one_register_reads_of_the_burst_bytes():
    # The GY-80 demo's read: 0x03..0x08 one by one (§1.3); X, Z, Y big-endian (§2.4).
    bench = Bench(ideal=True, world_input=False)
    bench.chip.set_constant_input((0.1, -0.2, 0.3))
    driver = ready(bench)
    driver.configure(gain=1090, mode="idle")
    burst = driver.measure_single().raw
    bench.bus.enable_log()
    assert driver.read_raw(per_register=True) == burst == (109, -218, 327)
    assert [t.messages[0].data for t in bench.bus.log] == [bytes((r,)) for r in range(3, 9)]
    assert [len(t.messages[1].data) for t in bench.bus.log] == [1] * 6
