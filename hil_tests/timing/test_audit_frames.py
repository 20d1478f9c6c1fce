"""The frame loop detects, counts and reports overruns with the worst case; skew is recorded."""

import pytest

from drivers.scheduler import FrameScheduler
from hil.audit import AuditOptions, run_audit

MS = 1_000_000


class ManualClock:
    """Clock and Delay for the scheduler alone: time moves only when told."""

    def __init__(self) -> None:
        self.now = 0

    def monotonic_ns(self) -> int:
        return self.now

    def delay_us(self, us: float) -> None:
        self.now += round(us * 1000)


def _run(style: str, busy_ms: list[float]) -> tuple[FrameScheduler, list]:
    clock = ManualClock()
    scheduler = FrameScheduler(clock, clock, 10 * MS, style)
    scheduler.start()
    timings = []
    for busy in busy_ms:
        scheduler.begin_frame()
        clock.now += round(busy * MS)
        timings.append(scheduler.end_frame())
    return scheduler, timings


def test_timer_style_counts_overruns_lost_ticks_and_the_worst_frame():
    # ticks every 10 ms: frame 1 (15 ms) starts at 10, ends at 25; frame 2 starts at once on the
    # tick of 20 (5 ms late) and runs to 50, while the ticks of 30 and 40 fall: the flag was
    # already set, so two ticks are lost; frame 3 starts on the tick of 50
    scheduler, timings = _run("timer", [5, 15, 25, 5])
    assert [t.overrun for t in timings] == [False, True, True, False]
    assert [t.start_ns // MS for t in timings] == [0, 10, 25, 50]
    assert [t.late_ns // MS for t in timings] == [0, 0, 5, 0]
    account = scheduler.report()
    assert (account.frames, account.overruns, account.missed_ticks) == (4, 2, 2)
    assert account.worst_frame == 2
    assert account.worst_busy_ns == 25 * MS
    assert account.worst_overrun_ns == 15 * MS


def test_delay_style_counts_overruns_and_waits_a_whole_period_after_each_frame():
    scheduler, timings = _run("delay", [4, 12, 6])
    assert [t.start_ns // MS for t in timings] == [0, 14, 36]
    account = scheduler.report()
    assert (account.overruns, account.missed_ticks, account.worst_frame) == (1, 0, 1)
    assert account.worst_overrun_ns == 2 * MS


def test_no_overrun_reports_no_worst_overrun():
    scheduler, _ = _run("timer", [3, 9.9, 7])
    account = scheduler.report()
    assert account.overruns == 0 and account.worst_overrun_ns == 0
    assert account.worst_frame == 1


def test_the_report_before_any_frame_has_no_worst_frame():
    clock = ManualClock()
    account = FrameScheduler(clock, clock, 10 * MS).report()
    assert account.worst_frame is None and account.worst_overrun_ns == 0


@pytest.fixture(scope="module")
def slow_bus():
    """Hardware IIC at 100 kHz: 36 one-byte register reads no longer fit the 10 ms frame."""
    return run_audit(AuditOptions(i2c="hw-100k", frames=12))


@pytest.fixture(scope="module")
def paper():
    return run_audit(AuditOptions(frames=12))


def test_the_firmware_detects_and_counts_every_overrun_of_a_slow_bus(slow_bus):
    assert slow_bus.busy_ms > slow_bus.frame_period_ms
    assert slow_bus.overruns == slow_bus.frames
    assert slow_bus.account.missed_ticks > 0


def test_the_worst_overrun_is_the_longest_frame_past_its_period(slow_bus):
    account = slow_bus.account
    assert account.worst_busy_ns / 1e6 == pytest.approx(slow_bus.busy_max_ms)
    assert account.worst_overrun_ns / 1e6 == pytest.approx(slow_bus.busy_max_ms -
                                                           slow_bus.frame_period_ms)
    assert slow_bus.worst_slack_ms < 0


def test_overruns_reach_the_pc_in_the_telemetry_status(slow_bus):
    # each frame reports the previous frame's overrun (telemetry Status.OVERRUN); the first
    # has none to report, and a packet lost on the air takes its flag with it
    delivered = slow_bus.uart.received_by_pc
    assert slow_bus.overrun_flags_at_pc >= delivered - 1
    assert slow_bus.overrun_flags_at_pc > 0


def test_an_overrunning_loop_runs_at_the_rate_its_frames_allow(slow_bus):
    # every frame starts on a tick that fell while the previous one ran: back to back
    assert slow_bus.effective_rate_hz == pytest.approx(1000 / slow_bus.busy_ms, rel=0.01)


def test_the_paper_frame_has_no_overrun_and_keeps_its_rate(paper):
    assert paper.overruns == 0 and paper.account.worst_overrun_ns == 0
    assert paper.effective_rate_hz == pytest.approx(1000 / paper.frame_period_ms, rel=1e-4)
    assert paper.overrun_flags_at_pc == 0


def test_sampling_skew_is_the_time_of_one_sensor_s_reads_and_mean(paper):
    # the sensors are read one after another; a read time is the midpoint of a sensor's reads,
    # so consecutive sensors are one block of reads plus one mean filter apart
    per_sensor = {g.device.split()[0]: g.total_ms for g in paper.transactions}
    mean = paper.routine("mean_filter").each_ms
    assert paper.skew.accel_gyro_ms == pytest.approx(
        (per_sensor["ADXL345"] + per_sensor["L3G4200D"]) / 2 + mean, rel=1e-3)
    assert paper.skew.gyro_mag_ms == pytest.approx(
        (per_sensor["L3G4200D"] + per_sensor["HMC5883L"]) / 2 + mean, rel=1e-3)
    assert paper.skew.accel_mag_ms == pytest.approx(
        paper.skew.accel_gyro_ms + paper.skew.gyro_mag_ms)


def test_a_faster_bus_shrinks_the_skew_with_the_reads(paper):
    fast = run_audit(AuditOptions(i2c="hw-400k", frames=4))
    assert fast.skew.accel_mag_ms == pytest.approx(
        paper.skew.accel_mag_ms * fast.bus_ms / paper.bus_ms, rel=0.02)
