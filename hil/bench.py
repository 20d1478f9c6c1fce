"""The paper's bench, end to end: calibrate, run every phase, the radio runs, and the report.

A :class:`Bench` runs one :class:`hil.scenario.Scenario` on the chain of :mod:`hil.chain`:

1. calibration (:mod:`hil.calibrate`) through the firmware's drivers;
2. each phase: the world follows the phase's motion from its own zero while the UAV firmware
   runs frame after frame; for every frame the estimate (the firmware's Euler angles, as the
   PC receives them too) is kept beside the truth at the instant the estimate was produced;
3. the radio runs: at each distance the UAV's radio sends the firmware's telemetry payload
   every frame period with the sensors skipped (only the radio path runs, to go faster); the
   ground station forwards what arrives and the PC counts losses by sequence number;
4. statistics (:mod:`hil.stats`) and the timing summary from the frames' records.

Everything except wall time depends only on the scenario and its seed.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from drivers import telemetry
from emulator import motion
from emulator.faults import FaultRegistry
from emulator.world import Airframe, Hold, Mount
from hil.calibrate import CalibrationRun, calibrate
from hil.chain import Chain, build_chain
from hil.faults import install_faults
from hil.profiles import profile as named_profile
from hil.profiles import what_if
from hil.scenario import PhaseSpec, Scenario

Progress = Callable[[str, float], None]
LINK_SETTLE_US = 20_000.0
FAULT_FLAGS = (telemetry.Status.ACCEL_FAULT | telemetry.Status.GYRO_FAULT
               | telemetry.Status.MAG_FAULT | telemetry.Status.STALE
               | telemetry.Status.BUS_RECOVERED)
AXES = ("pitch", "roll", "yaw")


@dataclass
class PhaseResult:
    """Per-frame arrays of one phase (degrees, seconds from the phase start)."""

    spec: PhaseSpec
    t_s: np.ndarray
    estimate: dict[str, np.ndarray]
    truth: dict[str, np.ndarray]
    settle_frames: int

    def kept(self, series: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        return {k: v[self.settle_frames:] for k, v in series.items()}


RADIO_BATCHES = 20


@dataclass
class RadioResult:
    """One radio run: which packets arrived (by sequence number) and what that gives."""

    distance_m: float
    delivered: np.ndarray  # one flag per packet sent, in order
    corrupt_frames: int

    @property
    def sent(self) -> int:
        return int(len(self.delivered))

    @property
    def received(self) -> int:
        return int(self.delivered.sum())

    @property
    def loss(self) -> float:
        return 1.0 - self.received / self.sent if self.sent else 0.0

    def confidence_interval(self) -> tuple[float, float]:
        """95 % interval of the loss from batch means.

        Losses cluster (a fade lasts longer than a frame, interference comes in bursts), so a
        binomial interval would be too narrow; the spread of the loss over consecutive batches
        of the run carries the clustering (Student t over the batch means).
        """
        lost = 1.0 - self.delivered.astype(float)
        batches = RADIO_BATCHES if self.sent >= 10 * RADIO_BATCHES else max(2, self.sent // 10)
        if self.sent < 2 * batches:
            return 0.0, 1.0
        means = np.array([b.mean() for b in np.array_split(lost, batches)])
        half = _T95[batches - 1] * means.std(ddof=1) / math.sqrt(batches) if batches > 1 else 1.0
        p = self.loss
        return max(0.0, p - half), min(1.0, p + half)

    def as_dict(self) -> dict[str, Any]:
        lo, hi = self.confidence_interval()
        return {"distance_m": self.distance_m, "sent": self.sent, "received": self.received,
                "loss": self.loss, "loss_ci95": [lo, hi],
                "corrupt_uart_frames": self.corrupt_frames}


# Student t 97.5 % quantiles by degrees of freedom (1 .. 30)
_T95 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571, 6: 2.447, 7: 2.365, 8: 2.306,
        9: 2.262, 10: 2.228, 11: 2.201, 12: 2.179, 13: 2.160, 14: 2.145, 15: 2.131, 16: 2.120,
        17: 2.110, 18: 2.101, 19: 2.093, 20: 2.086, 21: 2.080, 22: 2.074, 23: 2.069,
        24: 2.064, 25: 2.060, 26: 2.056, 27: 2.052, 28: 2.048, 29: 2.045, 30: 2.042}


@dataclass
class BenchResult:
    scenario: Scenario
    calibration: CalibrationRun | None
    phases: list[PhaseResult] = field(default_factory=list)
    radio: list[RadioResult] = field(default_factory=list)
    timing: dict[str, Any] = field(default_factory=dict)
    chips: dict[str, Any] = field(default_factory=dict)
    accounting: dict[str, Any] = field(default_factory=dict)
    faults: list[dict[str, Any]] = field(default_factory=list)


def scenario_profile(scenario: Scenario):
    """The timing profile a scenario's [rig] table selects, with its what-ifs."""
    rig = scenario.rig
    base = named_profile(rig["profile"])
    return what_if(base, i2c=None if rig["i2c"] == "profile" else rig["i2c"],
                   cpu=None if rig["cpu"] == base.compute.core else rig["cpu"],
                   mean_samples=rig["mean_samples"] or None)


def phase_motion(spec: PhaseSpec, seed: int, source_dir: str | None = None):
    """The world motion of one phase."""
    if spec.kind == "static":
        return motion.static(spec.pitch_deg, spec.roll_deg, spec.yaw_deg)
    if spec.kind == "vibration":
        return motion.MicroVibration(
            base=(spec.pitch_deg, spec.roll_deg, spec.yaw_deg),
            burst_rate_hz=spec.burst_rate_hz, burst_s=spec.burst_s,
            frequency_hz=spec.vibration_hz, accel_mps2=spec.vibration_accel_mps2,
            jitter_deg=spec.vibration_jitter_deg, seed=seed)
    if spec.kind == "turntable":
        return motion.turntable(spec.axes)
    from pathlib import Path
    path = Path(spec.csv)
    if source_dir and not path.is_absolute():
        path = Path(source_dir) / path
    return motion.RecordedTrajectory(path)


class Bench:
    """Runs a scenario; ``progress(label, fraction)`` is called as it goes."""

    def __init__(self, scenario: Scenario, progress: Progress | None = None) -> None:
        self.scenario = scenario
        self.progress = progress or (lambda label, fraction: None)
        rig = scenario.rig
        self.frame_rate_hz = rig["frame_rate_hz"]
        self.profile = scenario_profile(scenario)
        self.chain: Chain = build_chain(
            scenario.seed, self.profile, frame_rate_hz=self.frame_rate_hz,
            mount=Mount.misaligned(*rig["misalignment_deg"]) if any(rig["misalignment_deg"])
            else None,
            airframe=Airframe(hard_iron_gauss=tuple(rig["hard_iron_gauss"])))
        self.faults = FaultRegistry()

    # -- the parts ------------------------------------------------------------------------------
    def run_phase(self, spec: PhaseSpec) -> PhaseResult:
        chain = self.chain
        world = chain.rig.world
        phase = phase_motion(spec, self.scenario.seed, _source_dir(self.scenario))
        if spec.prepare_s > 0:  # the table moves to the start and rests while the filter settles
            world.set_motion(Hold(phase.state(0.0).attitude))
            for i in range(round(spec.prepare_s * self.frame_rate_hz)):
                self._records.append(chain.frame())
                if i % 50 == 0:
                    self.progress(f"{spec.name} (prepare)", 0.0)
        world.set_motion(phase, local_time=True)
        origin_ns = chain.rig.clock.now_ns
        frames = spec.frames(self.frame_rate_hz)
        t = np.empty(frames)
        est = {a: np.empty(frames) for a in AXES}
        tru = {a: np.empty(frames) for a in AXES}
        step = max(1, frames // 50)
        records = self._records
        for i in range(frames):
            record = chain.frame()
            records.append(record)
            t_est = record.timing.start_ns + record.acquisition_ns + record.fusion_ns
            truth = world.euler_deg(t_est)
            t[i] = (t_est - origin_ns) / 1e9
            for k, axis in enumerate(AXES):
                est[axis][i] = record.euler_deg[k]
                tru[axis][i] = truth[k]
            if i % step == 0:
                self.progress(spec.name, i / frames)
        self.progress(spec.name, 1.0)
        settle = min(frames - 1, round(spec.settle_s * self.frame_rate_hz))
        return PhaseResult(spec, t, est, tru, settle)

    def run_radio(self, distance_m: float, packets: int) -> RadioResult:
        """Telemetry packets at the frame rate with the sensors skipped (the radio path only)."""
        chain = self.chain
        chain.rig.channel.distance_m = distance_m
        chain.drain_pc()
        tracker = chain.monitor
        before = len(chain.received)
        corrupt_before = tracker.decoder.corrupt
        uav = chain.uav
        mcu = chain.mcu
        period_ns = uav.settings.frame_period_ns
        radio = uav.radio
        step = max(1, packets // 50)
        label = f"radio {distance_m:g} m"
        seq = seq0 = uav.seq
        for i in range(packets):
            start = mcu.monotonic_ns()
            radio.send(telemetry.pack_telemetry(seq, 0.0, 0.0, 0.0, 0))
            seq = (seq + 1) % telemetry.SEQ_MODULUS
            chain.drain_pc()
            spent = mcu.monotonic_ns() - start
            if spent < period_ns:
                mcu.delay_us((period_ns - spent) / 1000)
            if i % step == 0:
                self.progress(label, i / packets)
        mcu.delay_us(LINK_SETTLE_US)  # let the last frames reach the PC
        chain.drain_pc()
        uav.seq = seq
        self.progress(label, 1.0)
        first = seq0
        delivered = np.zeros(packets, dtype=bool)
        for item in chain.received[before:]:
            index = (item.seq - first) % telemetry.SEQ_MODULUS
            if index < packets:
                delivered[index] = True
        return RadioResult(distance_m, delivered, tracker.decoder.corrupt - corrupt_before)

    # -- the whole bench ------------------------------------------------------------------------
    def run(self) -> BenchResult:
        self._records = []
        scenario = self.scenario
        self.progress("calibration", 0.0)
        cal_settings = scenario.calibration
        calibration = None
        if cal_settings["accel"] or cal_settings["gyro"] or cal_settings["mag"]:
            calibration = calibrate(self.chain, cal_settings)
            self.chain.uav.scheduler.start()  # the frame loop starts (again) after calibrating
        self.progress("calibration", 1.0)
        result = BenchResult(scenario, calibration)
        self._records = []
        # fault times count from the first phase (after calibration, as a test flight starts)
        self.faults = install_faults(self.chain.rig, scenario.faults, scenario.seed,
                                     origin_s=self.chain.rig.clock.now_ns / 1e9)
        for spec in scenario.phases:
            result.phases.append(self.run_phase(spec))
        result.timing = self.timing_summary()
        result.accounting = self.frame_accounting()
        for distance in scenario.distances_m:
            result.radio.append(self.run_radio(distance, scenario.radio["packets"]))
        result.chips = {name: chip.describe() for name, chip in self.chain.rig.chips.items()
                        if hasattr(chip, "describe")}
        result.faults = self.faults.summary()
        return result

    def frame_accounting(self) -> dict[str, Any]:
        """Where every frame of the phases went: delivered, or lost, and where and why."""
        chain = self.chain
        chain.mcu.delay_us(LINK_SETTLE_US)  # the last frames reach the PC
        chain.drain_pc()
        uav = chain.uav
        sent = len(self._records)
        not_sent = uav.faults.tx_failed
        at_ground = chain.ground.counters.received
        forwarded = chain.ground.counters.forwarded
        delivered = len(chain.received)
        decoder = chain.monitor.decoder
        faults = uav.faults
        return {
            "frames": sent,
            "delivered": delivered,
            "not_transmitted": not_sent,
            "lost_on_air": sent - not_sent - at_ground,
            "lost_on_uart": forwarded - delivered,
            "uart_frames_failing_crc": decoder.corrupt,
            "uart_bytes_skipped": decoder.skipped_bytes,
            "ground_received": at_ground,
            "frames_with_fault_flags": sum(1 for r in self._records if r.status & FAULT_FLAGS),
            "firmware": {"read_errors": faults.read_errors, "bus_recoveries": faults.recoveries,
                         "implausible": faults.implausible, "stale": faults.stale,
                         "saturated_frames": faults.saturated,
                         "frames_without": faults.frames_without,
                         "tx_failed": faults.tx_failed},
        }

    def timing_summary(self) -> dict[str, Any]:
        records = self._records
        if not records:
            return {}
        acq = np.array([r.acquisition_ns for r in records]) / 1e6
        fus = np.array([r.fusion_ns for r in records]) / 1e6
        radio = np.array([r.radio_ns for r in records]) / 1e6
        busy = np.array([r.timing.busy_ns for r in records]) / 1e6
        starts = np.array([r.timing.start_ns for r in records])
        skew = np.array([r.read_times_ns[2] - r.read_times_ns[0] for r in records]) / 1e6
        periods = np.diff(starts) / 1e9
        scheduler = self.chain.uav.scheduler
        acq_plan = self.chain.uav.settings.acquisition
        return {
            "profile": self.profile.name,
            "acquisition_ms": float(acq.mean()),
            "fusion_ms": float(fus.mean()),
            "radio_ms": float(radio.mean()),
            "frame_busy_ms": float(busy.mean()),
            "frame_busy_max_ms": float(busy.max()),
            "frame_period_ms": 1e3 / self.frame_rate_hz,
            "frame_rate_hz": float(1.0 / periods.mean()) if len(periods) else 0.0,
            "slack_ms": float(1e3 / self.frame_rate_hz - busy.mean()),
            "overruns": int(scheduler.overruns),
            "missed_ticks": int(scheduler.missed_ticks),
            "frames": len(records),
            "mean_samples": list(acq_plan.mean_samples),
            "sampling_skew_ms": float(skew.mean()),
        }


def _source_dir(scenario: Scenario) -> str | None:
    from pathlib import Path
    src = scenario.source
    return None if src.startswith("<") else str(Path(src).parent)
