"""``uavhil run``: the paper's whole bench (or a scenario file), printed beside the paper."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from hil.bench import Bench
from hil.can_options import add_can_arguments, open_can_output
from hil.faults import validate_fault
from hil.report import build_report, host_info, summary, write_outputs
from hil.scenario import load_scenario, paper_bench


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--seed", type=int, default=None,
                        help="rig seed (default: the scenario's, 0 for the paper's bench)")
    parser.add_argument("--quick", action="store_true",
                        help="a short version of everything (seconds)")
    parser.add_argument("--scenario", metavar="FILE", help="a TOML scenario (docs/scenarios.md)")
    parser.add_argument("--out", metavar="DIR", default="uavhil-out",
                        help="where report.json, CSV and PNG files go (default: uavhil-out)")
    parser.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    add_can_arguments(parser)


class ProgressLine:
    """One progress line on stderr, rewritten in place on a terminal."""

    def __init__(self, stream=None) -> None:
        self.stream = stream or sys.stderr  # looked up now: sys.stderr may have been replaced
        self.tty = self.stream.isatty()
        self.last = ("", -1)
        self.start = time.perf_counter()

    def __call__(self, label: str, fraction: float) -> None:
        step = int(fraction * 10)
        if (label, step) == self.last:
            return
        self.last = (label, step)
        elapsed = time.perf_counter() - self.start
        text = f"[{elapsed:5.1f} s] {label:18s} {'#' * step:10s} {fraction * 100:3.0f} %"
        if self.tty:
            self.stream.write("\r" + text)
            if fraction >= 1.0:
                self.stream.write("\n")
        elif fraction >= 1.0 or step in (0, 5):
            self.stream.write(text + "\n")
        self.stream.flush()


def main(args: argparse.Namespace) -> int:
    if args.scenario:
        scenario = load_scenario(args.scenario, fault_schema=validate_fault)
        if args.seed is not None:
            scenario = scenario.with_seed(args.seed)
    else:
        scenario = paper_bench(quick=args.quick, seed=args.seed or 0)
    start = time.perf_counter()
    bench = Bench(scenario, ProgressLine())
    can_out = open_can_output(args)
    try:
        if can_out is not None:
            bench.chain.attach_can(can_out)
        result = bench.run()
    finally:
        if can_out is not None:
            can_out.close()
    report = build_report(result)
    wall = time.perf_counter() - start
    report["host"] = host_info(wall)
    out = Path(args.out)
    if args.no_plots:
        out.mkdir(parents=True, exist_ok=True)
        import json
        (out / "report.json").write_text(json.dumps(report, indent=2, sort_keys=True) + "\n")
    else:
        write_outputs(result, report, out)
    print(summary(report, wall))
    print(f"\nreport: {out / 'report.json'}")
    return 0
