"""The ADXL345 driver against the emulated chip, and a Raspberry Pi style smbus2 script."""

from __future__ import annotations

import dataclasses
import errno
import math
import struct

import numpy as np
import pytest

from drivers.adxl345 import (
    FACES,
    ADXL345Driver,
    DataTimeoutError,
    DriverConfigError,
    NoResponseError,
    WrongChipError,
    self_test_limits_lsb,
    six_position_calibration,
)
from drivers.linux import LinuxI2C
from emulator.board import Board
from emulator.chips.adxl345 import ADXL345
from emulator.clock import VirtualClock
from emulator.errors import HardwareMisuseWarning, MisuseLog
from emulator.i2c import I2CTiming
from emulator.world import STANDARD_GRAVITY as G
from emulator.world import World
from fusion.calibration_inertial import PerAxisCalibration

# The six faces as attitudes of the airframe (chip axes = body axes: X right, Y forward, Z up).
POSES = {"+z": {}, "-z": {"roll": 180}, "+x": {"roll": -90}, "-x": {"roll": 90},
         "+y": {"pitch": 90}, "-y": {"pitch": -90}}


@dataclasses.dataclass
class Rig:
    clock: VirtualClock
    board: Board
    world: World
    chip: ADXL345
    misuse: MisuseLog

    def settle(self, ms: float = 50.0) -> None:
        self.board.delay_us(ms * 1000)


def make_rig(seed: int = 1, *, ideal: bool = False, warn: bool = False, **options) -> Rig:
    clock = VirtualClock()
    misuse = MisuseLog(warn=warn)
    board = Board("uav", clock, misuse)
    bus = board.add_i2c(1, I2CTiming.hardware(400_000))
    world = World(clock)
    chip = ADXL345(clock, rng=np.random.default_rng(seed), ideal=ideal, misuse=misuse, **options)
    chip.connect_input(world.source("specific_force"))
    bus.attach(chip.i2c_address, chip.i2c_port())
    return Rig(clock, board, world, chip, misuse)


def driver_for(rig: Rig) -> ADXL345Driver:
    return ADXL345Driver(rig.board.i2c(1), address=rig.chip.i2c_address, delay=rig.board)


class OtherPart:
    """An IIC part that answers at 0x53 with another DEVID (an ADXL346 reads 0xE6)."""

    def i2c_start(self, read: bool) -> bool:
        return True

    def i2c_write(self, data: bytes) -> int:
        return len(data)

    def i2c_read(self, length: int) -> bytes:
        return b"\xe6" * length

    def i2c_stop(self) -> None:
        pass


# -- bring-up -----------------------------------------------------------------------------------
def test_probe_reads_devid():
    assert driver_for(make_rig()).probe() == 0xE5


def test_probe_of_another_part_is_a_wrong_chip_error():
    board = Board("uav", VirtualClock())
    board.add_i2c(1).attach(0x53, OtherPart())
    with pytest.raises(WrongChipError, match="DEVID 0xE6, an ADXL345 reads 0xE5"):
        ADXL345Driver(board.i2c(1)).probe()


def test_probe_at_the_other_address_is_no_response():
    rig = make_rig()
    with pytest.raises(NoResponseError, match="0x1D") as info:
        ADXL345Driver(rig.board.i2c(1), address=0x1D).probe()
    assert info.value.__cause__.errno == errno.EREMOTEIO


@pytest.mark.parametrize("kwargs, argument", [
    ({"range_g": 3}, "range_g"), ({"rate_hz": 120}, "rate_hz"),
    ({"fifo_mode": "ring"}, "fifo_mode"), ({"watermark": 40}, "watermark"),
    ({"full_resolution": 1}, "full_resolution"),
])
def test_bad_configuration_names_the_argument(kwargs, argument):
    driver = driver_for(make_rig())
    with pytest.raises(DriverConfigError) as info:
        driver.configure(**kwargs)
    assert info.value.argument == argument
    assert isinstance(info.value, ValueError)


def test_configure_writes_the_registers_the_datasheet_names():
    rig = make_rig()
    driver = driver_for(rig)
    driver.configure(range_g=8, full_resolution=True, rate_hz=400, low_power=True,
                     fifo_mode="stream", watermark=16)
    values = rig.chip.regs.values
    assert (values[0x31], values[0x2C], values[0x38], values[0x2D]) == (0x0A, 0x1C, 0x90, 0x08)
    driver.configure(rate_hz=3.125)  # exact rate or the datasheet's label 3.13 (4.1)
    assert values[0x2C] == 0x05
    assert rig.misuse.messages() == []


# -- data ---------------------------------------------------------------------------------------
def test_flat_and_still_reads_one_g_up():
    rig = make_rig(seed=4)
    driver = driver_for(rig)
    driver.probe()
    driver.configure()
    x, y, z = driver.average_raw(50)
    e = rig.chip.errors
    assert abs(x) < 0.15 * 256 + 3 and abs(y) < 0.15 * 256 + 3  # 0 g offset limits (4.4)
    assert z == pytest.approx(256, abs=0.25 * 256 + 0.1 * 256)
    assert z == pytest.approx(e.sensitivity_lsb_per_g[2] * (1 + e.zero_g_offset_g[2]), abs=0.6)


def test_left_justified_words_decode_to_the_same_values():
    rig = make_rig(ideal=True)
    driver = driver_for(rig)
    rig.world.hold(pitch=30)
    for left in (False, True):
        driver.configure(range_g=16, justify_left=left)
        rig.settle()
        x, y, z = driver.read_si()
        assert x == pytest.approx(0.0, abs=G / 256)
        assert y == pytest.approx(G * math.sin(math.radians(30)), abs=G / 256)
        assert z == pytest.approx(G * math.cos(math.radians(30)), abs=G / 256)


def test_fifo_fills_at_the_odr_and_drains_in_order():
    rig = make_rig()
    driver = driver_for(rig)
    driver.configure(rate_hz=100, fifo_mode="stream")
    rig.settle(1.1 + 200)
    assert driver.fifo_status() == (False, 20)
    samples = driver.drain_fifo()
    assert len(samples) == 20
    assert driver.fifo_status()[1] == 0


def test_polling_a_part_in_standby_times_out():
    rig = make_rig()
    driver = ADXL345Driver(rig.board.i2c(1), delay=rig.board, max_polls=50)
    driver.configure(measure=False)
    with pytest.raises(DataTimeoutError, match="is the part measuring"):
        driver.read_fresh_raw()


# -- self-test (4.5) ----------------------------------------------------------------------------
@pytest.mark.parametrize("seed", range(6))
def test_self_test_passes_and_measures_the_parts_response(seed):
    rig = make_rig(seed=seed)
    driver = driver_for(rig)
    driver.configure(range_g=4, full_resolution=False, rate_hz=50, fifo_mode="stream",
                     watermark=8)
    before = list(rig.chip.regs.values[0x2C:0x32])
    result = driver.self_test(samples=32)
    assert result.passed
    e = rig.chip.errors
    response = [e.sensitivity_lsb_per_g[i] * e.self_test_g[i] for i in range(3)]
    assert result.delta_lsb == pytest.approx(response, abs=2.0)
    rig.chip.sync()
    after = list(rig.chip.regs.values[0x2C:0x32])
    assert [after[i] for i in (0, 1, 5)] == [before[i] for i in (0, 1, 5)]  # config restored
    assert rig.chip.regs.values[0x38] == 0x88


def test_a_part_with_a_weak_self_test_fails():
    rig = make_rig(seed=2)
    rig.chip.errors = dataclasses.replace(rig.chip.errors, self_test_g=(0.1, -0.1, 0.1))
    result = driver_for(rig).self_test()
    assert not result.passed and not result.within_window


def test_self_test_limits_follow_the_supply():
    assert self_test_limits_lsb(2.5) == ((50, 540), (-540, -50), (75, 875))
    x, _, z = self_test_limits_lsb(3.3)
    assert x == pytest.approx((50 * 1.77, 540 * 1.77)) and z == pytest.approx((75 * 1.47,
                                                                               875 * 1.47))
    with pytest.raises(DriverConfigError):
        self_test_limits_lsb(5.0)


# -- six-position calibration (NOTES.md section 2) ---------------------------------------------
def test_six_position_equations():
    averages = {"+x": (266, 0, 0), "-x": (-250, 0, 0), "+y": (0, 250, 0), "-y": (0, -262, 0),
                "+z": (0, 0, 270), "-z": (0, 0, -240)}
    cal = six_position_calibration(averages)
    assert cal.bias == (8.0, -6.0, 15.0)  # eq. 1: (a+ + a-) / 2
    assert cal.scale == (512 / 516, 512 / 512, 512 / 510)  # eq. 2: 512 / (a+ - a-)
    assert cal.apply((266, 250, -240)) == pytest.approx((256, 256, -256))  # eq. 3
    with pytest.raises(DriverConfigError, match="missing"):
        six_position_calibration({"+x": (1, 0, 0)})


def check_calibrated(rig: Rig, driver: ADXL345Driver, cal: PerAxisCalibration) -> None:
    e = rig.chip.errors
    for pose in ({"pitch": 30}, {"roll": -45}, {"pitch": -60, "roll": 20}):
        rig.world.hold(**pose)
        rig.settle()
        raw = driver.average_raw(64)
        truth = rig.world.specific_force(rig.clock.now_ns)
        got = [v * G / 256 for v in cal.apply(raw)]
        uncalibrated = [v * G / 256 for v in raw]
        cross = max(abs(c) for row in e.cross_axis for c in row) * G  # not a per-axis error
        for k in range(3):
            assert got[k] == pytest.approx(truth[k], abs=2 * cross + 0.03)
        assert max(abs(got[k] - truth[k]) for k in range(3)) < max(
            abs(uncalibrated[k] - truth[k]) for k in range(3))


def test_six_position_calibration_with_a_positioning_callable():
    rig = make_rig(seed=7)
    driver = driver_for(rig)
    driver.configure(range_g=16, full_resolution=True, rate_hz=100)
    visited = []

    def position(face: str) -> None:
        visited.append(face)
        rig.world.hold(**POSES[face])
        rig.settle()

    cal = driver.calibrate_six_position(position, samples=64)
    assert visited == list(FACES)
    e = rig.chip.errors
    assert cal.bias == pytest.approx([e.sensitivity_lsb_per_g[i] * e.zero_g_offset_g[i]
                                          for i in range(3)], abs=0.5)
    assert cal.scale == pytest.approx([256 / s for s in e.sensitivity_lsb_per_g], rel=2e-3)
    check_calibrated(rig, driver, cal)


def test_six_position_calibration_driven_by_a_scenario_generator():
    rig = make_rig(seed=8)
    driver = driver_for(rig)
    driver.configure(fifo_mode="stream")  # averaging drains the FIFO

    def scenario():
        for face in ("-z", "+y", "+x", "-x", "-y", "+z"):
            rig.world.hold(**POSES[face])
            rig.settle(100)
            yield face

    cal = driver.calibrate_six_position(scenario(), samples=48)
    check_calibrated(rig, driver, cal)


# -- SPI ----------------------------------------------------------------------------------------
def spi_rig(wiring: str, hz: int = 5_000_000):
    rig = make_rig()
    bus = rig.board.add_spi(0, hz=hz, mode=3)
    bus.attach(0, rig.chip.spi_port(wiring), mode=ADXL345.SPI_MODE)
    return rig, bus.device(0)


@pytest.mark.parametrize("wiring", ["4-wire", "3-wire"])
def test_driver_over_spi(wiring):
    rig, dev = spi_rig(wiring)
    driver = ADXL345Driver.over_spi(dev, delay=rig.board, three_wire=wiring == "3-wire")
    assert driver.probe() == 0xE5
    driver.configure(fifo_mode="stream")
    rig.settle(1.1 + 100)
    assert len(driver.drain_fifo()) == 10
    assert rig.misuse.messages() == []  # 5 us between FIFO reads at 5 MHz (5.3)


def test_fast_spi_drain_without_delay_is_reported():
    rig, dev = spi_rig("4-wire")
    driver = ADXL345Driver.over_spi(dev)
    driver.configure(fifo_mode="stream")
    rig.settle(1.1 + 100)
    driver.drain_fifo()
    assert any("5 us" in m for m in rig.misuse.messages())


# -- a script written for a Raspberry Pi (smbus2) -----------------------------------------------
def pi_script_configure(bus, address: int = 0x53) -> int:
    """What a Pi user writes: check the ID, full-res +-16 g, 100 Hz, stream FIFO, measure."""
    devid = bus.read_byte_data(address, 0x00)
    bus.write_byte_data(address, 0x2D, 0x00)
    bus.write_byte_data(address, 0x31, 0x0B)
    bus.write_byte_data(address, 0x2C, 0x0A)
    bus.write_byte_data(address, 0x38, 0x80)
    bus.write_byte_data(address, 0x2D, 0x08)
    return devid


def pi_script_read_g(bus, address: int = 0x53) -> tuple[float, float, float]:
    x, y, z = struct.unpack("<hhh", bytes(bus.read_i2c_block_data(address, 0x32, 6)))
    return x / 256, y / 256, z / 256


def test_raspberry_pi_script_reads_what_a_real_chip_would():
    rig = make_rig(seed=3)
    time = rig.clock.time_module()
    with rig.board.smbus(1) as bus:
        assert pi_script_configure(bus) == 0xE5
        time.sleep(0.1011)  # turn-on and ten samples at 100 Hz
        entries = bus.read_byte_data(0x53, 0x39) & 0x3F
        assert entries == 10  # the FIFO fills at the ODR
        time.sleep(0.1)
        assert bus.read_byte_data(0x53, 0x39) & 0x3F == 20
        flat = np.mean([pi_script_read_g(bus) for _ in range(20)], axis=0)
        assert flat == pytest.approx((0, 0, 1), abs=0.3)  # about +1 g on Z (offsets <= 250 mg)
        rig.world.hold(pitch=30)  # nose up 30 deg
        for _ in range(32):  # empty the FIFO of the flat samples
            bus.read_i2c_block_data(0x53, 0x32, 6)
        time.sleep(0.33)
        tilted = np.mean([pi_script_read_g(bus) for _ in range(32)], axis=0)
        e = rig.chip.errors
        assert tilted[1] == pytest.approx(math.sin(math.radians(30)), abs=0.15)
        expect_y = (e.sensitivity_lsb_per_g[1] * (0.5 + e.zero_g_offset_g[1] + e.cross_axis[1][2]
                                                  * math.cos(math.radians(30)))) / 256
        assert tilted[1] == pytest.approx(expect_y, abs=0.01)


def test_raspberry_pi_script_sees_nack_and_an_ignored_devid_write():
    rig = make_rig(warn=True)
    with rig.board.smbus(1) as bus:
        with pytest.raises(OSError) as info:
            bus.read_byte_data(0x1D, 0x00)  # ALT ADDRESS is low: nobody at 0x1D
        assert info.value.errno == errno.EREMOTEIO
        with pytest.warns(HardwareMisuseWarning, match="read-only DEVID ignored"):
            bus.write_byte_data(0x53, 0x00, 0x00)
        assert bus.read_byte_data(0x53, 0x00) == 0xE5


def test_the_same_driver_through_the_linux_backend_on_smbus():
    rig = make_rig(seed=5)
    rig.world.hold(pitch=30)
    i2c = LinuxI2C(1, smbus=rig.board.smbus(1))  # what the driver gets on a Raspberry Pi
    driver = ADXL345Driver(i2c, delay=rig.board)
    assert driver.probe() == 0xE5
    driver.configure(fifo_mode="stream")
    rig.settle(1.1 + 320)
    assert driver.fifo_status() == (False, 32)
    y = np.mean([s[1] for s in driver.drain_fifo()]) / 256
    assert y == pytest.approx(math.sin(math.radians(30)), abs=0.15)


def test_interrupt_routing_offsets_and_fifo_through_the_driver():
    rig = make_rig(ideal=True)
    int1, int2 = rig.board.add_pin("INT1"), rig.board.add_pin("INT2")
    rig.chip.connect_pin("INT1", int1)
    rig.chip.connect_pin("INT2", int2)
    driver = driver_for(rig)
    driver.configure(fifo_mode="bypass")
    driver.set_interrupts(enable=0x82, int2=0x02, active_low=True)  # DATA_READY 1, watermark 2
    driver.set_fifo("fifo", watermark=4)
    rig.settle(45)
    assert (int1.value, int2.value) == (0, 0)  # active low: data ready and watermark asserted
    driver.drain_fifo()
    assert (int1.value, int2.value) == (1, 1)
    driver.set_fifo("bypass")
    driver.write_offsets(3, -2, 0)  # 15.6 mg/LSB = 4 full-resolution LSBs (3.5)
    rig.settle(20)
    assert driver.read_raw() == (12, -8, 256)
    with pytest.raises(DriverConfigError):
        driver.write_offsets(200, 0, 0)
    with pytest.raises(DriverConfigError):
        driver.set_interrupts(enable=0x100)


def test_averaging_in_fifo_mode_discards_all_33_old_samples():
    rig = make_rig(ideal=True)
    driver = driver_for(rig)
    driver.configure(fifo_mode="fifo")
    rig.settle(500)  # full: 32 entries and one in the output stage, all flat
    rig.chip.sync()  # World.hold changes the motion for all times: take the flat samples first
    rig.world.hold(roll=180)  # upside down from now on
    rig.settle(20)
    assert driver.average_raw(8) == (0.0, 0.0, -256.0)


@pytest.mark.parametrize("transport", ["i2c", "spi"])
def test_a_per_register_sample_is_six_one_register_reads(transport):
    """The GY-80 demo's read: DATAX0..DATAZ1 in six transactions (IIC pointer bytes, 1.4; SPI
    commands without MB, 1.5); an ideal part held still gives the burst's sample."""
    rig = make_rig(ideal=True)
    if transport == "i2c":
        driver = driver_for(rig)
        log = rig.board.i2c(1)
    else:
        log = rig.board.add_spi(0, hz=5_000_000, mode=3)
        log.attach(0, rig.chip.spi_port("4-wire"), mode=ADXL345.SPI_MODE)
        driver = ADXL345Driver.over_spi(log.device(0), delay=rig.board)
    rig.world.hold(pitch=30, roll=-20)
    driver.configure(range_g=16)
    rig.settle()
    burst = driver.read_raw()
    rig.settle(20.0)  # two new samples at 100 Hz
    log.enable_log()
    assert driver.read_raw(per_register=True) == burst
    if transport == "i2c":
        assert [t.messages[0].data for t in log.log] == [bytes((r,)) for r in range(0x32, 0x38)]
        assert [len(t.messages[1].data) for t in log.log] == [1] * 6
    else:
        assert [frame[3][0] for frame in log.log] == [0x80 | r for r in range(0x32, 0x38)]
