"""How fast the emulator runs on this host: the figures ``uavhil bench`` prints.

Each figure is the median of ``repeats`` timeit-style measurements of host wall time
(``time.perf_counter``), after a warm-up:

* the full chain: ``chain.frame()`` of the register-level chain (every IIC, SPI and UART access
  emulated, the MCU's time charged) in a moving world; simulated seconds per wall second, and
  per second of this process's CPU time (which other load on the host does not inflate);
* the fusion step: ``update`` of ``fusion.PaperFilter`` and ``fusion.PaperFilterAsPrinted`` in
  scalar Python, and of ``ahrs.filters.Madgwick`` (numpy) when it is installed, per sample;
* one IIC transaction: a 6-byte register read of each sensor at the profile's bus timing, its
  host cost and the virtual time it spends;
* one telemetry packet end to end: SPI load into the UAV's radio, air, the ground radio's IRQ
  handler, the UART at 115200 baud, the PC's decoder.
"""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from drivers import telemetry
from emulator import motion
from fusion import PaperFilter, PaperFilterAsPrinted
from hil.chain import Chain, build_chain
from hil.profiles import SENSOR_PARTS, TimingProfile
from hil.profiles import profile as named_profile

MOTIONS = ("turntable", "static")
WARMUP_FRAMES = 20


@dataclass(frozen=True)
class Plan:
    """How much each measurement runs: per repeat, and how many repeats."""

    frames: int = 1000
    fusion_samples: int = 2000
    bus_reads: int = 2000
    packets: int = 500
    repeats: int = 5


FULL = Plan()
QUICK = Plan(frames=200, fusion_samples=500, bus_reads=300, packets=100, repeats=3)


def median_seconds(fn: Callable[[], Any], repeats: int) -> float:
    """Median wall time of ``repeats`` calls of ``fn``."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def chain_speed(plan: Plan = FULL, profile: str | TimingProfile = "paper",
                world: str = "turntable", seed: int = 0) -> dict[str, Any]:
    """Frames of the booted chain: wall and simulated time, and their ratio."""
    timing = profile if isinstance(profile, TimingProfile) else named_profile(profile)
    if world not in MOTIONS:
        from emulator.errors import ConfigError
        raise ConfigError("world", world, f"one of {', '.join(MOTIONS)}")
    chain = build_chain(seed, timing)
    chain.rig.world.set_motion(motion.turntable() if world == "turntable" else motion.static(),
                               local_time=True)
    frame = chain.frame
    for _ in range(WARMUP_FRAMES):
        frame()
    clock, bus = chain.rig.clock, chain.rig.uav.i2c(1)
    walls, cpus, sims, transactions = [], [], [], []
    for _ in range(plan.repeats):
        t0, n0 = clock.now_ns, bus.transactions
        w0, c0 = time.perf_counter(), time.process_time()
        for _ in range(plan.frames):
            frame()
        walls.append(time.perf_counter() - w0)
        cpus.append(time.process_time() - c0)
        sims.append((clock.now_ns - t0) / 1e9)
        transactions.append(bus.transactions - n0)
    wall, sim = statistics.median(walls), statistics.median(sims)
    return {"profile": timing.name, "world": world, "frames": plan.frames, "repeats": plan.repeats,
            "wall_s": wall, "cpu_s": statistics.median(cpus), "sim_s": sim,
            "realtime_factor": statistics.median(s / w for s, w in zip(sims, walls, strict=True)),
            "realtime_factor_cpu": statistics.median(s / c for s, c in zip(sims, cpus,
                                                                           strict=True)),
            "us_per_frame": wall / plan.frames * 1e6,
            "i2c_transactions_per_frame": statistics.median(transactions) / plan.frames}


def fusion_inputs(samples: int, seed: int = 0) -> list[tuple[tuple, tuple, tuple]]:
    """Plausible samples (gyro rad/s, accel g, field gauss) of a board rocking about level."""
    rng = np.random.default_rng(np.random.SeedSequence(seed))
    gyro = rng.normal(0.0, 0.5, (samples, 3))
    accel = np.array([0.0, 0.0, 1.0]) + rng.normal(0.0, 0.02, (samples, 3))
    field = np.array([0.0, 0.38, -0.26]) + rng.normal(0.0, 0.002, (samples, 3))
    return [(tuple(map(float, g)), tuple(map(float, a)), tuple(map(float, m)))
            for g, a, m in zip(gyro, accel, field, strict=True)]


def fusion_cost(plan: Plan = FULL, beta: float = 0.8, inclination_deg: float = 34.17,
                period_s: float = 0.01) -> dict[str, Any]:
    """Microseconds per sample of each filter's ``update`` (and of ahrs's Madgwick)."""
    inputs = fusion_inputs(plan.fusion_samples)
    out: dict[str, Any] = {"samples": plan.fusion_samples, "repeats": plan.repeats}
    for cls in (PaperFilter, PaperFilterAsPrinted):
        update = cls(beta, inclination_deg, period_s).update

        def run(update: Callable = update) -> None:
            for gyro, accel, field in inputs:
                update(gyro, accel, field)

        run()
        out[f"{cls.__name__}_us"] = median_seconds(run, plan.repeats) / len(inputs) * 1e6
    out.update(madgwick_cost(inputs, plan.repeats, beta, period_s))
    return out


def madgwick_cost(inputs: list, repeats: int, beta: float, period_s: float) -> dict[str, Any]:
    """``ahrs.filters.Madgwick.updateMARG`` per sample, or None without the package."""
    try:
        import ahrs
        from ahrs.filters import Madgwick
    except ImportError:
        return {"ahrs_madgwick_us": None, "ahrs_version": None}
    arrays = [(np.array(g), np.array(a) * 9.80665, np.array(m) * 1e5) for g, a, m in inputs]
    madgwick = Madgwick(gain=beta, Dt=period_s)

    def run() -> None:
        q = np.array([1.0, 0.0, 0.0, 0.0])
        for gyro, accel, field in arrays:
            q = madgwick.updateMARG(q, gyr=gyro, acc=accel, mag=field)

    run()
    return {"ahrs_madgwick_us": median_seconds(run, repeats) / len(arrays) * 1e6,
            "ahrs_version": ahrs.__version__}


def bus_cost(plan: Plan = FULL, profile: str | TimingProfile = "paper") -> dict[str, Any]:
    """A 6-byte register read of each sensor: host microseconds and virtual microseconds."""
    chain = build_chain(0, profile if isinstance(profile, TimingProfile)
                        else named_profile(profile))
    bus, clock = chain.rig.uav.i2c(1), chain.rig.clock
    out: dict[str, Any] = {"reads": plan.bus_reads, "repeats": plan.repeats}
    for part, address, register in SENSOR_PARTS.values():
        command = bytes([register])

        def run(address: int = address, command: bytes = command) -> None:
            for _ in range(plan.bus_reads):
                bus.write_read(address, command, 6)

        start = clock.now_ns
        run()
        virtual_us = (clock.now_ns - start) / plan.bus_reads / 1e3
        host_us = median_seconds(run, plan.repeats) / plan.bus_reads * 1e6
        out[part] = {"address": address, "register": register & 0x7F, "host_us": host_us,
                     "virtual_us": virtual_us}
    return out


def send_telemetry(chain: Chain, packets: int) -> int:
    """Send ``packets`` telemetry payloads at the frame rate; returns how many the PC got."""
    uav, mcu = chain.uav, chain.mcu
    period_ns = uav.settings.frame_period_ns
    before = len(chain.received)
    for _ in range(packets):
        start = mcu.monotonic_ns()
        uav.radio.send(telemetry.pack_telemetry(uav.seq, 1.25, -3.5, 179.0, 0))
        uav.seq = (uav.seq + 1) % telemetry.SEQ_MODULUS
        chain.drain_pc()
        spent = mcu.monotonic_ns() - start
        if spent < period_ns:
            mcu.delay_us((period_ns - spent) / 1000)
    chain.drain_pc()
    return len(chain.received) - before


def packet_cost(plan: Plan = FULL, distance_m: float = 100.0) -> dict[str, Any]:
    """One telemetry packet from the UAV's SPI to the PC's decoder, host microseconds."""
    chain = build_chain(0, distance_m=distance_m)
    send_telemetry(chain, 20)
    received = []

    def run() -> None:
        received.append(send_telemetry(chain, plan.packets))

    seconds = median_seconds(run, plan.repeats)
    return {"packets": plan.packets, "repeats": plan.repeats, "distance_m": distance_m,
            "us_per_packet": seconds / plan.packets * 1e6,
            "delivered": sum(received) / (plan.packets * plan.repeats)}


def measure_all(plan: Plan = FULL, profile: str = "paper", world: str = "turntable",
                progress: Callable[[str], None] | None = None) -> dict[str, Any]:
    """Every figure of ``uavhil bench`` (no host information)."""
    say = progress or (lambda label: None)
    say("full chain")
    chain = chain_speed(plan, profile, world)
    say("fusion step")
    fusion = fusion_cost(plan)
    say("IIC transactions")
    bus = bus_cost(plan, profile)
    say("telemetry packets")
    packet = packet_cost(plan)
    madgwick = fusion["ahrs_madgwick_us"]
    return {"realtime_factor": chain["realtime_factor"],
            "fusion_us_per_sample": fusion["PaperFilter_us"],
            "fusion_as_printed_us_per_sample": fusion["PaperFilterAsPrinted_us"],
            "ahrs_madgwick_us_per_sample": madgwick,
            "ahrs_madgwick_over_paper_filter": (madgwick / fusion["PaperFilter_us"]
                                                if madgwick is not None else None),
            "i2c_read6_us": {part: v["host_us"] for part, v in bus.items()
                             if isinstance(v, dict)},
            "telemetry_packet_us": packet["us_per_packet"],
            "chain": chain, "fusion": fusion, "bus": bus, "packet": packet}
