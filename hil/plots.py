"""PNG figures of a bench run, in the manner of the paper's figures.

matplotlib is used with its non-interactive Agg backend, so plots render on machines without a
display. Each function takes plain arrays and writes one file.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from hil.stats import unwrap_about_mean, wrap_deg

AXES = ("pitch", "roll", "yaw")


def turntable(path: Path, t_s: np.ndarray, truth: Mapping[str, np.ndarray],
              estimate: Mapping[str, np.ndarray], title: str) -> Path:
    """Input and output per axis against time (the paper's Fig. 6)."""
    fig, axes = plt.subplots(3, 1, figsize=(9, 7), sharex=True)
    for ax, name in zip(axes, AXES, strict=True):
        # continuous angles (yaw near 180 deg would jump between +-180 otherwise)
        true_angle = unwrap_about_mean(truth[name])
        shown = true_angle + wrap_deg(np.asarray(estimate[name]) - true_angle)
        ax.plot(t_s, true_angle, label="turntable input", linewidth=1.6)
        ax.plot(t_s, shown, label="attitude output", linewidth=1.0)
        ax.set_ylabel(f"{name} (deg)")
        ax.grid(alpha=0.3)
    axes[0].legend(loc="upper right")
    axes[0].set_title(title)
    axes[-1].set_xlabel("time (s)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def magnetometer_clouds(path: Path, raw: np.ndarray, calibrated: np.ndarray) -> Path:
    """Raw and calibrated magnetometer samples as point clouds (the paper's Fig. 2)."""
    fig = plt.figure(figsize=(10, 5))
    for i, (data, name) in enumerate(((raw, "raw"), (calibrated, "calibrated"))):
        ax = fig.add_subplot(1, 2, i + 1, projection="3d")
        ax.scatter(data[:, 0], data[:, 1], data[:, 2], s=2, alpha=0.5)
        ax.set_title(f"magnetometer, {name}")
        ax.set_xlabel("x")
        ax.set_ylabel("y")
        ax.set_zlabel("z")
        lim = np.max(np.abs(data)) * 1.05
        ax.set_xlim(-lim, lim)
        ax.set_ylim(-lim, lim)
        ax.set_zlim(-lim, lim)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def histograms(path: Path, runs: Mapping[str, Mapping[str, np.ndarray]]) -> Path:
    """Histograms of each angle about its mean, one row per run (static, vibration)."""
    fig, axes = plt.subplots(len(runs), 3, figsize=(11, 3.2 * len(runs)), squeeze=False)
    for row, (run, angles) in enumerate(runs.items()):
        for col, name in enumerate(AXES):
            a = np.asarray(angles[name])
            ax = axes[row][col]
            ax.hist(a - a.mean(), bins=60)
            ax.set_title(f"{run} {name}: std {a.std():.3f} deg")
            ax.set_xlabel("deviation from mean (deg)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def frame_budget(path: Path, items: Sequence[tuple[str, float]], period_ms: float) -> Path:
    """The frame budget as one stacked bar against the frame period."""
    fig, ax = plt.subplots(figsize=(10, 2.8))
    left = 0.0
    for name, ms in items:
        ax.barh(0, ms, left=left, label=f"{name} {ms:.2f} ms")
        left += ms
    ax.axvline(period_ms, color="black", linestyle="--", label=f"period {period_ms:g} ms")
    ax.set_yticks([])
    ax.set_xlabel("time within the frame (ms)")
    ax.set_xlim(0, max(period_ms, left) * 1.05)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.35), ncol=3, fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
