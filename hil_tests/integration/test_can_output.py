"""DroneCAN attitude output on a python-can virtual bus, decoded back with dronecan."""

import itertools
import math
import sys

import can
import pytest
from hypothesis import given
from hypothesis import strategies as st

from emulator.errors import ConfigError
from emulator.rotation import from_euler
from hil.can_bus import open_can_bus
from hil.can_output import AttitudeCANPublisher

from .dronecan_check import (
    FLOAT16_HALF_ULP_BELOW_1,
    aerospace_euler_deg,
    angle_difference_deg,
    decode,
    drain,
    of_type,
    wxyz,
)

SOLUTION = "uavcan.equipment.ahrs.Solution"
RAW_IMU = "uavcan.equipment.ahrs.RawIMU"
MAG = "uavcan.equipment.ahrs.MagneticFieldStrength2"
NODE_STATUS = "uavcan.protocol.NodeStatus"
FRAME_NS = 10_000_000  # 100 Hz
_channels = itertools.count()


@pytest.fixture
def buses():
    """A publisher's bus and a listener's bus on a fresh virtual channel."""
    channel = f"uavhil-test-{next(_channels)}"
    tx = open_can_bus(f"virtual:{channel}")
    rx = can.Bus(interface="virtual", channel=channel)
    yield tx, rx
    tx.shutdown()
    rx.shutdown()


def attitude(pitch_deg, roll_deg, yaw_deg):
    return from_euler(math.radians(pitch_deg), math.radians(roll_deg), math.radians(yaw_deg))


def f16_close(value, expected):
    """Within float16 rounding: half an ulp, 2^-11 relative (subnormals aside)."""
    return abs(value - expected) <= max(abs(expected), 2.0 ** -14) * 2.0 ** -11


ATTITUDES = [  # (pitch, roll, yaw) in degrees
    (0.0, 0.0, 0.0),
    (0.0, 0.0, 179.9), (0.0, 0.0, -179.9), (5.0, -3.0, 179.99), (0.0, 0.0, 180.0),
    (30.0, 0.0, 0.0),      # nose up
    (0.0, 25.0, 0.0),      # right wing down
    (-20.0, -40.0, 95.0), (60.0, 10.0, -45.0),
]


@pytest.mark.parametrize(("pitch", "roll", "yaw"), ATTITUDES)
def test_solution_decodes_to_the_attitude(buses, pitch, roll, yaw):
    tx, rx = buses
    pub = AttitudeCANPublisher(tx, raw_imu=False, magnetic=False)
    q = attitude(pitch, roll, yaw)
    pub.publish(2_500_000_000, q)
    solutions = of_type(decode(drain(rx)), SOLUTION)
    assert len(solutions) == 1
    _, node, _, solution = solutions[0]
    assert node == 42
    assert solution.timestamp.usec == 2_500_000
    got = wxyz(solution)
    w, x, y, z = q
    expected = (w, y, x, -z)  # docs/integration.md: q_ned_frd = (w, y, x, -z)
    sign = 1.0 if sum(a * b for a, b in zip(got, expected, strict=True)) >= 0 else -1.0
    for g, e in zip(got, expected, strict=True):
        assert abs(g - sign * e) <= FLOAT16_HALF_ULP_BELOW_1
    assert abs(math.sqrt(sum(c * c for c in got)) - 1.0) <= 2 * FLOAT16_HALF_ULP_BELOW_1
    r, p, h = aerospace_euler_deg(got)
    assert abs(p - pitch) < 0.1
    assert abs(r - roll) < 0.1
    assert abs(angle_difference_deg(h, -yaw)) < 0.1  # heading is clockwise: -yaw


def test_vectors_arrive_in_forward_right_down_and_dronecan_units(buses):
    tx, rx = buses
    pub = AttitudeCANPublisher(tx, node_id=7, mag_sensor_id=3)
    rate_rfu = (0.10, -0.20, 0.30)        # rad/s
    accel_rfu = (0.50, 1.25, 9.80665)     # m/s^2, specific force: flat reads +g up
    mag_rfu = (0.01, 0.38, -0.26)         # gauss
    pub.publish(40_000_000, (1.0, 0.0, 0.0, 0.0), rate_rfu, accel_rfu, mag_rfu)
    decoded = decode(drain(rx))
    (_, _, _, solution), = of_type(decoded, SOLUTION)
    (_, _, _, raw), = of_type(decoded, RAW_IMU)
    (_, node, _, mag), = of_type(decoded, MAG)
    assert node == 7 and mag.sensor_id == 3

    def frd(v):
        return (v[1], v[0], -v[2])

    for got, sent in ((solution.angular_velocity, rate_rfu), (raw.rate_gyro_latest, rate_rfu),
                      (solution.linear_acceleration, accel_rfu),
                      (raw.accelerometer_latest, accel_rfu), (mag.magnetic_field_ga, mag_rfu)):
        assert all(f16_close(float(g), e) for g, e in zip(got, frd(sent), strict=True))
    assert float(raw.accelerometer_latest[2]) < 0  # still and level: -g on Down
    assert raw.timestamp.usec == 40_000
    assert raw.integration_interval == 0.0  # only the latest samples are valid
    assert list(solution.orientation_covariance) == []  # covariance unknown


def test_quantities_not_supplied_are_nan(buses):
    tx, rx = buses
    AttitudeCANPublisher(tx, raw_imu=False, magnetic=False).publish(0, (1.0, 0.0, 0.0, 0.0))
    (_, _, _, solution), = of_type(decode(drain(rx)), SOLUTION)
    assert all(math.isnan(float(v)) for v in solution.angular_velocity)
    assert all(math.isnan(float(v)) for v in solution.linear_acceleration)


def test_a_listener_receives_every_frame_at_100_hz_on_virtual_time(buses):
    tx, rx = buses
    reader = can.BufferedReader()
    notifier = can.Notifier(rx, [reader], timeout=0.01)
    pub = AttitudeCANPublisher(tx)
    frames = 300  # three seconds of virtual time
    try:
        for k in range(frames):
            pub.publish(k * FRAME_NS, attitude(2.0, -1.0, 170.0 + 0.05 * k),
                        (0.0, 0.0, 0.01), (0.0, 0.0, 9.80665), (0.0, 0.38, -0.26))
        received = []
        while len(received) < pub.frames_sent:
            msg = reader.get_message(timeout=2.0)
            assert msg is not None, f"listener stopped at {len(received)} of {pub.frames_sent}"
            received.append(msg)
    finally:
        notifier.stop()
    decoded = decode(received)
    for type_name in (SOLUTION, RAW_IMU, MAG):
        stamps = [t for t, _, _, _ in of_type(decoded, type_name)]
        assert len(stamps) == frames
        assert stamps == pytest.approx([k * FRAME_NS / 1e9 for k in range(frames)], abs=1e-9)
    assert pub.transfers_sent[SOLUTION] == frames
    assert pub.send_failures == 0


def test_node_status_once_a_second_with_uptime_health_and_mode(buses):
    tx, rx = buses
    pub = AttitudeCANPublisher(tx, raw_imu=False, magnetic=False)
    for k in range(350):
        if k == 150:
            pub.health = "warning"
            pub.mode = "maintenance"
        pub.publish(k * FRAME_NS, (1.0, 0.0, 0.0, 0.0))
    status = of_type(decode(drain(rx)), NODE_STATUS)
    assert [t for t, _, _, _ in status] == pytest.approx([0.0, 1.0, 2.0, 3.0])
    assert [m.uptime_sec for _, _, _, m in status] == [0, 1, 2, 3]
    assert [(m.health, m.mode) for _, _, _, m in status] == [(0, 0), (0, 0), (1, 2), (1, 2)]
    assert pub.health == "warning" and pub.mode == "maintenance"


def test_heartbeat_without_solutions_and_uptime_from_the_node_start(buses):
    tx, rx = buses
    pub = AttitudeCANPublisher(tx, start_ns=5_000_000_000)
    sent = [pub.tick(t) for t in range(5_000_000_000, 8_500_000_000, 250_000_000)]
    assert sum(1 for n in sent if n) == 4  # 5.0, 6.0, 7.0, 8.0 s
    assert [m.uptime_sec for *_, m in of_type(decode(drain(rx)), NODE_STATUS)] == [0, 1, 2, 3]


def test_identifiers_transfer_ids_and_tail_bytes_follow_dronecan(buses):
    tx, rx = buses
    pub = AttitudeCANPublisher(tx, node_id=42, magnetic=False)
    for k in range(40):
        pub.publish(k * FRAME_NS, (1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 9.8))
    frames = drain(rx)
    by_type: dict[int, list[can.Message]] = {}
    for msg in frames:
        assert msg.arbitration_id & 0x7F == 42         # source node
        assert not msg.arbitration_id & 0x80           # message, not service
        by_type.setdefault((msg.arbitration_id >> 8) & 0xFFFF, []).append(msg)
    assert set(by_type) == {1000, 1003, 341}           # Solution, RawIMU, NodeStatus IDs
    assert {m.arbitration_id >> 24 for m in by_type[1000]} == {16}  # priority
    for type_id in (1000, 1003):
        transfers, current = [], []
        for msg in by_type[type_id]:
            current.append(msg.data[-1])
            if msg.data[-1] & 0x40:                    # end of transfer
                transfers.append(current)
                current = []
        assert [t[0] & 0x1F for t in transfers] == [k % 32 for k in range(40)]
        for tails in transfers:
            assert len(tails) > 1                      # both are multi-frame transfers
            assert tails[0] & 0x80 and not any(t & 0x80 for t in tails[1:])
            assert [bool(t & 0x20) for t in tails] == [i % 2 == 1 for i in range(len(tails))]
            assert len({t & 0x1F for t in tails}) == 1


def test_a_corrupted_frame_fails_dronecans_transfer_crc(buses):
    import dronecan

    tx, rx = buses
    AttitudeCANPublisher(tx, raw_imu=False, magnetic=False).publish(0, attitude(10, 20, 30))
    frames = [m for m in drain(rx) if (m.arbitration_id >> 8) & 0xFFFF == 1000]
    frames[1].data[0] ^= 0x01
    with pytest.raises(dronecan.transport.TransferError, match="CRC"):
        decode(frames)


def test_send_failures_are_counted_and_warned_once():
    class RefusingBus(can.BusABC):
        channel_info = "refusing"

        def __init__(self):
            super().__init__(channel="refusing")

        def send(self, msg, timeout=None):
            raise can.CanOperationError("transmit buffer full")

        def _recv_internal(self, timeout):
            return None, False

    bus = RefusingBus()
    pub = AttitudeCANPublisher(bus, raw_imu=False, magnetic=False)
    with pytest.warns(RuntimeWarning, match="could not be sent"):
        assert pub.publish(0, (1.0, 0.0, 0.0, 0.0)) == 0
    pub.publish(FRAME_NS, (1.0, 0.0, 0.0, 0.0))
    assert pub.frames_sent == 0
    assert pub.send_failures > 5
    assert isinstance(pub.last_send_error, can.CanOperationError)
    bus.shutdown()


@pytest.mark.parametrize(("kwargs", "argument"), [
    ({"node_id": 0}, "node_id"), ({"node_id": 128}, "node_id"), ({"node_id": True}, "node_id"),
    ({"mag_sensor_id": 256}, "mag_sensor_id"), ({"priority": 32}, "priority"),
    ({"status_priority": -1}, "status_priority"), ({"start_ns": -1}, "start_ns"),
    ({"send_timeout_s": -0.1}, "send_timeout_s"),
])
def test_bad_configuration_is_refused(buses, kwargs, argument):
    with pytest.raises(ConfigError, match=f"^{argument}="):
        AttitudeCANPublisher(buses[0], **kwargs)


def test_missing_inputs_are_refused_before_anything_is_sent(buses):
    tx, rx = buses
    pub = AttitudeCANPublisher(tx)
    with pytest.raises(ConfigError, match=r"^body_rate_rfu="):
        pub.publish(0, (1.0, 0.0, 0.0, 0.0), accel_rfu=(0, 0, 9.8), mag_rfu_gauss=(0, 0.4, 0))
    with pytest.raises(ConfigError, match=r"^mag_rfu_gauss="):
        pub.publish(0, (1.0, 0.0, 0.0, 0.0), (0, 0, 0), (0, 0, 9.8))
    with pytest.raises(ConfigError, match=r"^accel_rfu="):
        pub.publish(0, (1.0, 0.0, 0.0, 0.0), (0, 0, 0), (0, 9.8), (0, 0.4, 0))
    with pytest.raises(ConfigError, match=r"^t_ns="):
        pub.publish(-1, (1.0, 0.0, 0.0, 0.0), (0, 0, 0), (0, 0, 9.8), (0, 0.4, 0))
    with pytest.raises(ConfigError, match=r"^health="):
        pub.health = "fine"
    assert drain(rx) == [] and pub.frames_sent == 0


def test_without_dronecan_the_error_names_the_extra(buses, monkeypatch):
    monkeypatch.setitem(sys.modules, "dronecan", None)
    with pytest.raises(ImportError, match=r"'dronecan'.*'can' extra.*uav-hil\[can\]"):
        AttitudeCANPublisher(buses[0])


component = st.floats(-1.0, 1.0, allow_nan=False)
vector = st.tuples(*[st.floats(-60.0, 60.0, allow_nan=False)] * 3)


@given(st.tuples(component, component, component, component).filter(
    lambda q: sum(c * c for c in q) > 1e-2), vector, vector, vector)
def test_any_frame_set_decodes_back_within_float16_rounding(q, rate, accel, mag):
    channel = f"uavhil-test-{next(_channels)}"
    tx = open_can_bus(f"virtual:{channel}")
    rx = can.Bus(interface="virtual", channel=channel)
    try:
        AttitudeCANPublisher(tx).publish(123_456_789, q, rate, accel, mag)
        decoded = decode(drain(rx))
    finally:
        tx.shutdown()
        rx.shutdown()
    assert [name for _, _, name, _ in decoded] == [SOLUTION, RAW_IMU, MAG, NODE_STATUS]
    (_, _, _, solution), (_, _, _, raw), (_, _, _, field), _ = decoded
    n = math.sqrt(sum(c * c for c in q))
    w, x, y, z = (c / n for c in q)
    sign = 1.0 if w >= 0 else -1.0
    expected = (sign * w, sign * y, sign * x, -sign * z)
    assert all(abs(g - e) <= FLOAT16_HALF_ULP_BELOW_1
               for g, e in zip(wxyz(solution), expected, strict=True))
    for got, sent in ((raw.rate_gyro_latest, rate), (raw.accelerometer_latest, accel),
                      (field.magnetic_field_ga, mag)):
        frd = (sent[1], sent[0], -sent[2])
        assert all(f16_close(float(g), e) for g, e in zip(got, frd, strict=True))
