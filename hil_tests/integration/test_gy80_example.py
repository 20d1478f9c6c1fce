"""docs/examples/gy80_pi.py, unmodified, on the emulated UAV board of the paper rig.

The example runs through the HAL's Linux backend over the board's smbus2/spidev front ends. On
IIC bus 1 each GY-80 address gets, in this order of preference: the device the rig itself
attaches there; else the chip's emulator if ``emulator.chips.<part>`` is importable (built
``ideal=True`` on the rig's world); else a small fake from gy80_fakes.py. SPI 0.0 gets the rig's
radio or a fake. Expectations are the world's truth within 1.5 LSB for ideal chips and fakes,
and within the datasheet's offset and sensitivity limits for chips with their error models.
"""

from __future__ import annotations

import importlib
import importlib.util
import io
import itertools
import math
import os
import pathlib
import struct
import subprocess
import sys

import numpy as np
import pytest

from emulator.board import Board
from emulator.chips.base import I2CRegisterPort
from emulator.rigs import paper_rig

from .gy80_fakes import FakeADXL345, FakeHMC5883L, FakeL3G4200D, FakeNRF24

ROOT = pathlib.Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "docs" / "examples" / "gy80_pi.py"
G = 9.80665

SENSORS = {  # address: (module, class, fake, world quantity)
    0x53: ("emulator.chips.adxl345", "ADXL345", FakeADXL345, "specific_force"),
    0x69: ("emulator.chips.l3g4200d", "L3G4200D", FakeL3G4200D, "angular_rate"),
    0x1E: ("emulator.chips.hmc5883l", "HMC5883L", FakeHMC5883L, "magnetic_field"),
}
# Per-axis tolerances (absolute, proportional) in m/s^2, rad/s, gauss.
TIGHT = {"ADXL345": (1.5 * G / 256, 0.0), "L3G4200D": (math.radians(1.5 * 0.00875), 0.0),
         "HMC5883L": (1.5 / 1090, 0.0)}
DATASHEET = {  # adxl345.md §4.4 (Z offset 250 mg, 230..282 LSB/g); l3g4200d.md §5.4 (zero-rate
    # +-10 dps at 250 dps, 2 %); hmc5883l.md §3.1 (gain +-5 %, cross-axis 0.2 % FS)
    "ADXL345": (0.25 * G + 0.05, 0.11), "L3G4200D": (math.radians(10.5), 0.03),
    "HMC5883L": (0.02, 0.06)}


def load_example():
    """The example file as a module (registered first: its dataclasses need that)."""
    name = "gy80_pi_example"
    if name not in sys.modules:
        spec = importlib.util.spec_from_file_location(name, EXAMPLE)
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        spec.loader.exec_module(module)
    return sys.modules[name]


def chip_class(module: str, name: str):
    try:
        return getattr(importlib.import_module(module), name)
    except ModuleNotFoundError as exc:
        if exc.name != module:
            raise
        return None


def equip(rig) -> dict[str, object]:
    """Give the UAV board its GY-80 and radio; return name -> (kind, device)."""
    bus = rig.uav.i2c(1)
    placed: dict[str, object] = {}
    for address, (module, name, fake, quantity) in SENSORS.items():
        if address in bus.devices:
            device = bus.devices[address]
            placed[name] = ("rig", getattr(device, "chip", device))
            continue
        cls = chip_class(module, name)
        if cls is None:
            device = fake(rig.clock, rig.world.source(quantity))
            placed[name] = ("fake", device)
        else:
            chip = cls(rig.clock, rng=np.random.default_rng(address), misuse=rig.misuse,
                       ideal=True)
            chip.connect_input(rig.world.source(chip.quantity))
            device = chip.i2c_port() if hasattr(chip, "i2c_port") else \
                I2CRegisterPort(chip, address)
            placed[name] = ("chip", chip)
        bus.attach(address, device)
    spi = rig.uav.spi(0)
    if 0 in spi.chip_selects:
        placed["nRF24L01+"] = ("rig", None)
    else:
        radio = FakeNRF24(rig.clock, rig.uav.pin("NRF_CE"), rig.uav.pin("NRF_IRQ"))
        spi.attach(0, radio, mode=0)
        placed["nRF24L01+"] = ("fake", radio)
    return placed


def tolerance(placed, name: str, value: float) -> float:
    absolute, proportional = (DATASHEET if placed[name][0] == "rig" else TIGHT)[name]
    return absolute + proportional * abs(value)


def check_vector(placed, name, got, expected):
    for g, e in zip(got, expected, strict=True):
        assert abs(g - e) <= tolerance(placed, name, e), (name, got, expected)


@pytest.fixture
def rig():
    return paper_rig(seed=3)


def test_spinning_level_board_reads_gravity_rate_and_the_earths_field(rig):
    placed = equip(rig)
    rig.world.spin(z=45.0)  # a level turn to the left at 45 deg/s
    example = load_example()
    samples = example.run(example.open_emulated_platform(rig.uav), 40, 50.0, io.StringIO())
    earth = rig.world.earth
    horizontal = math.hypot(earth.field_enu[0], earth.field_enu[1])
    for s in samples:
        check_vector(placed, "ADXL345", s.specific_force_mps2, (0.0, 0.0, earth.gravity_mps2))
        check_vector(placed, "L3G4200D", s.rate_rps, (0.0, 0.0, math.radians(45.0)))
        h = math.hypot(s.field_gauss[0], s.field_gauss[1])
        assert abs(h - horizontal) <= 2 * tolerance(placed, "HMC5883L", horizontal)
        assert abs(s.field_gauss[2] - earth.field_enu[2]) <= \
            tolerance(placed, "HMC5883L", earth.field_enu[2])
    # Paced on virtual time at exactly 50 Hz, every packet acknowledged by TX_DS.
    assert {b.t_ns - a.t_ns for a, b in itertools.pairwise(samples)} == {20_000_000}
    assert all(s.sent for s in samples)
    kind, radio = placed["nRF24L01+"]
    if kind == "fake":
        assert [struct.unpack("<H9h", p[:20]) for p in radio.sent] == \
            [(i, *s.raw) for i, s in enumerate(samples)]
        assert all(len(p) == 32 for p in radio.sent)


def test_tilted_board_matches_the_worlds_truth_axis_by_axis(rig):
    placed = equip(rig)
    rig.world.hold(pitch=30.0, roll=-20.0, yaw=50.0)
    example = load_example()
    samples = example.run(example.open_emulated_platform(rig.uav), 10, 100.0, io.StringIO())
    for s in samples:
        check_vector(placed, "ADXL345", s.specific_force_mps2, rig.world.specific_force(s.t_ns))
        check_vector(placed, "L3G4200D", s.rate_rps, (0.0, 0.0, 0.0))
        check_vector(placed, "HMC5883L", s.field_gauss, rig.world.magnetic_field(s.t_ns))
    assert samples[0].specific_force_mps2[1] > 4.0  # nose up: +g sin 30 on Forward


def test_example_configures_the_chips_as_its_comments_say(rig):
    placed = equip(rig)
    example = load_example()
    example.run(example.open_emulated_platform(rig.uav), 2, 100.0, io.StringIO())
    for name, expected in (("ADXL345", example.ADXL345_SETUP),
                           ("L3G4200D", example.L3G4200D_SETUP),
                           ("HMC5883L", example.HMC5883L_SETUP)):
        kind, device = placed[name]
        if kind == "fake":
            assert device.writes == list(expected)
        else:
            for register, value in expected:
                assert device.read_register(register) & value == value


def test_main_prints_a_header_a_line_per_sample_and_a_summary(rig):
    equip(rig)
    out = io.StringIO()
    example = load_example()
    assert example.main(["--emulate", "--samples", "5", "--rate", "100"], board=rig.uav,
                        out=out) == 0
    lines = out.getvalue().splitlines()
    assert lines[0].split()[:4] == ["t_ms", "ax_g", "ay_g", "az_g"]
    assert len(lines) == 1 + 5 + 1
    assert [float(line.split()[0]) for line in lines[1:6]] == [0.0, 10.0, 20.0, 30.0, 40.0]
    assert all(line.split()[-1] == "ok" for line in lines[1:6])
    assert abs(float(lines[1].split()[3]) - 1.0) < 0.3  # az about +1 g, flat
    assert lines[-1].startswith("5 samples, 5 packets sent, 0 without TX_DS")


def test_a_missing_chip_is_named_with_its_address(rig, capsys):
    equip(rig)
    rig.uav.i2c(1).detach(0x69)
    assert load_example().main(["--emulate", "--samples", "1"], board=rig.uav) == 1
    assert "no L3G4200D answered at 0x69 (NACK)" in capsys.readouterr().err


def test_a_look_alike_is_refused_by_its_identity(rig, capsys):
    bus = rig.uav.i2c(1)
    look_alike = FakeADXL345(rig.clock, rig.world.source("specific_force"))
    look_alike.regs[0x00] = 0xE6  # the ADXL346's DEVID (adxl345.md §1.1)
    bus.detach(0x53)
    bus.attach(0x53, look_alike)
    equip(rig)
    assert load_example().main(["--emulate", "--samples", "1"], board=rig.uav) == 1
    assert "is not an ADXL345: identity reads e6, expected e5" in capsys.readouterr().err


def test_a_silent_radio_is_reported(rig, capsys):
    board = Board("pi", rig.clock)
    bus = board.add_i2c(1)
    for address, (_, _, fake, quantity) in SENSORS.items():
        bus.attach(address, fake(rig.clock, rig.world.source(quantity)))
    board.add_spi(0).attach(0, SilentSPI(), mode=0)
    board.add_pin("NRF_CE", "out")
    board.add_pin("NRF_IRQ", "in", level=1)
    assert load_example().main(["--emulate", "--samples", "1"], board=board) == 1
    err = capsys.readouterr().err
    assert "no nRF24L01+ on SPI: register 0x03 reads 0x00 after writing 0x03" in err


class SilentSPI:
    """Nothing on the bus: MISO held low."""

    def spi_select(self):
        pass

    def spi_exchange(self, data):
        return bytes(len(data))

    def spi_deselect(self):
        pass


def test_the_script_runs_as_a_program_with_emulate():
    """``python gy80_pi.py --emulate`` on the paper rig as it is built today."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    result = subprocess.run([sys.executable, str(EXAMPLE), "--emulate", "--samples", "3"],
                            capture_output=True, text=True, env=env, timeout=120, check=False)
    bare = paper_rig().uav
    if 0 not in bare.spi(0).chip_selects:
        assert result.returncode == 1
        assert "cannot open the buses" in result.stderr and "/dev/spidev0.0" in result.stderr
    elif not all(a in bare.i2c(1).devices for a in SENSORS):
        assert result.returncode == 1
        assert "answered at 0x" in result.stderr
    else:
        assert result.returncode == 0, result.stderr
        assert len(result.stdout.splitlines()) == 1 + 3 + 1
