"""The measured frame budget: the whole chain run with its logs on, accounted part by part.

:func:`run_audit` builds the chain (:func:`hil.chain.build_chain`) for a timing profile with the
audit's what-ifs, turns on what a bench engineer would watch -- the IIC bus log (every
transaction with its bytes, SCL clocks and times), the SPI log, the MCU's routine trace, the
radios' transmissions on the air and the nRF24L01+'s CE and IRQ lines -- runs frames, and
measures every part of a frame from those records:

* acquisition: the bus transactions of a representative frame (identical ones grouped), the mean
  filter's compute, and the time between them (waits);
* the attitude solution: calibration, the fusion step, the section 3.3 attitude when the build
  computes it;
* the radio: its SPI traffic, TX settling, time on air, the wait for TX_DS (CE rising edge to
  IRQ) and how late the firmware sees it; retransmissions and what each one costs;
* the ground station's UART frame (bytes x bits per byte / baud);
* the frame: busy time, slack, overruns with the worst case, and the sampling skew between the
  sensors' reads.

Beside the measured figures it puts the analytic ones -- :func:`hil.profiles.predict` for the
acquisition and the attitude solution, the nRF24L01+ timing rules (nrf24l01.md 3.3, 4.4) for the
radio, byte times for the UART -- and says where they differ.

``python -m hil.audit --table`` prints the tables of docs/timing-model.md from the models'
current output; ``--update docs/timing-model.md`` rewrites them in place.
"""

from __future__ import annotations

import argparse
import bisect
import itertools
import statistics
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

from drivers.acquisition import mean_filter
from drivers.adxl345 import ADXL345Driver
from drivers.hmc5883l import HMC5883LDriver
from drivers.l3g4200d import L3G4200DDriver
from drivers.nrf24l01 import T_STBY2A_US, RadioSettings, time_on_air_us
from drivers.radio_link import PAPER_LINK
from drivers.scheduler import FrameAccount
from drivers.soft_i2c import DELAY_ROUTINE, DelayLoopI2C, DelayUsI2C, MyiicDelays
from drivers.telemetry import FRAME_OVERHEAD, Status
from drivers.uav_firmware import FrameRecord, UAVFirmware
from emulator.clock import VirtualClock
from emulator.errors import ConfigError, check_choice
from emulator.i2c import I2CTiming, I2CTransaction
from emulator.i2c_lines import I2CLines, LineCosts
from emulator.mcu import ARITHMETICS, CORES, MCU
from emulator.radio.air import AirPacket
from emulator.seeds import check_seed
from emulator.soft_i2c import AlientekDelays, transaction_ps
from hil import costs
from hil.chain import Chain, boot_chain, build_chain
from hil.paper import PAPER as PAPER_FIGURES
from hil.profiles import (
    GRADIENTS,
    I2C_CHOICES,
    PAPER,
    PROFILES,
    SENSOR_MAX_SCL_HZ,
    SENSOR_PARTS,
    SENSORS,
    Budget,
    BusConfig,
    ComputeConfig,
    TimingProfile,
    predict,
    profile,
    what_if,
)

DEFAULT_FRAMES = 200
MAX_FRAMES = 100_000
MAX_MEAN_SAMPLES = 100
MAX_RETRIES = 15  # SETUP_RETR.ARC (nrf24l01.md 2.6)
PAPER_DISTANCE_M = 100.0  # the paper's first loss-test distance (paper/NOTES.md section 7)
FLOAT_CHOICES = ("single", "double")

# The paper's reported figures, the targets the audit compares its measurements with
PAPER_ACQUISITION_MS = PAPER_FIGURES["acquisition_ms"]
PAPER_ATTITUDE_MS = PAPER_FIGURES["fusion_ms"]
PAPER_RATE_HZ = PAPER_FIGURES["frame_rate_hz"]

PART_AT = {address: part for part, address, _ in SENSOR_PARTS.values()}
ROUTINE_LABELS = {
    "mean_filter": "mean filter (per sensor)",
    "calibrate": "calibration (eq. 3, 4, 7)",
    "attitude": "fusion step with RK2 and Euler extraction",
    "accel_mag_attitude": "accelerometer/magnetometer attitude (section 3.3)",
}
FUSION_ROUTINES = ("calibrate", "attitude", "accel_mag_attitude")
DIFFERENCE_TOLERANCE = 0.001  # relative: smaller differences are rounding of the clocks
DIFFERENCE_ABSOLUTE_MS = 0.0005


# -- options ----------------------------------------------------------------------------------
def _check_int(option: str, value: object, low: int, high: int) -> None:
    if not isinstance(value, int) or isinstance(value, bool) or not low <= value <= high:
        raise ConfigError(option, value, f"an integer from {low} to {high}")


@dataclass(frozen=True)
class AuditOptions:
    """What to audit: a profile, the what-ifs applied to it, and the run."""

    profile: str = "paper"
    i2c: str | None = None
    cpu: str | None = None
    mean_samples: int | None = None
    float_precision: str | None = None
    retries: int | None = None
    seed: int = 0
    frames: int = DEFAULT_FRAMES
    distance_m: float = PAPER_DISTANCE_M
    lines: bool = False  # soft IIC at line level (the fidelity mode) instead of transactions

    def __post_init__(self) -> None:
        check_choice("--profile", self.profile, tuple(PROFILES))
        if self.i2c is not None:
            check_choice("--i2c", self.i2c, I2C_CHOICES)
        if self.cpu is not None:
            check_choice("--cpu", self.cpu, tuple(CORES))
        if self.float_precision is not None:
            check_choice("--float", self.float_precision, FLOAT_CHOICES)
        if self.mean_samples is not None:
            _check_int("--mean-samples", self.mean_samples, 1, MAX_MEAN_SAMPLES)
        if self.retries is not None:
            _check_int("--retries", self.retries, 0, MAX_RETRIES)
        _check_int("--frames", self.frames, 1, MAX_FRAMES)
        try:
            check_seed(self.seed)
        except ConfigError:
            raise ConfigError("--seed", self.seed, "an integer >= 0") from None
        d = self.distance_m
        if not isinstance(d, int | float) or isinstance(d, bool) or not 1.0 <= d <= 1e5:
            raise ConfigError("--distance", d, "a distance from 1 to 100000 m")
        if self.lines and self.timing_profile().bus.kind == "hardware":
            raise ConfigError("--lines", True, "only with a soft IIC master (this build uses "
                              f"{self.timing_profile().bus.label})")

    @property
    def what_ifs(self) -> dict[str, Any]:
        """The options that change the profile or the link (CLI spelling, as given)."""
        chosen = {"i2c": self.i2c, "cpu": self.cpu, "mean-samples": self.mean_samples,
                  "float": self.float_precision, "retries": self.retries}
        out = {k: v for k, v in chosen.items() if v is not None}
        if self.distance_m != PAPER_DISTANCE_M:
            out["distance"] = self.distance_m
        if self.lines:
            out["lines"] = True
        return out

    def timing_profile(self) -> TimingProfile:
        return what_if(profile(self.profile), i2c=self.i2c, cpu=self.cpu,
                       mean_samples=self.mean_samples, float_precision=self.float_precision)

    def link(self) -> RadioSettings:
        """The paper's link, or auto-acknowledged with ``retries`` retransmissions."""
        return PAPER_LINK if self.retries is None else replace(PAPER_LINK, auto_ack=True,
                                                                  retries=self.retries)


# -- taps on the hardware -----------------------------------------------------------------------
@dataclass(frozen=True)
class AirRecord:
    """One transmission as it went on the air."""

    radio: str
    start_ns: int
    duration_ns: int


class AirLog:
    """A medium between one radio and the channel that records each of its transmissions."""

    def __init__(self, medium: Any, radio: str, records: list[AirRecord]) -> None:
        self.medium = medium
        self.radio = radio
        self.records = records

    def attach(self, radio: Any) -> None:
        self.medium.attach(radio)

    def transmit(self, packet: AirPacket) -> None:
        self.records.append(AirRecord(self.radio, packet.start_ns, packet.duration_ns))
        self.medium.transmit(packet)


class EdgeLog:
    """Times of one pin's edges of one kind."""

    def __init__(self, pin: Any, edge: str) -> None:
        self.times: list[int] = []
        clock = pin.clock
        pin.on_edge(lambda _pin, _level: self.times.append(clock.now_ns), edge)


def _bit_bang_master(bus: BusConfig, lines: I2CLines, mcu: MCU) -> DelayLoopI2C | DelayUsI2C:
    if bus.kind == "gy80":
        return DelayLoopI2C(lines.scl_line, lines.sda_line, mcu, mcu, bus.loop_count)
    delays = None if bus.bit_delay_us is None else \
        MyiicDelays(**asdict(AlientekDelays.bit_delay(bus.bit_delay_us)))
    return DelayUsI2C(lines.scl_line, lines.sda_line, mcu, delays)


def use_line_level(chain: Chain) -> I2CLines:
    """Give the chain's UAV firmware the bit-banged master on two decoded lines (before boot).

    The same chips (their IIC front ends move to the lines), new drivers on the line master,
    the same firmware settings, radio and calibration.
    """
    rig, mcu, old = chain.rig, chain.mcu, chain.uav
    lines = I2CLines(rig.clock, LineCosts.from_mcu(mcu), name="uav.i2c1-lines")
    for address, target in rig.uav.i2c(1).devices.items():
        lines.attach(address, target)
    master = _bit_bang_master(chain.profile.bus, lines, mcu)
    chain.uav = UAVFirmware(
        ADXL345Driver(master, delay=mcu), L3G4200DDriver(master, delay=mcu, clock=mcu),
        HMC5883LDriver(master, delay=mcu, clock=mcu), old.radio, clock=mcu, delay=mcu,
        compute=mcu, settings=old.settings, calibration=old.calibration)
    return lines


# -- what the audit reports ---------------------------------------------------------------------
@dataclass(frozen=True)
class TransactionGroup:
    """Identical bus transactions of one frame (registers may differ)."""

    device: str
    action: str
    registers: tuple[int, ...]
    count: int
    written: int  # bytes the master drives, address bytes included
    read: int
    scl_clocks: int
    each_ms: float
    analytic_each_ms: float

    @property
    def total_ms(self) -> float:
        return self.count * self.each_ms

    @property
    def register_text(self) -> str:
        regs = sorted(set(self.registers))
        if not regs:
            return ""
        if len(regs) == 1:
            return f" from 0x{regs[0]:02X}"
        if regs == list(range(regs[0], regs[-1] + 1)):
            return f" from 0x{regs[0]:02X}-0x{regs[-1]:02X}"
        return " from " + ",".join(f"0x{r:02X}" for r in regs)

    @property
    def label(self) -> str:
        return (f"{self.count} x {self.device} {self.action}{self.register_text}: "
                f"{self.scl_clocks} clocks, {self.each_ms:.3f} ms each")


@dataclass(frozen=True)
class RoutineTime:
    """One compute routine: how often per frame and how long, measured and modelled."""

    name: str
    label: str
    calls_per_frame: float
    each_ms: float
    modelled_each_ms: float

    @property
    def per_frame_ms(self) -> float:
        return self.calls_per_frame * self.each_ms


@dataclass(frozen=True)
class RadioTime:
    """The radio's part of a frame (means per frame; one packet's figures per attempt)."""

    radio_ms: float
    spi_ms: float
    spi_frames: float
    spi_bytes: float
    settle_ms: float  # CE rising edge to the first bit on air (Tstby2a)
    on_air_ms: float  # one packet
    attempts: float  # packets per frame: 1 + retransmissions
    ack_ms: float | None  # one ACK on air (auto-ACK only)
    tx_ds_wait_ms: float  # CE rising edge to IRQ (TX_DS, or MAX_RT)
    notice_ms: float  # IRQ to the firmware's STATUS read that sees it
    auto_ack: bool
    retries: int
    retry_delay_us: int
    retransmits: int  # in the whole run
    lost: int  # MAX_RT in the whole run
    per_retry_ms: float  # ARD + Tstby2a + the measured time on air
    per_retry_measured_ms: float | None  # start-to-start spacing of retransmissions
    first_try_ms: float | None  # radio time of frames sent without retransmission
    by_retransmits: dict[int, float]  # mean radio time of delivered frames by retransmissions
    worst_ms: float  # every retry used
    analytic_ms: float

    @property
    def retry_cost_ms(self) -> float:
        """Radio time per frame spent on retransmissions (mean over the run)."""
        if self.first_try_ms is None:
            return self.radio_ms
        return self.radio_ms - self.first_try_ms


@dataclass(frozen=True)
class UartTime:
    """The ground station's UART frame to the PC."""

    bytes_per_frame: float
    frame_ms: float
    baud: int
    frame_bits: float
    analytic_ms: float
    forwarded: int
    received_by_pc: int


@dataclass(frozen=True)
class SamplingSkew:
    """Time between the sensors' reads within a frame (the midpoints of their reads)."""

    accel_gyro_ms: float
    gyro_mag_ms: float
    accel_mag_ms: float
    accel_mag_min_ms: float
    accel_mag_max_ms: float


@dataclass(frozen=True)
class Audit:
    """The measured frame budget of one run, with the analytic figures beside it."""

    options: AuditOptions
    profile: TimingProfile
    frames: int
    frame_period_ms: float
    acquisition_ms: float
    fusion_ms: float
    radio_ms: float
    busy_ms: float
    busy_max_ms: float
    bus_ms: float
    acquisition_wait_ms: float
    representative_frame: int
    transactions_per_frame: tuple[int, int]
    transactions: tuple[TransactionGroup, ...]
    routines: tuple[RoutineTime, ...]
    radio: RadioTime
    uart: UartTime
    skew: SamplingSkew
    account: FrameAccount
    overrun_flags_at_pc: int
    effective_rate_hz: float | None  # frames per second from first to last start (None: 1 frame)
    predicted: Budget
    differences: tuple[str, ...]
    warnings: tuple[str, ...] = field(default=())

    @property
    def slack_ms(self) -> float:
        return self.frame_period_ms - self.busy_ms

    @property
    def worst_slack_ms(self) -> float:
        return self.frame_period_ms - self.busy_max_ms

    @property
    def mean_filter_ms(self) -> float:
        return sum(r.per_frame_ms for r in self.routines if r.name == "mean_filter")

    @property
    def overruns(self) -> int:
        return self.account.overruns

    def routine(self, name: str) -> RoutineTime | None:
        return next((r for r in self.routines if r.name == name), None)

    def share(self, ms: float) -> float:
        """``ms`` as a fraction of the frame period."""
        return ms / self.frame_period_ms

    def as_dict(self) -> dict[str, Any]:
        """Everything, JSON-ready (times in ms)."""
        p = self.profile
        predicted = self.predicted
        return {
            "profile": p.name,
            "base_profile": self.options.profile,
            "hypotheses": list(p.hypotheses),
            "what_ifs": self.options.what_ifs,
            "bus": p.bus.label,
            "iic_level": "line" if self.options.lines else "transaction",
            "cpu": p.compute.core,
            "arithmetic": p.compute.arithmetic,
            "optimisation": p.compute.optimisation,
            "seed": self.options.seed,
            "frames": self.frames,
            "frame_period_ms": self.frame_period_ms,
            "acquisition_ms": self.acquisition_ms,
            "bus_ms": self.bus_ms,
            "mean_filter_ms": self.mean_filter_ms,
            "acquisition_wait_ms": self.acquisition_wait_ms,
            "fusion_ms": self.fusion_ms,
            "radio_ms": self.radio_ms,
            "uart_ms": self.uart.frame_ms,
            "frame_busy_ms": self.busy_ms,
            "frame_busy_max_ms": self.busy_max_ms,
            "slack_ms": self.slack_ms,
            "worst_slack_ms": self.worst_slack_ms,
            "mean_samples": {s: int(p.acquisition.mean_samples[s]) for s in SENSORS},
            "overruns": self.account.overruns,
            "worst_overrun_ms": self.account.worst_overrun_ns / 1e6,
            "worst_frame": self.account.worst_frame,
            "missed_ticks": self.account.missed_ticks,
            "overrun_flags_at_pc": self.overrun_flags_at_pc,
            "effective_rate_hz": self.effective_rate_hz,
            "representative_frame": self.representative_frame,
            "transactions_per_frame": list(self.transactions_per_frame),
            "transactions": [{**asdict(g), "registers": list(g.registers),
                              "total_ms": g.total_ms, "label": g.label,
                              "share": self.share(g.total_ms)} for g in self.transactions],
            "routines": [{**asdict(r), "per_frame_ms": r.per_frame_ms,
                          "share": self.share(r.per_frame_ms)} for r in self.routines],
            "radio": {**asdict(self.radio), "retry_cost_ms": self.radio.retry_cost_ms,
                      "share": self.share(self.radio_ms)},
            "uart": {**asdict(self.uart), "share_of_ground_frame": self.share(self.uart.frame_ms)},
            "skew_ms": asdict(self.skew),
            "predicted": {"acquisition_ms": predicted.acquisition_ms,
                          "fusion_ms": predicted.fusion_ms, "radio_ms": self.radio.analytic_ms,
                          "uart_ms": self.uart.analytic_ms,
                          "frame_busy_ms": predicted.busy_ms + self.radio.analytic_ms,
                          "slack_ms": predicted.slack_ms - self.radio.analytic_ms,
                          "lines": [{**asdict(line), "total_ns": line.total_ns}
                                    for line in predicted.lines]},
            "paper": {"acquisition_ms": PAPER_ACQUISITION_MS, "fusion_ms": PAPER_ATTITUDE_MS,
                      "rate_hz": PAPER_RATE_HZ},
            "differences": list(self.differences),
            "warnings": list(self.warnings),
        }


# -- measuring --------------------------------------------------------------------------------
def _window(starts: Sequence[int], start: int, end: int) -> slice:
    """Entries whose start lies in [start, end) of a list sorted by start."""
    return slice(bisect.bisect_left(starts, start), bisect.bisect_left(starts, end))


def _mean(values: Sequence[float]) -> float:
    return statistics.fmean(values) if values else 0.0


def _describe(t: I2CTransaction) -> tuple[tuple, str, str, int | None, int, int]:
    """(grouping key, device, action, register, bytes written, bytes read) of a transaction."""
    msgs = t.messages
    address = msgs[0].address
    device = f"{PART_AT.get(address, 'device')} 0x{address:02X}"
    written = sum(1 + (0 if m.read else len(m.data)) for m in msgs)
    read = sum(len(m.data) for m in msgs if m.read)
    shape = tuple((m.address, m.read, len(m.data)) for m in msgs)
    register = None
    if len(msgs) == 2 and not msgs[0].read and len(msgs[0].data) == 1 and msgs[1].read:
        register = msgs[0].data[0]
        action = f"read {read} byte{'s' if read != 1 else ''}"
        key: tuple = (shape,)
    elif len(msgs) == 1 and not msgs[0].read and len(msgs[0].data) >= 2:
        data = msgs[0].data
        action = f"write 0x{data[0]:02X} = " + " ".join(f"0x{b:02X}" for b in data[1:])
        key = (shape, data)
    else:
        action = " + ".join(("read" if m.read else "write") + f" {len(m.data)}"
                            for m in msgs) + " bytes"
        key = (shape,)
    if t.nack:
        action += " (NACK)"
    return (*key, t.scl_clocks, t.nack), device, action, register, written, read


def _group(transactions: Sequence[I2CTransaction], timing: I2CTiming
           ) -> tuple[TransactionGroup, ...]:
    groups: dict[tuple, list] = {}
    for t in transactions:
        key, device, action, register, written, read = _describe(t)
        entry = groups.setdefault(key, [device, action, [], [], written, read, t.scl_clocks,
                                        len(t.messages)])
        if register is not None:
            entry[2].append(register)
        entry[3].append(t.duration_ns)
    out = []
    for device, action, registers, durations, written, read, clocks, segments in \
            groups.values():
        analytic = timing.transaction_ps(segments, written, read) / 1e9
        out.append(TransactionGroup(device, action, tuple(registers), len(durations), written,
                                    read, clocks, _mean(durations) / 1e6, analytic))
    return tuple(out)


def _routines(trace: Sequence[tuple[str, int, int]], frames: int, mcu: MCU
              ) -> tuple[RoutineTime, ...]:
    calls: dict[str, list[int]] = {}
    for name, _start, duration in trace:
        if name != DELAY_ROUTINE:  # the bit-banged bus's delay loop is bus time
            calls.setdefault(name, []).append(duration)
    order = [n for n in ROUTINE_LABELS if n in calls] + \
        sorted(n for n in calls if n not in ROUTINE_LABELS)
    return tuple(RoutineTime(n, ROUTINE_LABELS.get(n, n), len(calls[n]) / frames,
                             _mean(calls[n]) / 1e6, mcu.routine_ns(n) / 1e6) for n in order)


def radio_analytic_ms(link: RadioSettings, spi_hz: int) -> float:
    """One ``send`` by the nRF24L01+ timing rules (nrf24l01.md 3.3, 4.4), first try.

    SPI upload of the command and payload, TX settling (Tstby2a) from the CE rising edge, the
    packet on air (with the 9-bit control field in Enhanced ShockBurst), with auto-ACK the
    turnaround and the ACK on air, then the STATUS read and the flag clear (two bytes each).
    """
    byte_us = 8e6 / spi_hz
    aw = len(link.address)
    t_us = (1 + link.payload_size + 2 + 2) * byte_us + T_STBY2A_US + time_on_air_us(
        aw, link.payload_size, link.crc_bytes, link.data_rate_bps, pcf=link.auto_ack)
    if link.auto_ack:
        t_us += T_STBY2A_US + time_on_air_us(aw, 0, link.crc_bytes, link.data_rate_bps)
    return t_us / 1000


def _radio(records: Sequence[FrameRecord], windows: Sequence[tuple[int, int]],
           spi_log: Sequence[tuple], air: Sequence[AirRecord], ce_rises: Sequence[int],
           irq_falls: Sequence[int], link: RadioSettings, spi_hz: int) -> RadioTime:
    spi_starts = [e[1] for e in spi_log]
    air_uav = [a for a in air if a.radio == "uav"]
    air_starts = [a.start_ns for a in air_uav]
    acks = [a.duration_ns for a in air if a.radio == "ground"]
    spi_ms, spi_frames, spi_bytes, settle, wait, notice, attempts, spacing = \
        [], [], [], [], [], [], [], []
    for start, end in windows:
        frames = spi_log[_window(spi_starts, start, end)]
        spi_ms.append(sum(e[2] - e[1] for e in frames) / 1e6)
        spi_frames.append(len(frames))
        spi_bytes.append(sum(len(e[3]) for e in frames))
        sent = air_uav[_window(air_starts, start, end)]
        attempts.append(len(sent))
        spacing.extend((b.start_ns - a.start_ns) / 1e6
                       for a, b in itertools.pairwise(sent))
        ce = ce_rises[_window(ce_rises, start, end)]
        irq = irq_falls[_window(irq_falls, start, end)]
        if ce and sent:
            settle.append((sent[0].start_ns - ce[0]) / 1e6)
        if ce and irq:
            wait.append((irq[0] - ce[0]) / 1e6)
            seen = next((e[1] for e in frames if e[1] >= irq[0]), None)
            if seen is not None:
                notice.append((seen - irq[0]) / 1e6)
    on_air = _mean([a.duration_ns for a in air_uav]) / 1e6
    per_retry = (link.retry_delay_us + T_STBY2A_US) / 1000 + on_air
    delivered: dict[int, list[float]] = {}
    for r in records:
        if r.tx_ok:
            delivered.setdefault(r.retransmits, []).append(r.radio_ns / 1e6)
    first = delivered.get(0, [])
    lost = [r.radio_ns / 1e6 for r in records if r.tx_ok is False]
    radio_ms = _mean([r.radio_ns / 1e6 for r in records])
    first_try = _mean(first) if first else None
    retries = link.retries if link.auto_ack else 0
    if lost:
        worst = max(lost)
    else:
        worst = (first_try if first_try is not None else radio_ms) + retries * per_retry
    return RadioTime(
        radio_ms, _mean(spi_ms), _mean(spi_frames), _mean(spi_bytes), _mean(settle), on_air,
        _mean(attempts), _mean(acks) / 1e6 if acks else None, _mean(wait), _mean(notice),
        link.auto_ack, retries, link.retry_delay_us,
        sum(r.retransmits for r in records), len(lost), per_retry,
        _mean(spacing) if spacing else None, first_try,
        {k: _mean(v) for k, v in sorted(delivered.items())}, worst,
        radio_analytic_ms(link, spi_hz))


def _skew(records: Sequence[FrameRecord]) -> SamplingSkew:
    ag = [(r.read_times_ns[1] - r.read_times_ns[0]) / 1e6 for r in records]
    gm = [(r.read_times_ns[2] - r.read_times_ns[1]) / 1e6 for r in records]
    am = [(r.read_times_ns[2] - r.read_times_ns[0]) / 1e6 for r in records]
    return SamplingSkew(_mean(ag), _mean(gm), _mean(am), min(am), max(am))


def run_audit(options: AuditOptions | None = None) -> Audit:
    """Run the chain of ``options`` with every log on and measure its frames."""
    options = options or AuditOptions()
    timing_profile = options.timing_profile()
    link = options.link()
    chain = build_chain(options.seed, timing_profile, link=link, distance_m=options.distance_m,
                        boot=not options.lines)
    rig, mcu = chain.rig, chain.mcu
    if options.lines:
        iic: Any = use_line_level(chain)
        boot_chain(chain)
    else:
        iic = rig.uav.i2c(1)
    air: list[AirRecord] = []
    for name, chip in (("uav", rig.chips["nrf24l01"]), ("ground", rig.chips["nrf24l01_ground"])):
        chip.medium = AirLog(chip.medium, name, air)
    ce_rises = EdgeLog(rig.uav.pin("NRF_CE"), "rising").times
    irq_falls = EdgeLog(rig.uav.pin("NRF_IRQ"), "falling").times
    spi = rig.uav.spi(0)
    iic.enable_log()
    spi.enable_log()
    mcu.trace = []
    ground_uart = rig.ground.uart(1)
    uart_bytes0, forwarded0 = ground_uart.bytes_sent, chain.ground.counters.forwarded
    received0 = len(chain.received)
    records = [chain.frame() for _ in range(options.frames)]
    rig.clock.advance(chain.uav.settings.frame_period_ns)  # the last UART frame arrives
    chain.drain_pc()
    return _account(options, chain, records, iic.log, spi, air, ce_rises, irq_falls,
                    ground_uart.bytes_sent - uart_bytes0,
                    chain.ground.counters.forwarded - forwarded0,
                    chain.received[received0:])


def _account(options: AuditOptions, chain: Chain, records: list[FrameRecord],
             iic_log: list[I2CTransaction], spi: Any, air: list[AirRecord],
             ce_rises: list[int], irq_falls: list[int], uart_bytes: int, forwarded: int,
             received: list) -> Audit:
    timing_profile, mcu, link = chain.profile, chain.mcu, chain.uav.settings.radio
    n = len(records)
    period_ns = chain.uav.settings.frame_period_ns
    iic_starts = [t.start_ns for t in iic_log]
    trace = mcu.trace or []
    trace_starts = [e[1] for e in trace]
    per_frame_iic, bus_ms, waits, radio_windows = [], [], [], []
    for r in records:
        start = r.timing.start_ns
        acq_end = start + r.acquisition_ns
        window = iic_log[_window(iic_starts, start, acq_end)]
        per_frame_iic.append(window)
        bus = sum(t.duration_ns for t in window)
        mean_ns = sum(e[2] for e in trace[_window(trace_starts, start, acq_end)]
                      if e[0] == "mean_filter")
        bus_ms.append(bus / 1e6)
        waits.append((r.acquisition_ns - bus - mean_ns) / 1e6)
        radio_start = acq_end + r.fusion_ns
        radio_windows.append((radio_start, radio_start + r.radio_ns))
    busy = [r.timing.busy_ns / 1e6 for r in records]
    rep = sorted(range(n), key=lambda i: (busy[i], i))[n // 2]
    bus_timing = timing_profile.bus.timing(mcu)
    counts = [len(w) for w in per_frame_iic]
    predicted = predict(timing_profile, mean_filter=mean_filter)
    radio = _radio(records, radio_windows, spi.log, air, ce_rises, irq_falls, link, spi.hz)
    fmt = chain.rig.ground.uart(1).format
    per_uart = uart_bytes / forwarded if forwarded else 0.0
    uart = UartTime(per_uart, per_uart * fmt.frame_bits / fmt.baud * 1e3, fmt.baud,
                    fmt.frame_bits, (FRAME_OVERHEAD + link.payload_size) * fmt.frame_bits
                    / fmt.baud * 1e3, forwarded, len(received))
    span = records[-1].timing.start_ns - records[0].timing.start_ns
    audit = Audit(
        options=options, profile=timing_profile, frames=n,
        frame_period_ms=period_ns / 1e6,
        acquisition_ms=_mean([r.acquisition_ns / 1e6 for r in records]),
        fusion_ms=_mean([r.fusion_ns / 1e6 for r in records]),
        radio_ms=radio.radio_ms, busy_ms=_mean(busy), busy_max_ms=max(busy),
        bus_ms=_mean(bus_ms), acquisition_wait_ms=_mean(waits), representative_frame=rep,
        transactions_per_frame=(min(counts), max(counts)),
        transactions=_group(per_frame_iic[rep], bus_timing),
        routines=_routines(trace, n, mcu), radio=radio, uart=uart, skew=_skew(records),
        account=chain.uav.scheduler.report(),
        overrun_flags_at_pc=sum(1 for t in received if t.status & Status.OVERRUN),
        effective_rate_hz=(n - 1) * 1e9 / span if span > 0 else None,
        predicted=predicted, differences=(), warnings=predicted.warnings)
    return _with_differences(audit)


# -- measured against analytic --------------------------------------------------------------------
def _differs(measured: float, analytic: float) -> bool:
    """More apart than the clocks' rounding (relative), and by more than half a microsecond."""
    gap = abs(measured - analytic)
    return gap > DIFFERENCE_ABSOLUTE_MS and gap > DIFFERENCE_TOLERANCE * max(abs(measured),
                                                                             abs(analytic))


def _pct(measured: float, reference: float) -> str:
    return f"{(measured / reference - 1) * 100:+.1f} %" if reference else "n/a"


def _with_differences(audit: Audit) -> Audit:
    """The audit with its list of where measurement and analysis differ, and why."""
    notes: list[str] = []
    p = audit.predicted
    acq = [line for line in p.lines if line.part == "acquisition"]
    predicted_bus = sum(line.total_ns for line in acq if line.scl_clocks) / 1e6
    predicted_count = sum(line.count for line in acq if line.scl_clocks)
    predicted_wait = sum(line.total_ns for line in acq if line.item.startswith("wait")) / 1e6
    low, high = audit.transactions_per_frame
    if (low, high) != (predicted_count, predicted_count):
        notes.append(f"bus: {low}-{high} transactions per frame measured, {predicted_count} "
                     "predicted")
    if _differs(audit.bus_ms, predicted_bus):
        why = (" (the line-level log spans START to STOP condition; the master's code "
               "around them is counted as acquisition wait)" if audit.options.lines else "")
        notes.append(f"bus time: measured {audit.bus_ms:.3f} ms, predicted {predicted_bus:.3f}"
                     f" ms ({_pct(audit.bus_ms, predicted_bus)}){why}")
    if _differs(audit.acquisition_wait_ms, predicted_wait):
        why = ""
        if audit.options.lines:
            why = (" (line level: the master's code before each START and after each STOP "
                   "condition)")
        elif audit.profile.acquisition.mag_wait:
            why = (" (the firmware waits for the HMC5883L from its trigger, so the mean "
                   "filters of the sensors read before it run inside the wait; the prediction "
                   "subtracts only the reads)")
        notes.append(f"waits in acquisition: measured {audit.acquisition_wait_ms:.3f} ms, "
                     f"predicted {predicted_wait:.3f} ms{why}")
    if _differs(audit.acquisition_ms, p.acquisition_ms):
        notes.append(f"acquisition: measured {audit.acquisition_ms:.3f} ms, predicted "
                     f"{p.acquisition_ms:.3f} ms ({_pct(audit.acquisition_ms, p.acquisition_ms)})")
    if _differs(audit.fusion_ms, p.fusion_ms):
        notes.append(f"attitude solution: measured {audit.fusion_ms:.3f} ms, predicted "
                     f"{p.fusion_ms:.3f} ms")
    r = audit.radio
    if _differs(r.radio_ms, r.analytic_ms):
        parts = [f"the firmware reads STATUS {r.notice_ms * 1000:.1f} us after IRQ (the "
                 "fixed cost of its delay_us calls, and polling)"]
        if r.attempts > 1.0:
            parts.insert(0, f"{r.attempts - 1:.3f} retransmissions per frame of "
                         f"{r.per_retry_ms:.3f} ms each")
        if r.lost:
            parts.insert(0, f"{r.lost} packet(s) given up at MAX_RT")
        notes.append(f"radio: measured {r.radio_ms:.3f} ms per frame, first-try analysis "
                     f"{r.analytic_ms:.3f} ms: " + "; ".join(parts))
    notes.append(f"slack: predict leaves {p.slack_ms:.3f} ms after acquisition and attitude; "
                 f"the radio's measured {r.radio_ms:.3f} ms and the frame loop leave "
                 f"{audit.slack_ms:.3f} ms")
    if _differs(audit.uart.frame_ms, audit.uart.analytic_ms):
        notes.append(f"UART: measured {audit.uart.frame_ms:.3f} ms per frame, analysis "
                     f"{audit.uart.analytic_ms:.3f} ms")
    return replace(audit, differences=tuple(notes))


# -- tables for the docs --------------------------------------------------------------------------
TABLE_FRAMES = 40
TABLE_MARKER = "<!-- table:{} -->"
WHAT_IFS: tuple[tuple[str, dict[str, Any]], ...] = (
    ("none (paper)", {}),
    ("`--mean-samples 4`", {"mean_samples": 4}),
    ("`--mean-samples 1`", {"mean_samples": 1}),
    ("`--i2c hw-400k`", {"i2c": "hw-400k"}),
    ("`--i2c hw-100k`", {"i2c": "hw-100k"}),
    ("`--float single`", {"float_precision": "single"}),
    ("`--float double`", {"float_precision": "double"}),
    ("`--cpu stm32f407-168`", {"cpu": "stm32f407-168"}),
    ("`--cpu stm32f407-168 --float single`", {"cpu": "stm32f407-168",
                                               "float_precision": "single"}),
    ("`--retries 0`", {"retries": 0}),
    ("`--retries 3 --distance 800`", {"retries": 3, "distance_m": 800.0}),
)


def _row(cells: Sequence[object]) -> str:
    return "| " + " | ".join(str(c) for c in cells) + " |"


def _table(head: Sequence[str], rows: Sequence[Sequence[object]]) -> list[str]:
    return [_row(head), _row(["---"] * len(head)), *(_row(r) for r in rows)]


def profiles_table(frames: int = TABLE_FRAMES) -> str:
    """Every profile, measured by the audit (and where the prediction differs)."""
    rows = []
    for name in PROFILES:
        a = run_audit(AuditOptions(profile=name, frames=frames))
        p = a.profile
        predict_note = "" if not _differs(a.acquisition_ms, a.predicted.acquisition_ms) else \
            f" (predict {a.predicted.acquisition_ms:.2f})"
        rows.append([f"`{name}`", " + ".join(p.hypotheses), p.bus.label,
                     f"{a.acquisition_ms:.2f}{predict_note}",
                     _pct(a.acquisition_ms, PAPER_ACQUISITION_MS), f"{a.fusion_ms:.3f}",
                     _pct(a.fusion_ms, PAPER_ATTITUDE_MS), f"{a.radio_ms:.2f}",
                     f"{a.busy_ms:.2f}", f"{a.slack_ms:.2f}"])
    return "\n".join(_table(("profile", "hypotheses", "IIC master", "acquisition ms",
                             f"vs {PAPER_ACQUISITION_MS:g}", "attitude ms",
                             f"vs {PAPER_ATTITUDE_MS:g}", "radio ms", "busy ms", "slack ms"),
                            rows))


def what_if_table(frames: int = TABLE_FRAMES) -> str:
    """The audit's what-ifs applied to the paper profile, measured."""
    rows = []
    for label, kwargs in WHAT_IFS:
        a = run_audit(AuditOptions(frames=frames, **kwargs))
        rows.append([label, f"{a.acquisition_ms:.2f}", f"{a.bus_ms:.2f}", f"{a.fusion_ms:.3f}",
                     f"{a.radio_ms:.2f}", f"{a.busy_ms:.2f}", f"{a.slack_ms:.2f}",
                     f"{a.overruns}/{a.frames}", f"{a.skew.accel_mag_ms:.2f}",
                     "n/a" if a.effective_rate_hz is None else f"{a.effective_rate_hz:.1f}",
                     _notes(a)])
    return "\n".join(_table(("what-if", "acquisition ms", "bus ms", "attitude ms", "radio ms",
                             "busy ms", "slack ms", "overruns", "skew accel-mag ms",
                             "rate Hz", "notes"), rows))


def _notes(a: Audit) -> str:
    """What a what-if row needs said besides its figures."""
    notes = []
    r = a.radio
    if r.auto_ack:
        notes.append(f"ACK {r.ack_ms:.3f} ms; {r.retransmits} retransmissions of "
                     f"+{r.per_retry_ms:.3f} ms, {r.lost} lost at MAX_RT")
    scl = max(a.predicted.scl_hz)
    if scl > SENSOR_MAX_SCL_HZ:
        notes.append(f"SCL {scl / 1000:.0f} kHz, over the sensors' 400 kHz")
    return "; ".join(notes)


def budget_table(audit: Audit) -> str:
    """The representative frame of ``audit``, item by item, with its share of the frame."""
    rows: list[list[object]] = []
    for g in audit.transactions:
        rows.append(["acquisition", f"{g.device} {g.action}{g.register_text}", g.count,
                     g.scl_clocks, f"{g.each_ms * 1000:.2f}", f"{g.total_ms:.3f}",
                     f"{audit.share(g.total_ms):.1%}"])
    if audit.acquisition_wait_ms > 0.0005:
        rows.append(["acquisition", "waits between transactions", "", "", "",
                     f"{audit.acquisition_wait_ms:.3f}",
                     f"{audit.share(audit.acquisition_wait_ms):.1%}"])
    for r in audit.routines:
        part = "acquisition" if r.name == "mean_filter" else "attitude"
        rows.append([part, r.label, f"{r.calls_per_frame:g}", "", f"{r.each_ms * 1000:.2f}",
                     f"{r.per_frame_ms:.3f}", f"{audit.share(r.per_frame_ms):.1%}"])
    radio = audit.radio
    rows.append(["radio", f"SPI: {radio.spi_frames:g} frames, {radio.spi_bytes:g} bytes", "",
                 "", "", f"{radio.spi_ms:.3f}", f"{audit.share(radio.spi_ms):.1%}"])
    rows.append(["radio", "wait for TX_DS (CE to IRQ: settling and time on air)", "", "", "",
                 f"{radio.tx_ds_wait_ms:.3f}", f"{audit.share(radio.tx_ds_wait_ms):.1%}"])
    rows.append(["radio", "IRQ to the STATUS read that sees it", "", "", "",
                 f"{radio.notice_ms:.3f}", f"{audit.share(radio.notice_ms):.1%}"])
    rows.append(["frame", "slack", "", "", "", f"{audit.slack_ms:.3f}",
                 f"{audit.share(audit.slack_ms):.1%}"])
    return "\n".join(_table(("part", "item", "count", "SCL clocks", "each us", "ms",
                             "share"), rows))


TABLE_ARITHMETICS = ("gcc-single", "gcc-single-double-libm", "gcc-double", "keil-single",
                     "qfplib-single", "fpv4-single", "fpv4-single-double-libm", "fpv4-double")
TABLE_OPS = ("add", "sub", "mul", "div", "sqrt", "sin", "cos", "asin", "atan2", "cmp", "i2f",
             "neg")


def _cycles_text(cycles: float) -> str:
    return f"{cycles:.1f}".removesuffix(".0")


def cycles_table() -> str:
    """Cycles per call of each operation for each arithmetic (0 / 2 wait states) and source."""
    rows = []
    for name in TABLE_ARITHMETICS:
        a = ARITHMETICS[name]
        cells = []
        for op in TABLE_OPS:
            c0, c2 = (_cycles_text(c) for c in a.cycles[op])
            cells.append(c0 if c0 == c2 else f"{c0} / {c2}")
        rows.append([f"`{name}`", *cells, a.source])
    return "\n".join(_table(("arithmetic", *TABLE_OPS, "source"), rows))


def _counts_text(counts: Any) -> str:
    return ", ".join(f"{n} {op}" for op, n in counts.items())


def routines_table() -> str:
    """Each routine of the paper's firmware: its counted operations, cycles and time."""
    mcu = PAPER.mcu(mean_filter=mean_filter)
    rows = []
    for name, counts in mcu.costs.items():
        label = ROUTINE_LABELS.get(name, "one I2C_delay() of the delay-loop IIC master")
        build = PAPER.bus.loop_optimisation if name == DELAY_ROUTINE else mcu.optimisation
        cycles = mcu.cycles(counts, build)
        rows.append([f"`{name}`", label, _counts_text(counts), f"-{build}", f"{cycles:,.0f}",
                     f"{mcu.routine_ns(name) / 1000:.2f}"])
    return "\n".join(_table(("routine", "what", "counts (this version of the code)", "build",
                             "cycles", "us"), rows))


TABLE_BUILDS = (
    ("stm32f103-72", "gcc-single", "O2", "fast"),
    ("stm32f103-72", "gcc-single-double-libm", "O2", "fast"),
    ("stm32f103-72", "gcc-single-double-libm", "O0", "exact"),
    ("stm32f103-72", "gcc-double", "O2", "exact"),
    ("stm32f103-72", "gcc-double", "O0", "exact"),
    ("stm32f103-72", "keil-single", "O2", "fast"),
    ("stm32f103-72", "qfplib-single", "O2", "fast"),
    ("stm32f407-168", "fpv4-single", "O2", "fast"),
    ("stm32f407-168", "fpv4-single-double-libm", "O0", "exact"),
    ("stm32f407-168", "fpv4-double", "O2", "exact"),
)


def builds_table() -> str:
    """The attitude solution's routines on each core and build, for both gradient codes."""
    rows = []
    for core, arithmetic, build, inv_sqrt in TABLE_BUILDS:
        us = {}
        for gradient in GRADIENTS:
            compute = ComputeConfig(core, arithmetic, build, inv_sqrt, gradient=gradient)
            mcu = compute.mcu()
            mcu.set_costs(costs.cost_table(inv_sqrt=inv_sqrt, filter_type=compute.filter_type))
            us[gradient] = {r: mcu.routine_ns(r) / 1000 for r in FUSION_ROUTINES}
        printed = us["as-printed"]
        rows.append([core, f"`{arithmetic}`", f"-{build}", inv_sqrt,
                     f"{us['factored'][costs.ATTITUDE]:.1f}", f"{printed[costs.ATTITUDE]:.1f}",
                     f"{printed[costs.ACCEL_MAG_ATTITUDE]:.1f}",
                     f"{sum(printed.values()):.1f}"])
    return "\n".join(_table(("core", "arithmetic", "build", "1/sqrt", "fusion step us "
                             "(factored)", "fusion step us (as printed)",
                             "section 3.3 us", "solution us (as printed + 3.3 + calibration)"),
                            rows))


TABLE_BUSES = (
    ("ALIENTEK delay_us(2), -O2", BusConfig("alientek"), "O2"),
    ("ALIENTEK delay_us(2), -O0", BusConfig("alientek"), "O0"),
    ("ALIENTEK delay_us(3), -O0", BusConfig("alientek", bit_delay_us=3), "O0"),
    ("GY-80 i = 6, -O0", BusConfig("gy80", loop_count=6), "O0"),
    ("GY-80 i = 10, -O0", BusConfig("gy80", loop_count=10), "O0"),
    ("hardware 100 kHz, polled SPL", BusConfig("hardware", hz=100_000), "O0"),
    ("hardware 400 kHz, polled SPL", BusConfig("hardware", hz=400_000), "O0"),
)


def bus_table() -> str:
    """Phase durations of each IIC master on the STM32F103 at 72 MHz."""
    rows = []
    for label, bus, build in TABLE_BUSES:
        mcu = MCU(VirtualClock(), optimisation=build)
        bus.install(mcu)
        t = bus.timing(mcu)
        write_hz, read_hz = bus.scl_hz(mcu)
        one = transaction_ps(t, "register_read", data_bytes=1) / 1e6
        six = transaction_ps(t, "register_read", data_bytes=6) / 1e6
        rows.append([label, f"{t.start_ps / 1e6:.2f}", f"{t.write_byte_ps / 1e6:.2f}",
                     f"{t.read_byte_ps / 1e6:.2f}", f"{t.stop_ps / 1e6:.2f}",
                     f"{write_hz / 1000:.0f} / {read_hz / 1000:.0f}", f"{six:.1f}",
                     f"{one:.1f}"])
    return "\n".join(_table(("master, build", "START us", "write byte + ACK us",
                             "read byte + ACK us", "STOP us", "SCL write / read kHz",
                             "6-byte register read us", "1-byte register read us"), rows))


def tables(frames: int = TABLE_FRAMES) -> str:
    """The generated tables of docs/timing-model.md, each under its marker line."""
    paper = run_audit(AuditOptions(frames=frames))
    parts = [("cycles", cycles_table()), ("routines", routines_table()),
             ("builds", builds_table()), ("bus", bus_table()),
             ("profiles", profiles_table(frames)), ("paper-frame", budget_table(paper)),
             ("what-ifs", what_if_table(frames))]
    return "\n\n".join(f"{TABLE_MARKER.format(name)}\n{body}" for name, body in parts)


def _marker(line: str) -> str | None:
    """The table name of a marker line, else None."""
    name = line.strip().removeprefix("<!-- table:").removesuffix(" -->")
    return name if line.strip() == TABLE_MARKER.format(name) else None


def generated_tables(text: str) -> dict[str, str]:
    """The table under each marker of ``text`` (``tables()`` output or a document), by name."""
    found: dict[str, str] = {}
    lines = text.splitlines()
    for i, line in enumerate(lines):
        name = _marker(line)
        if name is not None:
            body = itertools.takewhile(lambda row: row.startswith("|"), lines[i + 1:])
            found[name] = "\n".join(body)
    return found


def update_doc(text: str, generated: str) -> str:
    """``text`` with the table under each marker replaced by the generated one."""
    new_tables = generated_tables(generated)
    lines = text.splitlines()
    out: list[str] = []
    i = 0
    while i < len(lines):
        out.append(lines[i])
        name = _marker(lines[i])
        i += 1
        if name in new_tables:
            while i < len(lines) and lines[i].startswith("|"):
                i += 1
            out.extend(new_tables[name].splitlines())
    return "\n".join(out) + ("\n" if text.endswith("\n") else "")


def main(argv: Sequence[str] | None = None, out: Callable[[str], Any] = print) -> int:
    parser = argparse.ArgumentParser(prog="python -m hil.audit",
                                     description="Tables of docs/timing-model.md from the models")
    parser.add_argument("--table", action="store_true", help="print the generated tables")
    parser.add_argument("--update", metavar="DOC",
                        help="rewrite the tables under the markers of DOC in place")
    parser.add_argument("--frames", type=int, default=TABLE_FRAMES)
    args = parser.parse_args(argv)
    if args.update:
        path = Path(args.update)
        path.write_text(update_doc(path.read_text(encoding="utf-8"), tables(args.frames)),
                        encoding="utf-8")
        return 0
    if not args.table:
        parser.print_help()
        return 0
    out(tables(args.frames))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
