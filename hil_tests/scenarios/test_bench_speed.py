"""Speed of the whole chain's hot paths (pytest-benchmark; ``--benchmark-enable -m benchmark``).

Targets are read from these figures and from ``uavhil bench``, never asserted on time: each
test asserts only that the measured call did its work.
"""

import math

import pytest

from emulator import motion
from fusion import PaperFilter, PaperFilterAsPrinted
from hil.benchmarks import fusion_inputs, send_telemetry
from hil.chain import build_chain
from hil.profiles import SENSOR_PARTS

pytestmark = pytest.mark.benchmark


def test_one_frame_of_the_register_level_chain(benchmark):
    chain = build_chain(0)
    chain.rig.world.set_motion(motion.turntable(), local_time=True)
    first = chain.frame()
    record = benchmark(chain.frame)
    assert record.seq > first.seq and not record.timing.overrun


@pytest.mark.parametrize("filter_class", [PaperFilter, PaperFilterAsPrinted],
                         ids=lambda cls: cls.__name__)
def test_one_fusion_step(benchmark, filter_class):
    update = filter_class(0.8, 34.17, 0.01).update
    gyro, accel, field = fusion_inputs(1)[0]
    q = benchmark(update, gyro, accel, field)
    assert math.fsum(v * v for v in q) == pytest.approx(1.0)


@pytest.mark.parametrize("part", list(SENSOR_PARTS))
def test_one_six_byte_register_read(benchmark, part):
    _, address, register = SENSOR_PARTS[part]
    bus = build_chain(0).rig.uav.i2c(1)
    assert len(benchmark(bus.write_read, address, bytes([register]), 6)) == 6


def test_one_telemetry_packet_end_to_end(benchmark):
    chain = build_chain(0)
    delivered = benchmark.pedantic(send_telemetry, args=(chain, 10), rounds=20)
    assert delivered >= 1
