"""The ``uavhil`` command.

Every subcommand is a module of :mod:`hil.commands` with ``add_arguments(parser)`` and
``main(args) -> int``; this file only collects them. A user's mistake (a bad option value, a
malformed scenario file) ends in a one-line message on stderr and exit status 2, never a
traceback.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from emulator.errors import ConfigError

COMMANDS = {
    "run": "run the paper's bench (or a scenario) and report beside the paper's figures",
    "audit": "measure a frame's time budget from a run of the whole chain",
    "serve": "run the chain in real time, its ground link on a pty or a serial port",
    "monitor": "decode a ground-link stream (pty, serial port, pyserial URL) and show it live",
    "wiring": "show how the paper rig is wired (boards, buses, devices, pins)",
    "bench": "measure how fast the emulator runs here (chain, fusion, bus, telemetry)",
}


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="uavhil",
        description="Hardware-in-the-loop bench for a small agricultural UAV's attitude system "
                    "(ADXL345, L3G4200D, HMC5883L, nRF24L01+, STM32F103 firmware).")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, help_text in COMMANDS.items():
        module = importlib.import_module(f"hil.commands.{name}")
        command = sub.add_parser(name, help=help_text, description=help_text)
        module.add_arguments(command)
        command.set_defaults(handler=module.main)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "handler", None):
        parser.print_help()
        return 0
    try:
        return int(args.handler(args) or 0)
    except ConfigError as exc:
        print(f"uavhil {args.command}: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"uavhil {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
