"""``uavhil wiring``: the paper rig's boards, buses, devices and pins."""

from __future__ import annotations

import argparse

from emulator.rigs import paper_rig


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--seed", type=int, default=0, help="rig seed (default 0)")


def _part(device: object) -> str:
    chip = getattr(device, "chip", device)
    return getattr(chip, "part", type(chip).__name__)


def main(args: argparse.Namespace) -> int:
    rig = paper_rig(seed=args.seed)
    for board in (rig.uav, rig.ground):
        print(f"{board.name}:")
        for number, bus in board.i2c_buses.items():
            devices = ", ".join(f"0x{a:02X} {_part(d)}" for a, d in
                                sorted(bus.devices.items())) or "no devices"
            print(f"  i2c{number} ({bus.timing.name}): {devices}")
        for number, bus in board.spi_buses.items():
            devices = ", ".join(f"CS{cs} {_part(d)}" for cs, d in bus.devices.items())
            print(f"  spi{number} ({bus.hz / 1e6:g} MHz): {devices or 'no devices'}")
        for number, uart in board.uarts.items():
            print(f"  uart{number}: {uart.format}")
        for name, pin in sorted(board.pins.items()):
            print(f"  pin {name}: {pin.direction}")
    return 0
