"""Host time of one served frame, with and without the real-time loop around it (run with
--benchmark-enable). The loop's own share is what serving costs beyond the emulation."""

import pytest

from hil.realtime import RealTimeLoop

from .test_serve_realtime import RecordingSink, turntable_chain


class NeverWaits:
    """A wall clock a second further on at every reading: every output is overdue, so the
    loop never sleeps and only its own work is timed."""

    def __init__(self):
        self.ns = 0

    def __call__(self):
        self.ns += 1_000_000_000
        return self.ns

    def sleep(self, seconds):
        raise AssertionError("the loop slept although every output was overdue")


@pytest.mark.benchmark(group="serve")
def test_bench_bare_frame(benchmark):
    chain = turntable_chain()
    record = benchmark.pedantic(chain.frame, rounds=300, warmup_rounds=20)
    assert record.tx_ok is not None


@pytest.mark.benchmark(group="serve")
def test_bench_frame_in_the_real_time_loop(benchmark):
    wall = NeverWaits()
    chain = turntable_chain()
    loop = RealTimeLoop(chain, RecordingSink(wall), wall_ns=wall, sleep=wall.sleep)
    loop.start()
    cost = benchmark.pedantic(loop.frame, rounds=300, warmup_rounds=20)
    assert cost.lag_ns > 0 and loop.total.late == loop.total.frames >= 1
