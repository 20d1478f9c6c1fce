"""The bench's report: ``report.json``, CSV time series, PNG plots and the printed summary.

Everything that depends on the host (wall time, machine, versions) lives under the top-level
``host`` key only, so two runs with the same scenario and seed give identical reports apart
from it.
"""

from __future__ import annotations

import csv
import json
import platform
import sys
from pathlib import Path
from typing import Any

import numpy as np

from hil import plots, stats
from hil.bench import AXES, BenchResult, PhaseResult
from hil.paper import PAPER


def phase_by_name(result: BenchResult, name: str) -> PhaseResult | None:
    return next((p for p in result.phases if p.spec.name == name), None)


def _angles(phase: PhaseResult) -> dict[str, Any]:
    est = phase.kept(phase.estimate)
    out: dict[str, Any] = {axis: stats.angle_stats(est[axis]) for axis in AXES}
    tru = phase.kept(phase.truth)
    out["error_vs_truth"] = {axis: _error(phase, est[axis], tru[axis]) for axis in AXES}
    out["samples"] = int(len(est["pitch"]))
    return out


def _error(phase: PhaseResult, estimate: np.ndarray, truth: np.ndarray) -> dict[str, float]:
    """Error against truth; a lag only where the truth moves (turntable, trajectory)."""
    error = stats.tracking_error(estimate, truth, 1.0 / _rate(phase))
    if phase.spec.kind in ("static", "vibration"):
        del error["lag_ms"]
    return error


def _rate(phase: PhaseResult) -> float:
    t = phase.t_s
    return (len(t) - 1) / (t[-1] - t[0]) if len(t) > 1 and t[-1] > t[0] else 100.0


def _turntable(result: BenchResult) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for phase in result.phases:
        if phase.spec.kind != "turntable":
            continue
        est, tru = phase.kept(phase.estimate), phase.kept(phase.truth)
        period = 1.0 / _rate(phase)
        axes = phase.spec.axes
        tracking = {axis: stats.tracking_error(est[axis], tru[axis], period) for axis in AXES}
        for axis in AXES:  # an axis the table holds still has an error but no lag
            if axis not in axes:
                del tracking[axis]["lag_ms"]
        out[phase.spec.name] = {"axes": list(axes), **tracking}
        if len(axes) == 1:  # the paper ran each axis alone: that run gives the axis's figure
            out.setdefault(axes[0], tracking[axes[0]])
    for axis in AXES:  # no single-axis run: take the all-axes run
        if axis not in out:
            for value in list(out.values()):
                if isinstance(value, dict) and axis in value.get("axes", []):
                    out[axis] = value[axis]
                    break
    return out


def build_report(result: BenchResult) -> dict[str, Any]:
    scenario = result.scenario
    report: dict[str, Any] = {"seed": scenario.seed, "description": scenario.description,
                              "profile": result.timing.get("profile")}
    for name in ("static", "vibration"):
        phase = next((p for p in result.phases if p.spec.kind == name), None)
        if phase is not None:
            report[name] = _angles(phase)
    report["turntable"] = _turntable(result)
    report["phases"] = {p.spec.name: {"kind": p.spec.kind, "frames": int(len(p.t_s)),
                                      "error_vs_truth": {a: _error(p, p.kept(p.estimate)[a],
                                                                   p.kept(p.truth)[a])
                                                         for a in AXES}}
                        for p in result.phases}
    report["timing"] = result.timing
    report["accounting"] = result.accounting
    report["faults"] = result.faults
    report["radio"] = [r.as_dict() for r in result.radio]
    if result.calibration is not None:
        report["calibration"] = result.calibration.report
    report["chips"] = result.chips
    report["paper"] = {"static": PAPER["static"], "vibration": PAPER["vibration"],
                       "acquisition_ms": PAPER["acquisition_ms"],
                       "fusion_ms": PAPER["fusion_ms"],
                       "radio_loss": {str(k): v for k, v in PAPER["radio_loss"].items()}}
    return _plain(report)


def host_info(wall_s: float) -> dict[str, Any]:
    import numpy
    return {"wall_s": wall_s, "machine": platform.machine(), "system": platform.system(),
            "python": sys.version.split()[0], "numpy": numpy.__version__}


def _plain(value: Any) -> Any:
    """JSON-able: numpy scalars to floats, tuples to lists, dict keys to strings."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_plain(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, bytes):
        return value.hex()
    return value


def write_outputs(result: BenchResult, report: dict[str, Any], out: Path) -> list[Path]:
    """report.json, one CSV per phase, and the PNG plots, into ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    written = [out / "report.json"]
    (out / "report.json").write_text(json.dumps(report, indent=2, sort_keys=True) + "\n")
    for phase in result.phases:
        path = out / f"{phase.spec.name}.csv"
        with path.open("w", newline="") as handle:
            writer = csv.writer(handle)
            writer.writerow(["t_s", *(f"{a}_deg" for a in AXES),
                             *(f"truth_{a}_deg" for a in AXES)])
            for i in range(len(phase.t_s)):
                writer.writerow([f"{phase.t_s[i]:.6f}",
                                 *(f"{phase.estimate[a][i]:.4f}" for a in AXES),
                                 *(f"{phase.truth[a][i]:.4f}" for a in AXES)])
        written.append(path)
    for phase in result.phases:
        if phase.spec.kind == "turntable":
            kept_t = phase.t_s[phase.settle_frames:]
            written.append(plots.turntable(out / f"{phase.spec.name}.png", kept_t,
                                           phase.kept(phase.truth), phase.kept(phase.estimate),
                                           f"{phase.spec.name}: input vs output"))
    runs = {p.spec.name: p.kept(p.estimate) for p in result.phases
            if p.spec.kind in ("static", "vibration")}
    if runs:
        written.append(plots.histograms(out / "histograms.png", runs))
    cal = result.calibration
    if cal is not None and len(cal.mag_raw):
        calibrated = np.array([cal.calibration.mag.apply(m) for m in cal.mag_raw])
        written.append(plots.magnetometer_clouds(out / "magnetometer.png", cal.mag_raw,
                                                 calibrated))
    t = result.timing
    if t:
        items = [("acquisition", t["acquisition_ms"]), ("fusion", t["fusion_ms"]),
                 ("radio", t["radio_ms"])]
        written.append(plots.frame_budget(out / "frame_budget.png", items, t["frame_period_ms"]))
    return written


def summary(report: dict[str, Any], wall_s: float) -> str:
    """The printed summary, the paper's figures beside ours."""
    lines = [f"uav-hil bench  seed {report['seed']}  profile {report.get('profile')}", ""]
    lines.append("Table 1 (deg)          ours std  paper std   ours mean  paper mean")
    for run in ("static", "vibration"):
        if run not in report:
            continue
        for axis in AXES:
            ours = report[run][axis]
            paper_std, paper_mean = PAPER[run][axis]
            lines.append(f"  {run:9s} {axis:5s}    {ours['std_deg']:8.3f}  {paper_std:9.3f}"
                         f"   {ours['mean_deg']:9.3f}  {paper_mean:10.3f}")
    turn = report.get("turntable", {})
    if any(axis in turn for axis in AXES):
        lines += ["", "Turntable tracking     RMS err   max err    lag"]
        for axis in AXES:
            if axis in turn:
                v = turn[axis]
                lines.append(f"  {axis:5s}               {v['rms_error_deg']:6.2f} deg "
                             f"{v['max_error_deg']:6.2f} deg {v['lag_ms']:6.1f} ms")
    t = report.get("timing") or {}
    if t:
        lines += ["", "Timing (virtual MCU)   ours      paper",
                  f"  acquisition + mean   {t['acquisition_ms']:6.2f} ms  "
                  f"{PAPER['acquisition_ms']:5.2f} ms",
                  f"  attitude solution    {t['fusion_ms']:6.3f} ms  {PAPER['fusion_ms']:5.2f} ms",
                  f"  radio                {t['radio_ms']:6.2f} ms",
                  f"  frame busy / period  {t['frame_busy_ms']:6.2f} / {t['frame_period_ms']:g} ms"
                  f"  (slack {t['slack_ms']:.2f} ms, overruns {t['overruns']})",
                  f"  frame rate           {t['frame_rate_hz']:6.1f} Hz   "
                  f"{PAPER['frame_rate_hz']:5.1f} Hz"]
    radio = report.get("radio") or []
    if radio:
        lines += ["", "Radio loss (250 kbps)  ours               paper"]
        for r in radio:
            paper = PAPER["radio_loss"].get(r["distance_m"])
            lo, hi = r["loss_ci95"]
            ref = f"< {paper * 100:.1f} %" if paper is not None else "-"
            lines.append(f"  {r['distance_m']:5.0f} m  {r['loss'] * 100:5.2f} % "
                         f"[{lo * 100:.2f}, {hi * 100:.2f}] of {r['sent']}   {ref}")
    acc = report.get("accounting") or {}
    if acc:
        lines += ["", f"Frames {acc['frames']}: delivered {acc['delivered']}, lost on air "
                      f"{acc['lost_on_air']}, lost on UART {acc['lost_on_uart']}, not sent "
                      f"{acc['not_transmitted']}; "
                      f"with fault flags {acc['frames_with_fault_flags']}"]
    faults = report.get("faults") or []
    if faults:
        lines.append("Faults injected: " + ", ".join(
            f"{f.get('name', f.get('kind'))} x{f.get('injected', 0)}" for f in faults))
    lines += ["", f"Wall time {wall_s:.1f} s"]
    return "\n".join(lines)
