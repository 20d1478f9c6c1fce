"""Speed of the whole chain on the paper profile (pytest-benchmark: --benchmark-enable).

One round is one second of virtual time: 100 UAV frames of the paper's firmware build on the
register-level rig while the turntable swings all three axes (36 single-register IIC reads, the
fusion, one radio packet per frame, the ground station's receive, its UART and the PC's
decoder). ``extra_info`` gives wall microseconds per 10 ms frame and the real-time factor
(virtual time over wall time); the target is a factor of 100 or more on one core.
"""

from __future__ import annotations

import pytest

from emulator.motion import turntable
from hil.chain import build_chain

pytestmark = pytest.mark.benchmark

FRAMES_PER_ROUND = 100
WARM_UP_FRAMES = 50


def test_paper_chain_frames(benchmark) -> None:
    chain = build_chain(0)
    chain.rig.world.set_motion(turntable())
    for _ in range(WARM_UP_FRAMES):
        chain.frame()
    clock = chain.rig.clock
    frame = chain.frame
    spans: list[int] = []

    def one_second() -> None:
        start = clock.now_ns
        for _ in range(FRAMES_PER_ROUND):
            frame()
        spans.append(clock.now_ns - start)

    received_before = len(chain.received)
    benchmark(one_second)
    # every round ran the firmware's 100 Hz loop (one virtual second, give or take a frame's
    # phase), and the telemetry reached the PC meanwhile
    assert all(abs(span - 1_000_000_000) < 10_000_000 for span in spans)
    assert len(chain.received) > received_before
    stats = benchmark.stats
    if stats is not None:  # absent with --benchmark-disable (the default run)
        wall_s = stats.stats.median
        virtual_s = sum(spans) / len(spans) / 1e9
        benchmark.extra_info["wall_us_per_frame"] = round(wall_s / FRAMES_PER_ROUND * 1e6, 1)
        benchmark.extra_info["real_time_factor"] = round(virtual_s / wall_s, 1)
