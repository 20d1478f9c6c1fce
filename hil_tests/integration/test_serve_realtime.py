"""The real-time loop (hil/realtime.py) on a fake wall clock: outputs on time, lag told.

The fake wall clock moves only when the loop sleeps (or when a test spends "host time" on a
frame), so every expectation is exact: a fast host releases each output exactly when it is
due, a slow one shows the lag it really has.
"""

import itertools
import signal

import pytest
from hypothesis import given
from hypothesis import strategies as st

from drivers.telemetry import FRAME_OVERHEAD, PAYLOAD_SIZE
from emulator import motion
from emulator.errors import ConfigError
from hil.chain import boot_chain, build_chain
from hil.realtime import Pacer, RealTimeLoop, StopRequest

FRAME_BYTES = FRAME_OVERHEAD + PAYLOAD_SIZE
MS = 1_000_000


class FakeWall:
    """Wall time in ns that only sleeping (or ``spend``) moves."""

    def __init__(self, start_ns=5_000_000_000):
        self.ns = start_ns
        self.sleeps = 0

    def __call__(self):
        return self.ns

    def sleep(self, seconds):
        self.sleeps += 1
        self.ns += round(seconds * 1e9)


class RecordingSink:
    def __init__(self, wall):
        self.wall = wall
        self.writes = []
        self.dropped_bytes = 0

    def write(self, data):
        self.writes.append((self.wall(), bytes(data)))
        return len(data)


class RecordingPublisher:
    def __init__(self, wall):
        self.wall = wall
        self.calls = []

    def publish(self, t_ns, q, rate, accel, mag):
        self.calls.append((self.wall(), t_ns, q, rate, accel, mag))
        return 13


def turntable_chain(seed=0):
    chain = build_chain(seed, boot=False)
    chain.rig.world.set_motion(motion.turntable())
    boot_chain(chain)
    return chain


def make_loop(chain=None, **kwargs):
    wall = FakeWall()
    chain = chain or turntable_chain()
    sink = RecordingSink(wall)
    loop = RealTimeLoop(chain, sink, wall_ns=wall, sleep=wall.sleep, **kwargs)
    return loop, sink, wall


# -- the pacer -------------------------------------------------------------------------------------
def test_pacer_sleeps_until_due_and_reports_no_lag():
    wall = FakeWall()
    pacer = Pacer(1_000, wall_ns=wall, sleep=wall.sleep)
    assert pacer.wait_for(1_000 + 7 * MS) == 0
    assert wall.ns - pacer.wall_origin_ns == 7 * MS
    assert pacer.slept_ns == 7 * MS


def test_pacer_past_due_does_not_sleep_and_reports_the_lag():
    wall = FakeWall()
    pacer = Pacer(0, wall_ns=wall, sleep=wall.sleep)
    wall.ns += 12 * MS
    assert pacer.wait_for(10 * MS) == 2 * MS
    assert wall.sleeps == 0


@given(st.lists(st.tuples(st.integers(0, 20 * MS), st.integers(0, 20 * MS)), max_size=40))
def test_pacer_never_releases_early_and_lag_is_exactly_the_overshoot(steps):
    """Any mix of virtual steps and host work: release >= due, lag = release - due."""
    wall = FakeWall()
    pacer = Pacer(0, wall_ns=wall, sleep=wall.sleep)
    virtual = 0
    for step, work in steps:
        virtual += step
        wall.ns += work
        lag = pacer.wait_for(virtual)
        due = pacer.due_ns(virtual)
        assert wall.ns >= due
        assert lag == wall.ns - due


# -- a host fast enough --------------------------------------------------------------------------
def test_fast_host_sends_every_chunk_exactly_when_its_last_stop_bit_passed():
    loop, sink, _ = make_loop()
    chunks = []
    loop.chain.rig.pc_port.on_receive(lambda port: chunks.append(loop.clock.now_ns))
    loop.start()
    for _ in range(50):
        loop.frame()
    pacer = loop.pacer
    assert len(sink.writes) == len(chunks) > 40
    for (written_at, data), virtual_ns in zip(sink.writes, chunks, strict=True):
        assert written_at == pacer.due_ns(virtual_ns)
        assert len(data) == FRAME_BYTES
    assert (loop.total.late, loop.total.max_lag_ns) == (0, 0)


def test_the_emulation_is_never_more_than_one_frame_ahead():
    loop, _, wall = make_loop()
    loop.start()
    period = loop.chain.uav.settings.frame_period_ns
    for _ in range(30):
        loop.frame()
        ahead = (loop.clock.now_ns - loop.pacer.virtual_origin_ns) \
            - (wall.ns - loop.pacer.wall_origin_ns)
        assert 0 <= ahead <= period


def test_run_for_a_duration_covers_exactly_that_much_virtual_time():
    loop, sink, wall = make_loop()
    start_virtual = loop.clock.now_ns
    total = loop.run(0.5)
    assert total.frames == 50
    assert loop.clock.now_ns == start_virtual + 500 * MS
    assert wall.ns - loop.pacer.wall_origin_ns == 500 * MS
    sent = sum(len(data) for _, data in sink.writes)
    assert sent == loop.bytes_out == loop.chain.rig.pc_port.bytes_received
    assert loop.stream.decoder.frames * FRAME_BYTES == sent
    # every frame's packet either reached the PC by the end or was lost on the air
    assert loop.stream.decoder.frames + loop.stream.air.lost >= 49


def test_the_stream_does_not_depend_on_the_host_speed():
    """Pacing only holds outputs back: a slow host sends the same bits, later."""
    fast, fast_sink, _ = make_loop()
    slow, slow_sink, _ = make_loop(extra_wall_s=0.02)
    fast.run(0.3)
    slow.run(0.3)
    assert slow.total.late == slow.total.frames and fast.total.late == 0
    assert b"".join(d for _, d in slow_sink.writes) == b"".join(d for _, d in fast_sink.writes)


def test_spare_time_absorbs_host_work_without_late_frames():
    """2 ms of host work per frame fits in the frame's idle time: nothing is late."""
    loop, _, _ = make_loop(extra_wall_s=0.002)
    total = loop.run(0.3)
    assert total.late == 0
    assert total.speed > 1


def test_can_attitude_is_published_once_per_frame_at_its_time():
    wall = FakeWall()
    chain = turntable_chain()
    publisher = RecordingPublisher(wall)
    loop = RealTimeLoop(chain, RecordingSink(wall), publisher=publisher, wall_ns=wall,
                        sleep=wall.sleep)
    start_ns = chain.rig.clock.now_ns
    loop.run(0.2)
    assert len(publisher.calls) == 20
    period = chain.uav.settings.frame_period_ns
    # frame k starts at start + k periods; its attitude exists within it, after acquisition
    for k, (_, t_ns, *_) in enumerate(publisher.calls):
        assert 0 < t_ns - (start_ns + k * period) < period
    for released_at, t_ns, q, _rate, accel, _mag in publisher.calls:
        assert released_at == loop.pacer.due_ns(t_ns)
        assert abs(sum(c * c for c in q) - 1.0) < 1e-6
        assert 9.0 < sum(a * a for a in accel) ** 0.5 < 10.6  # specific force near 1 g


# -- a host too slow -----------------------------------------------------------------------------
def test_slow_host_lag_grows_frame_by_frame_and_every_frame_is_late():
    """15 ms of host time per 10 ms frame: the lag grows by 5 ms a frame, never hidden."""
    loop, sink, _ = make_loop(extra_wall_s=0.015)
    lags = [loop.frame().lag_ns for _ in range(20)]
    assert all(b - a == pytest.approx(5 * MS, abs=0.01 * MS)
               for a, b in itertools.pairwise(lags[1:]))
    assert loop.total.late == 20
    assert loop.total.max_lag_ns == lags[-1] > 95 * MS
    assert loop.total.speed == pytest.approx(10 / 15, rel=0.05)
    assert sink.writes  # the stream still flows, late


def test_reports_carry_each_stretch_and_add_up_to_the_run():
    loop, _, _ = make_loop(extra_wall_s=0.02)
    snapshots = []
    total = loop.run(1.0, report=snapshots.append, report_every_s=0.25)
    assert len(snapshots) >= 7
    # frame k ends its work within 10 (k + 1) ms of virtual time, 20 (k + 1) ms into the run
    assert total.late == total.frames == 100
    assert all(s.interval.late == s.interval.frames > 0 for s in snapshots)
    assert sum(s.interval.frames for s in snapshots) <= total.frames
    assert sum(s.interval.late for s in snapshots) <= total.late
    assert sum(s.interval.wall_ns for s in snapshots) <= total.wall_ns
    lags = [s.lag_ns for s in snapshots]
    assert lags == sorted(lags) and lags[-1] > lags[0]


def test_stop_ends_the_run_after_the_current_frame():
    loop, _, _ = make_loop()
    total = loop.run(None, stop=lambda: loop.total.frames >= 7)
    assert total.frames == 7


@pytest.mark.parametrize(("kwargs", "name"), [
    ({"late_after_ns": 0}, "late_after_ns"),
    ({"extra_wall_s": -1}, "extra_wall_s"),
])
def test_bad_loop_settings_are_refused(kwargs, name):
    with pytest.raises(ConfigError, match=f"^{name}="):
        make_loop(**kwargs)


@pytest.mark.parametrize(("kwargs", "name"), [
    ({"duration_s": 0}, "duration_s"),
    ({"duration_s": float("inf")}, "duration_s"),
    ({"duration_s": 1, "report_every_s": -1}, "report_every_s"),
])
def test_bad_run_arguments_are_refused(kwargs, name):
    loop, _, _ = make_loop()
    with pytest.raises(ConfigError, match=f"^{name}="):
        loop.run(**kwargs)


# -- stopping on signals ---------------------------------------------------------------------------
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_becomes_a_stop_request_and_handlers_are_restored(signum):
    before = signal.getsignal(signum)
    with StopRequest() as stop:
        assert not stop
        signal.raise_signal(signum)
        assert stop and stop.signal_name == signal.Signals(signum).name
    assert signal.getsignal(signum) is before


def test_a_second_signal_interrupts_at_once():
    with StopRequest(), pytest.raises(KeyboardInterrupt):
        signal.raise_signal(signal.SIGINT)
        signal.raise_signal(signal.SIGINT)


def test_snapshots_carry_the_wall_time_the_loop_saw_between_reports():
    loop, _, wall = make_loop()
    snapshots = []

    def report(snapshot):
        snapshots.append(snapshot)
        wall.ns += 3 * MS  # the report's own work is wall time no frame counts

    loop.run(1.0, report=report, report_every_s=0.25)
    elapsed = [s.wall_elapsed_ns for s in snapshots]
    assert len(snapshots) == 3
    assert all(b - a >= 250 * MS for a, b in itertools.pairwise([0, *elapsed]))
    assert all(s.interval.wall_ns < b - a
               for s, (a, b) in zip(snapshots[1:], itertools.pairwise(elapsed), strict=True))
