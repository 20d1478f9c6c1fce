"""A CAN log of the attitude output reads back with python-can and decodes with dronecan."""

import math

import can
import pytest

from emulator.rotation import from_euler
from hil.can_bus import CANLog, open_can_bus
from hil.can_decode import DecodeStats, decode_messages, read_can_log
from hil.can_output import AttitudeCANPublisher

from .dronecan_check import FLOAT16_HALF_ULP_BELOW_1, decode, of_type, wxyz

SOLUTION = "uavcan.equipment.ahrs.Solution"
FRAME_NS = 10_000_000
PUBLISHES = 150


def write_log(path):
    bus = open_can_bus(f"virtual:uavhil-log-{path.suffix[1:]}")
    try:
        with CANLog(path) as log:
            pub = AttitudeCANPublisher(bus, log=log)
            for k in range(PUBLISHES):
                q = from_euler(math.radians(10 * math.sin(k / 20)), math.radians(5.0),
                               math.radians(-179.0 + 2.4 * k))
                pub.publish(k * FRAME_NS, q, (0.0, 0.01, 0.02), (0.1, 0.2, 9.8),
                            (0.0, 0.38, -0.26))
    finally:
        bus.shutdown()
    return pub, log


@pytest.mark.parametrize("ext", [".asc", ".blf", ".log", ".csv"])
def test_log_reads_back_into_one_solution_per_publish(tmp_path, ext):
    pub, log = write_log(tmp_path / f"attitude{ext}")
    assert log.frames == pub.frames_sent  # every frame recorded
    frames = list(can.LogReader(tmp_path / f"attitude{ext}"))
    assert len(frames) == pub.frames_sent
    solutions = of_type(decode(frames), SOLUTION)
    assert len(solutions) == PUBLISHES
    for k, (stamp, node, _, solution) in enumerate(solutions):
        assert node == 42
        assert stamp == pytest.approx(k * FRAME_NS / 1e9, abs=1e-6)  # virtual time
        assert solution.timestamp.usec == k * FRAME_NS // 1000
        norm = math.sqrt(sum(c * c for c in wxyz(solution)))
        assert abs(norm - 1.0) <= 2 * FLOAT16_HALF_ULP_BELOW_1


def test_the_bench_decoder_agrees_with_dronecan_and_counts_bad_transfers(tmp_path):
    path = tmp_path / "attitude.blf"
    write_log(path)
    reference = decode(can.LogReader(path))
    ours = list(read_can_log(path))
    assert [(d.timestamp, d.source_node_id, d.type_name) for d in ours] == \
        [(t, n, name) for t, n, name, _ in reference]
    assert [list(d.message.orientation_xyzw) for d in ours if d.type_name == SOLUTION] == \
        [list(m.orientation_xyzw) for _, _, name, m in reference if name == SOLUTION]

    frames = list(can.LogReader(path))
    frames[1].data[0] ^= 0xFF  # inside the first Solution's multi-frame transfer
    stats = DecodeStats()
    decoded = list(decode_messages(frames, stats))
    assert stats.bad_transfers == 1 and "CRC" in stats.errors[0]
    assert stats.frames == len(frames)
    assert len(decoded) == len(reference) - 1
