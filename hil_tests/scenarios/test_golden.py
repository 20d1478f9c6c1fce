"""Golden results: the key figures of the bench at fixed seeds, compared exactly.

The bench is deterministic, so any difference is a change of behaviour. When a change is
intended, rewrite the files with ``python -m pytest hil_tests/scenarios --update-goldens``
(``-m long`` for the whole paper bench's) and review the printed differences and ``git diff``
before committing them (docs/hil-suite.md).
"""

import pytest

from .budget import AXES

TIMING = ("acquisition_ms", "fusion_ms", "radio_ms", "frame_busy_ms", "frame_busy_max_ms",
          "frame_rate_hz", "overruns", "missed_ticks", "frames", "mean_samples",
          "sampling_skew_ms")
RADIO = ("distance_m", "sent", "received", "loss", "loss_ci95", "corrupt_uart_frames")


def key_figures(report: dict) -> dict:
    """What the golden files pin: Table 1 and the error against truth of the static and
    vibration runs, every turntable figure, the timing budget, the radio runs and the
    calibration coefficients (the chips' drawn parameters and the paper's figures are not
    results and stay out)."""
    figures = {"seed": report["seed"], "profile": report["profile"]}
    for run in ("static", "vibration"):
        figures[run] = {axis: {"std_deg": report[run][axis]["std_deg"],
                               "mean_deg": report[run][axis]["mean_deg"]} for axis in AXES}
        figures[run]["error_vs_truth"] = report[run]["error_vs_truth"]
        figures[run]["samples"] = report[run]["samples"]
    figures["turntable"] = report["turntable"]
    figures["timing"] = {key: report["timing"][key] for key in TIMING}
    figures["radio"] = [{key: run[key] for key in RADIO} for run in report["radio"]]
    figures["calibration"] = report["calibration"]
    return figures


@pytest.mark.parametrize("seed", [0, 1])
def test_quick_bench_matches_its_golden_figures(scenario, golden, seed):
    golden.check(f"quick-bench-seed{seed}", key_figures(scenario.paper(quick=True, seed=seed)
                                                        .report))


@pytest.mark.long
def test_paper_bench_matches_its_golden_figures(full_bench, golden):
    golden.check("paper-bench-seed0", key_figures(full_bench.report))
