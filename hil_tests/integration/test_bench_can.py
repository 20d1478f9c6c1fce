"""Cost of the CAN output per 10 ms frame (run with --benchmark-enable or `uavhil bench`)."""

import itertools
import math

import can
import pytest

from emulator.rotation import from_euler
from hil.can_bus import open_can_bus
from hil.can_output import AttitudeCANPublisher

from .dronecan_check import drain

FRAME_NS = 10_000_000


def moving_inputs(n: int = 256):
    """A turning, vibrating airframe: every value changes from one frame to the next."""
    out = []
    for k in range(n):
        s = math.sin(k / 7)
        q = from_euler(math.radians(20 * s), math.radians(10 * s), math.radians(180 * s))
        out.append((q, (0.1 * s, -0.2 * s, 0.3 * s), (0.4 * s, 0.5 * s, 9.8 + s),
                    (0.02 * s, 0.38, -0.26 + 0.01 * s)))
    return out


@pytest.mark.benchmark(group="can")
@pytest.mark.parametrize("listener", [False, True], ids=["no-listener", "one-listener"])
def test_bench_publish_one_frame_set(benchmark, listener):
    """Solution + RawIMU + MagneticFieldStrength2 (and NodeStatus once a second)."""
    channel = f"uavhil-bench-{listener}"
    tx = open_can_bus(f"virtual:{channel}")
    rx = can.Bus(interface="virtual", channel=channel) if listener else None
    pub = AttitudeCANPublisher(tx)
    inputs = itertools.cycle(moving_inputs())
    frame = itertools.count()

    def publish_next():
        q, rate, accel, mag = next(inputs)
        return pub.publish(next(frame) * FRAME_NS, q, rate, accel, mag)

    def empty_listener():
        if rx is not None:
            drain(rx)

    try:
        sent = benchmark.pedantic(publish_next, setup=empty_listener, rounds=3000,
                                  warmup_rounds=50)
    finally:
        tx.shutdown()
        if rx is not None:
            rx.shutdown()
    assert sent >= 13  # 5 + 7 + 1 frames, plus NodeStatus on whole seconds
    assert pub.send_failures == 0
