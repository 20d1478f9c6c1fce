"""``uavhil bench``: how fast the emulator runs here (:mod:`hil.benchmarks`), as a table."""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
import time
from pathlib import Path
from typing import Any

from hil.benchmarks import FULL, MOTIONS, QUICK, measure_all
from hil.profiles import PROFILES
from hil.report import host_info

REALTIME_TARGET = 100.0  # the chain's speed target: 100 simulated seconds per wall second


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--quick", action="store_true",
                        help="fewer frames, samples and repeats (a second or two)")
    parser.add_argument("--json", metavar="FILE", help="also write every figure and the host "
                                                       "information to FILE")
    parser.add_argument("--profile", default="paper", choices=sorted(PROFILES),
                        help="timing profile of the chain and bus figures (default: paper)")
    parser.add_argument("--world", default="turntable", choices=MOTIONS,
                        help="motion of the world while the chain runs (default: turntable)")


def bench_host(wall_s: float) -> dict[str, Any]:
    return {**host_info(wall_s), "cpu_count": os.cpu_count(),
            "processor": platform.processor() or platform.machine(),
            "load_average": list(os.getloadavg()) if hasattr(os, "getloadavg") else None}


def table(figures: dict[str, Any]) -> str:
    chain, fusion, bus, packet = (figures[k] for k in ("chain", "fusion", "bus", "packet"))
    lines = [f"uavhil bench  profile {chain['profile']}, {chain['world']} world, "
             f"medians of {chain['repeats']} repeats", "",
             "Full chain, register level",
             f"  real-time factor     {chain['realtime_factor']:8.1f} x   simulated s per wall s "
             f"(target >= {REALTIME_TARGET:g} x)",
             f"  per CPU second       {chain['realtime_factor_cpu']:8.1f} x   simulated s per "
             "process CPU s",
             f"  one frame            {chain['us_per_frame']:8.0f} us  wall per "
             f"{chain['sim_s'] / chain['frames'] * 1e3:g} ms frame, "
             f"{chain['i2c_transactions_per_frame']:g} IIC transactions",
             f"  run                  {chain['frames']} frames: {chain['sim_s']:.2f} s simulated "
             f"in {chain['wall_s']:.3f} s wall", "",
             "Fusion step, scalar Python, per sample",
             f"  fusion.PaperFilter           {fusion['PaperFilter_us']:8.1f} us",
             f"  fusion.PaperFilterAsPrinted  {fusion['PaperFilterAsPrinted_us']:8.1f} us"]
    madgwick = fusion["ahrs_madgwick_us"]
    if madgwick is None:
        lines.append("  ahrs.filters.Madgwick        (ahrs not installed)")
    else:
        lines.append(f"  ahrs.filters.Madgwick        {madgwick:8.1f} us  "
                     f"({madgwick / fusion['PaperFilter_us']:.1f} x PaperFilter, "
                     f"ahrs {fusion['ahrs_version']})")
    lines += ["", "IIC transaction, 6-byte register read    host      virtual"]
    for part, value in bus.items():
        if isinstance(value, dict):
            lines.append(f"  {part:8s} 0x{value['address']:02X} from 0x{value['register']:02X}"
                         f"              {value['host_us']:6.2f} us  {value['virtual_us']:7.1f} us")
    lines += ["", "Telemetry packet end to end (SPI load, air, receive, UART, decode)",
              f"  per packet           {packet['us_per_packet']:8.1f} us  "
              f"({packet['delivered'] * 100:.1f} % delivered at {packet['distance_m']:g} m)"]
    return "\n".join(lines)


def main(args: argparse.Namespace) -> int:
    start = time.perf_counter()
    figures = measure_all(QUICK if args.quick else FULL, args.profile, args.world,
                          progress=lambda label: print(f"measuring {label} ...", file=sys.stderr,
                                                       flush=True))
    wall = time.perf_counter() - start
    print(table(figures))
    print(f"\nWall time {wall:.1f} s")
    if args.json:
        path = Path(args.json)
        path.parent.mkdir(parents=True, exist_ok=True)
        document = {**figures, "quick": bool(args.quick), "host": bench_host(wall)}
        path.write_text(json.dumps(document, indent=2, sort_keys=True) + "\n")
        print(f"figures: {path}")
    return 0
