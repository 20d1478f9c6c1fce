"""Rigs: complete benches wired as a paper describes them.

:func:`paper_rig` builds the system of Peng et al. (2015): the UAV board with a GY-80 style
sensor set on IIC bus 1 (ADXL345 at 0x53, L3G4200D at 0x69, HMC5883L at 0x1E) and an
nRF24L01+ on SPI bus 0 chip select 0; the ground board with its nRF24L01+ on SPI 0.0 and a UART
to the PC; both on one clock, in one world, joined by one radio channel.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from .board import Board
from .clock import VirtualClock
from .errors import MisuseLog
from .i2c import I2CTiming
from .seeds import check_seed
from .uart import UART, UARTFormat
from .world import Earth, World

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
    channel: object | None = None
    chips: dict[str, object] = field(default_factory=dict)


def _board(name: str, clock: VirtualClock, misuse: MisuseLog, pins: dict[str, str]) -> Board:
    board = Board(name, clock, misuse)
    for pin, direction in pins.items():
        board.add_pin(pin, direction, level=1 if pin.endswith("IRQ") else 0)
    return board


def paper_rig(seed: int = 0, *, i2c_timing: I2CTiming | None = None,
              earth: Earth | None = None, warn_misuse: bool = False) -> Rig:
    """The paper's bench, chips aligned with the body frame (X right, Y forward, Z up)."""
    check_seed(seed)
    clock = VirtualClock()
    misuse = MisuseLog(warn=warn_misuse)
    world = World(clock, earth or Earth())
    uav = _board("uav", clock, misuse, UAV_PINS)
    uav.add_i2c(1, i2c_timing)
    uav.add_spi(0)
    ground = _board("ground", clock, misuse, GROUND_PINS)
    ground.add_spi(0)
    ground_uart = ground.add_uart(1, PAPER_UART)
    pc_port = UART(clock, "pc", PAPER_UART, misuse=misuse)
    ground_uart.connect(pc_port)
    return Rig(seed, clock, world, uav, ground, pc_port, misuse)
