"""Rigs: complete benches wired as a paper describes them.

:func:`paper_rig` builds the system of Peng et al. (2015): the UAV board with a GY-80 style
sensor set on IIC bus 1 (ADXL345 at 0x53, L3G4200D at 0x69, HMC5883L at 0x1E) and an
nRF24L01+ on SPI bus 0 chip select 0; the ground board with its nRF24L01+ on SPI 0.0 and a UART
to the PC; both on one clock, in one world, joined by one radio channel.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from .board import Board
from .chips.adxl345 import ADXL345
from .chips.hmc5883l import HMC5883L
from .chips.l3g4200d import L3G4200D
from .chips.nrf24l01 import NRF24L01
from .clock import LocalClock, VirtualClock
from .errors import MisuseLog, check_choice
from .i2c import I2CTiming
from .radio.channel import RadioChannel
from .seeds import check_seed, component_rng, component_seed
from .uart import UART, UARTFormat
from .world import Earth, Mount, World

UAV_PINS = {
    "NRF_CE": "out", "NRF_IRQ": "in",
    "ADXL_INT1": "in", "ADXL_INT2": "in",
    "L3G_INT1": "in", "L3G_DRDY": "in",
    "HMC_DRDY": "in",
}
GROUND_PINS = {"NRF_CE": "out", "NRF_IRQ": "in"}
PAPER_UART = UARTFormat(115_200)


@dataclass
class Rig:
    """A bench: clock, world, boards, the radio channel and the PC's serial port."""

    seed: int
    clock: VirtualClock
    world: World
    uav: Board
    ground: Board
    pc_port: UART
    misuse: MisuseLog
    channel: RadioChannel
    chips: dict[str, object] = field(default_factory=dict)


def _board(name: str, clock: VirtualClock | LocalClock, misuse: MisuseLog,
           pins: dict[str, str]) -> Board:
    board = Board(name, clock, misuse)
    for pin, direction in pins.items():
        board.add_pin(pin, direction, level=1 if pin.endswith("IRQ") else 0)
    return board


SETTLED_NS = -10**9  # "powered on a second ago": every start-up time has passed


def paper_rig(seed: int = 0, *, i2c_timing: I2CTiming | None = None,
              earth: Earth | None = None, mount: Mount | None = None, ideal: bool = False,
              settled: bool = True, distance_m: float = 100.0,
              ground_timeline: str = "shared", warn_misuse: bool = False) -> Rig:
    """The paper's bench, chips aligned with the body frame (X right, Y forward, Z up).

    ``mount`` places the sensor board on the airframe (default aligned); ``ideal`` builds the
    sensors without noise, offset or sensitivity errors; ``settled=False`` powers everything on
    at t = 0, so the firmware must wait out the chips' start-up times as on a real board.
    ``ground_timeline='local'`` gives the ground station its own timeline (a
    :class:`~emulator.clock.LocalClock`) for firmware that runs in interrupt handlers beside
    the UAV's, so its work never holds back the UAV's audited time; the default shares the
    clock, which suits scripts that drive the ground board in a loop.
    """
    check_seed(seed)
    check_choice("ground_timeline", ground_timeline, ("shared", "local"))
    clock = VirtualClock()
    misuse = MisuseLog(warn=warn_misuse)
    world = World(clock, earth or Earth())
    uav = _board("uav", clock, misuse, UAV_PINS)
    uav.add_i2c(1, i2c_timing)
    uav.add_spi(0)
    ground_clock = LocalClock(clock) if ground_timeline == "local" else clock
    ground = _board("ground", ground_clock, misuse, GROUND_PINS)
    ground.add_spi(0)
    ground_uart = ground.add_uart(1, PAPER_UART)
    pc_port = UART(clock, "pc", PAPER_UART, misuse=misuse)
    ground_uart.connect(pc_port)
    channel = RadioChannel(clock, component_seed(seed, "radio"), distance_m=distance_m)
    rig = Rig(seed, clock, world, uav, ground, pc_port, misuse, channel)
    power_on_ns = SETTLED_NS if settled else 0
    bus = uav.i2c(1)

    accel = ADXL345(clock, rng=component_rng(seed, "adxl345"), misuse=misuse, ideal=ideal)
    accel.connect_input(world.source("specific_force", mount))
    accel.connect_pin("INT1", uav.pin("ADXL_INT1"))
    accel.connect_pin("INT2", uav.pin("ADXL_INT2"))
    bus.attach(accel.i2c_address, accel.i2c_port())
    rig.chips["adxl345"] = accel

    mag = HMC5883L(clock, rng=component_rng(seed, "hmc5883l"), misuse=misuse, ideal=ideal,
                   power_on_ns=power_on_ns)
    mag.connect_input(world.source("magnetic_field", mount))
    mag.connect_pin("DRDY", uav.pin("HMC_DRDY"))
    bus.attach(mag.i2c_address, mag.i2c_port())
    rig.chips["hmc5883l"] = mag

    gyro = L3G4200D(clock, rng=component_rng(seed, "l3g4200d"), misuse=misuse, ideal=ideal,
                    power_on_ns=power_on_ns)
    gyro.connect_input(world.source("angular_rate", mount))
    gyro.connect_pin("INT1", uav.pin("L3G_INT1"))
    gyro.connect_pin("DRDY", uav.pin("L3G_DRDY"))
    bus.attach(gyro.i2c_address, gyro.i2c_port())
    rig.chips["l3g4200d"] = gyro

    for board, name in ((uav, "nrf24l01"), (ground, "nrf24l01_ground")):
        radio = NRF24L01(board.clock, channel, name=name, misuse=misuse,
                         rng=component_rng(seed, name))
        board.spi(0).attach(0, radio.port, mode=0)
        radio.connect_pin("CE", board.pin("NRF_CE"))
        radio.connect_pin("IRQ", board.pin("NRF_IRQ"))
        rig.chips[name] = radio
    return rig
