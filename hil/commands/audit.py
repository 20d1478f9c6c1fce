"""``uavhil audit``: the per-frame budget measured from a run of the whole chain.

Builds the chain for a timing profile and its what-ifs, runs frames with every log on
(:mod:`hil.audit`) and prints what each part of a frame took -- each bus transaction, the mean
filter, calibration, fusion, the section 3.3 attitude, the radio's SPI traffic, time on air and
wait for TX_DS, the ground station's UART frame -- with its share of the frame, the slack,
overruns and the sampling skew, beside the analytic figures and where they differ.
``--json FILE`` writes the same as JSON.
"""

from __future__ import annotations

import argparse
import json
from typing import TextIO

from drivers.nrf24l01 import T_STBY2A_US
from emulator.errors import ConfigError
from emulator.mcu import CORES
from hil.audit import (
    DEFAULT_FRAMES,
    FLOAT_CHOICES,
    MAX_FRAMES,
    MAX_MEAN_SAMPLES,
    MAX_RETRIES,
    PAPER_ACQUISITION_MS,
    PAPER_ATTITUDE_MS,
    PAPER_DISTANCE_M,
    PAPER_RATE_HZ,
    Audit,
    AuditOptions,
    run_audit,
)
from hil.profiles import I2C_CHOICES, PROFILES, SENSORS

SHOWN_MS = 0.0005  # smaller remainders are the clocks' rounding


def add_arguments(parser: argparse.ArgumentParser) -> None:
    # Values are parsed here, not by argparse, so a bad one ends in the one-line ConfigError.
    parser.add_argument("--profile", default="paper",
                        help=f"timing profile: {', '.join(PROFILES)} (default paper)")
    parser.add_argument("--i2c", help=f"IIC master: {', '.join(I2C_CHOICES)}")
    parser.add_argument("--cpu", help=f"MCU: {', '.join(CORES)}")
    parser.add_argument("--mean-samples", metavar="N",
                        help=f"samples per sensor of the mean filter (1-{MAX_MEAN_SAMPLES})")
    parser.add_argument("--float", dest="float_precision",
                        help=f"arithmetic of the fusion code: {', '.join(FLOAT_CHOICES)}")
    parser.add_argument("--retries", metavar="N",
                        help=f"radio auto-ACK with N auto-retransmits (0-{MAX_RETRIES}); "
                             "default: the paper's link without ACK")
    parser.add_argument("--distance", metavar="M",
                        help=f"radio distance in metres (default {PAPER_DISTANCE_M:g})")
    parser.add_argument("--lines", action="store_true",
                        help="run the soft IIC at line level (SCL/SDA decoded) instead of "
                             "transactions")
    parser.add_argument("--frames", metavar="N",
                        help=f"frames to run (1-{MAX_FRAMES}, default {DEFAULT_FRAMES})")
    parser.add_argument("--seed", metavar="N", help="rig seed (default 0)")
    parser.add_argument("--json", metavar="FILE", help="also write the budget as JSON")


def _integer(option: str, text: str | None, default: int | None, allowed: str) -> int | None:
    if text is None:
        return default
    try:
        return int(text)
    except ValueError:
        raise ConfigError(option, text, allowed) from None


def _distance(option: str, text: str | None, default: float) -> float:
    if text is None:
        return default
    try:
        return float(text)
    except ValueError:
        raise ConfigError(option, text, "a distance from 1 to 100000 m") from None


def options_from(args: argparse.Namespace) -> AuditOptions:
    return AuditOptions(
        profile=args.profile, i2c=args.i2c, cpu=args.cpu,
        mean_samples=_integer("--mean-samples", args.mean_samples, None,
                              f"an integer from 1 to {MAX_MEAN_SAMPLES}"),
        float_precision=args.float_precision,
        retries=_integer("--retries", args.retries, None, f"an integer from 0 to {MAX_RETRIES}"),
        seed=_integer("--seed", args.seed, 0, "an integer >= 0"),
        frames=_integer("--frames", args.frames, DEFAULT_FRAMES,
                        f"an integer from 1 to {MAX_FRAMES}"),
        distance_m=_distance("--distance", args.distance, PAPER_DISTANCE_M), lines=args.lines)


def _pct(value: float, reference: float) -> str:
    return f"{(value / reference - 1) * 100:+.1f} %"


def _radio_lines(a: Audit) -> list[tuple[int, str, float | None, str]]:
    r = a.radio
    rows: list[tuple[int, str, float | None, str]] = [
        (1, f"radio ({'auto-ACK, ' + str(r.retries) + ' retries' if r.auto_ack else 'no ACK'}"
            f", {r.attempts:.3f} packets per frame)", r.radio_ms, f"{r.analytic_ms:.3f}"),
        (2, f"SPI: {r.spi_frames:g} frames, {r.spi_bytes:g} bytes", r.spi_ms, ""),
        (2, f"wait for TX_DS, CE to IRQ: settling {r.settle_ms:.3f} + {r.on_air_ms:.3f} on "
            "air per packet" + (f" + ACK {r.ack_ms:.3f}" if r.ack_ms is not None else ""),
         r.tx_ds_wait_ms, ""),
        (2, "IRQ to the STATUS read that sees it", r.notice_ms, ""),
    ]
    rest = r.radio_ms - r.spi_ms - r.tx_ds_wait_ms - r.notice_ms
    if abs(rest) >= SHOWN_MS:
        rows.append((2, "other (between SPI frames, before the CE pulse)", rest, ""))
    return rows


def budget_rows(a: Audit) -> list[tuple[int, str, float | None, str]]:
    """(indent, item, measured ms or None, analytic figure) for each line of the budget."""
    p = a.predicted
    low, high = a.transactions_per_frame
    count = f"{low}" if low == high else f"{low}-{high}"
    rows: list[tuple[int, str, float | None, str]] = [
        (1, "acquisition + mean filter", a.acquisition_ms, f"{p.acquisition_ms:.3f}"),
        (2, f"bus: {count} transactions per frame (frame {a.representative_frame} shown)",
         a.bus_ms, ""),
    ]
    rows.extend((3, g.label, g.total_ms, f"{g.analytic_each_ms:.3f} each")
                for g in a.transactions)
    mean = a.routine("mean_filter")
    if mean is not None:
        rows.append((2, f"{mean.label}: {mean.calls_per_frame:g} x {mean.each_ms:.4f} ms",
                     mean.per_frame_ms, f"{mean.modelled_each_ms * mean.calls_per_frame:.3f}"))
    rows.append((2, "waits between transactions", a.acquisition_wait_ms, ""))
    rows.append((1, "attitude solution", a.fusion_ms, f"{p.fusion_ms:.3f}"))
    for r in a.routines:
        if r.name != "mean_filter":
            rows.append((2, r.label, r.per_frame_ms, f"{r.modelled_each_ms:.3f}"))
    rows.extend(_radio_lines(a))
    rows.append((1, "busy", a.busy_ms, f"{p.busy_ms + a.radio.analytic_ms:.3f}"))
    rows.append((1, "slack", a.slack_ms, f"{p.slack_ms - a.radio.analytic_ms:.3f}"))
    return rows


def format_audit(a: Audit) -> str:
    """The budget as text."""
    p = a.profile
    c = p.compute
    samples = ", ".join(f"{s} {int(p.acquisition.mean_samples[s])}" for s in SENSORS)
    what_ifs = ", ".join(f"--{k} {v}" if v is not True else f"--{k}"
                         for k, v in a.options.what_ifs.items()) or "none"
    link = a.radio
    out = [
        f"uavhil audit: profile {p.name} ({' + '.join(p.hypotheses)}), {a.frames} frames, "
        f"seed {a.options.seed}",
        f"  what-ifs: {what_ifs}",
        f"  IIC: {p.bus.label} ({'line' if a.options.lines else 'transaction'} level)",
        f"  compute: {c.core}, {c.arithmetic} -{c.optimisation}, 1/sqrt {c.inv_sqrt}, "
        f"gradient {c.gradient}",
        f"  mean filter samples: {samples}",
        f"  radio: {'auto-ACK, ' + str(link.retries) + ' retries, ARD ' if link.auto_ack else ''}"
        f"{str(link.retry_delay_us) + ' us, ' if link.auto_ack else 'no ACK, '}"
        f"channel at {a.options.distance_m:g} m",
        "",
        f"Frame budget, measured (frame period {a.frame_period_ms:.3f} ms; means per frame)",
    ]
    rows = budget_rows(a)
    width = max(2 * indent + len(item) for indent, item, _, _ in rows)
    out.append(f"{'':{width}}  {'ms':>8}  {'share':>6}  analytic")
    for indent, item, ms, analytic in rows:
        text = f"{'  ' * indent}{item}"
        value = "" if ms is None else f"{ms:8.3f}"
        share = "" if ms is None else f"{a.share(ms):6.1%}"
        out.append(f"{text:{width}}  {value:>8}  {share:>6}  {analytic}".rstrip())
    r = a.radio
    if r.auto_ack:
        measured = (f"{r.per_retry_measured_ms:.3f} ms measured between attempts"
                    if r.per_retry_measured_ms is not None else "none happened in this run")
        out += [
            "",
            f"Radio retries: {r.retransmits} retransmissions in {a.frames} frames, {r.lost} "
            f"packet(s) lost at MAX_RT",
            f"  each retry: +{r.per_retry_ms:.3f} ms (ARD {r.retry_delay_us / 1000:.3f} + "
            f"settling {T_STBY2A_US / 1000:.3f} + {r.on_air_ms:.3f} on air); {measured}",
            "  radio time of delivered frames by retransmissions: " + (", ".join(
                f"{k}: {v:.3f} ms" for k, v in r.by_retransmits.items()) or "none delivered"),
            "  first try " + (f"{r.first_try_ms:.3f} ms" if r.first_try_ms is not None
                              else "never succeeded") +
            f"; retries add {r.retry_cost_ms:.3f} ms per frame on average; worst case "
            f"(all {r.retries} retries) {r.worst_ms:.3f} ms, leaving "
            f"{a.frame_period_ms - (a.busy_ms - r.radio_ms + r.worst_ms):.3f} ms of the frame",
        ]
    u = a.uart
    acc = a.account
    s = a.skew
    worst = ("" if acc.worst_frame is None else
             f"worst frame {acc.worst_frame}: {acc.worst_busy_ns / 1e6:.3f} ms busy, "
             + (f"{acc.worst_overrun_ns / 1e6:.3f} ms over its period" if acc.overruns
                else f"{a.worst_slack_ms:.3f} ms slack"))
    out += [
        "",
        f"Ground station UART: {u.bytes_per_frame:g}-byte frame x {u.frame_bits:g} bits / "
        f"{u.baud} baud = {u.frame_ms:.3f} ms ({a.share(u.frame_ms):.1%} of its "
        f"{a.frame_period_ms:g} ms frame); {u.forwarded} forwarded, {u.received_by_pc} decoded "
        "by the PC",
        f"Frame loop: {acc.frames} frames, {acc.overruns} overrun(s) ({worst}), "
        f"{acc.missed_ticks} tick(s) missed, "
        + ("rate n/a (one frame)" if a.effective_rate_hz is None
           else f"{a.effective_rate_hz:.2f} Hz") + "; "
        f"{a.overrun_flags_at_pc} telemetry packet(s) at the PC flag an overrun",
        f"Sampling skew (midpoints of the reads): accel->gyro {s.accel_gyro_ms:.3f} ms, "
        f"gyro->mag {s.gyro_mag_ms:.3f} ms, accel->mag {s.accel_mag_ms:.3f} ms "
        f"({s.accel_mag_min_ms:.3f}-{s.accel_mag_max_ms:.3f})",
        f"Against the paper: acquisition + mean filter {a.acquisition_ms:.3f} ms vs "
        f"{PAPER_ACQUISITION_MS:g} ms ({_pct(a.acquisition_ms, PAPER_ACQUISITION_MS)}); "
        f"attitude solution {a.fusion_ms:.3f} ms vs {PAPER_ATTITUDE_MS:g} ms "
        f"({_pct(a.fusion_ms, PAPER_ATTITUDE_MS)}); {1000 / a.frame_period_ms:g} Hz frame "
        f"(paper {PAPER_RATE_HZ:g} Hz): busy {a.busy_ms:.3f} of {a.frame_period_ms:g} ms, "
        + ("no overrun" if not acc.overruns else f"{acc.overruns} overrun(s)"),
        "",
        "Measured against analytic:",
        *(f"  - {d}" for d in a.differences),
    ]
    if a.warnings:
        out += ["Warnings:", *(f"  - {w}" for w in a.warnings)]
    return "\n".join(out)


def _open_json(path: str) -> TextIO:
    try:
        return open(path, "w", encoding="utf-8")
    except OSError as exc:
        raise ConfigError("--json", path, f"a writable file ({exc.strerror})") from None


def main(args: argparse.Namespace) -> int:
    options = options_from(args)
    out = _open_json(args.json) if args.json else None
    try:
        audit = run_audit(options)
        print(format_audit(audit))
        if out is not None:
            json.dump(audit.as_dict(), out, indent=2)
            out.write("\n")
    finally:
        if out is not None:
            out.close()
    return 0

