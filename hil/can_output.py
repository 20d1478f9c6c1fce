"""The attitude on CAN: DroneCAN AHRS messages and the node heartbeat, on any python-can bus.

Per frame the publisher sends ``uavcan.equipment.ahrs.Solution`` (orientation, and body rate and
specific force when given) and, if enabled, ``uavcan.equipment.ahrs.RawIMU`` and
``uavcan.equipment.ahrs.MagneticFieldStrength2``; at 1 Hz of virtual time it sends
``uavcan.protocol.NodeStatus``. Messages are built from the ``dronecan`` package's DSDL types and
split into CAN frames by its own transfer code (transfer CRC seeded with the data type
signature, tail bytes with start/end/toggle bits and a 5-bit transfer ID per message type).

Axes and units are DroneCAN's (NED earth frame, Forward-Right-Down body; rad/s, m/s^2, gauss):
:mod:`hil.can_conventions` converts from the bench's ENU / Right-Forward-Up. A quantity not
supplied is sent as NaN. ``dronecan`` is imported when the first publisher is made; without it
an ImportError names the bench's ``can`` extra.
"""

from __future__ import annotations

import importlib
import math
import warnings
from collections.abc import Sequence
from types import ModuleType
from typing import Any

import can

from emulator.errors import ConfigError

from .can_bus import CANLog
from .can_conventions import quaternion_ned_frd, vector_frd

EXTRA_HINT = "pip install 'uav-hil[can]' (or pip install dronecan)"

# UAVCAN v0 transfer priorities: 0 is the most urgent, 31 the least.
PRIORITY_MEDIUM = 16
PRIORITY_LOW = 24

HEALTH = {"ok": 0, "warning": 1, "error": 2, "critical": 3}
MODES = {"operational": 0, "initialization": 1, "maintenance": 2, "software_update": 3,
         "offline": 7}
NODE_STATUS_PERIOD_NS = 1_000_000_000
NAN3 = (math.nan, math.nan, math.nan)


def load_dronecan() -> ModuleType:
    """The ``dronecan`` package, or an ImportError saying how to install it."""
    try:
        return importlib.import_module("dronecan")
    except ImportError as exc:
        raise ImportError(f"DroneCAN output needs the 'dronecan' package, part of the bench's "
                          f"'can' extra: {EXTRA_HINT}") from exc


class _Subject:
    """One message type on the bus: its message object, reused, and its transfer ID counter."""

    __slots__ = ("message", "priority", "transfer_id", "transfers")

    def __init__(self, message: Any, priority: int) -> None:
        self.message = message
        self.priority = priority
        self.transfer_id = 0
        self.transfers = 0

    def frames(self, transport: ModuleType, node_id: int) -> list[Any]:
        transfer = transport.Transfer(transfer_id=self.transfer_id, source_node_id=node_id,
                                      payload=self.message, transfer_priority=self.priority)
        self.transfer_id = (self.transfer_id + 1) & 0x1F
        self.transfers += 1
        return transfer.to_frames()


class _Floats:
    """A fixed-size float16 array of a message; values equal to the last ones are not re-encoded
    (dronecan converts every float it is given, and a held attitude repeats them)."""

    __slots__ = ("array", "last")

    def __init__(self, array: Any) -> None:
        self.array = array
        self.last = [array[i] for i in range(len(array))]

    def set(self, values: tuple[float, ...]) -> None:
        last = self.last
        for i, v in enumerate(values):
            old = last[i]
            if v is not old and v != old:
                self.array[i] = v
                last[i] = v


def _vector(name: str, value: Sequence[float] | None) -> tuple[float, float, float] | None:
    if value is None:
        return None
    try:
        x, y, z = (float(v) for v in value)
    except (TypeError, ValueError):
        raise ConfigError(name, value, "three numbers in body axes (right, forward, up)") from None
    return x, y, z


def _choice(argument: str, value: str, allowed: dict[str, int]) -> int:
    if value not in allowed:
        raise ConfigError(argument, value, "one of " + ", ".join(repr(k) for k in allowed))
    return allowed[value]


def _priority(argument: str, value: int) -> int:
    if not isinstance(value, int) or isinstance(value, bool) or not 0 <= value <= 31:
        raise ConfigError(argument, value, "a transfer priority from 0 (most urgent) to 31")
    return value


class AttitudeCANPublisher:
    """Publishes the attitude module's output as a DroneCAN node on a python-can bus.

    ``node_id`` is the node's DroneCAN ID (1-127). With ``raw_imu`` each ``publish`` also sends
    RawIMU (it then needs ``body_rate_rfu`` and ``accel_rfu``), with ``magnetic`` it sends
    MagneticFieldStrength2 (it then needs ``mag_rfu_gauss``). Every frame also goes to ``log``
    if one is given. ``start_ns`` is the virtual time the node started (uptime counts from it).
    """

    def __init__(self, bus: can.BusABC, node_id: int = 42, raw_imu: bool = True,
                 magnetic: bool = True, *, log: CANLog | None = None, mag_sensor_id: int = 0,
                 start_ns: int = 0, priority: int = PRIORITY_MEDIUM,
                 status_priority: int = PRIORITY_LOW, send_timeout_s: float = 0.0) -> None:
        if not isinstance(node_id, int) or isinstance(node_id, bool) or not 1 <= node_id <= 127:
            raise ConfigError("node_id", node_id, "a DroneCAN node ID from 1 to 127")
        if not isinstance(mag_sensor_id, int) or not 0 <= mag_sensor_id <= 255:
            raise ConfigError("mag_sensor_id", mag_sensor_id, "an integer from 0 to 255")
        if not isinstance(start_ns, int) or start_ns < 0:
            raise ConfigError("start_ns", start_ns, "a virtual time >= 0 in integer ns")
        if not isinstance(send_timeout_s, int | float) or not send_timeout_s >= 0:
            raise ConfigError("send_timeout_s", send_timeout_s, "a time >= 0 in seconds")
        dronecan = load_dronecan()
        self._transport = dronecan.transport
        ahrs = dronecan.uavcan.equipment.ahrs
        priority = _priority("priority", priority)
        self.bus = bus
        self.node_id = node_id
        self.log = log
        self.send_timeout_s = send_timeout_s
        self.start_ns = start_ns
        self._solution = _Subject(ahrs.Solution(), priority)
        self._raw_imu = _Subject(ahrs.RawIMU(), priority) if raw_imu else None
        self._magnetic = _Subject(ahrs.MagneticFieldStrength2(sensor_id=mag_sensor_id),
                                  priority) if magnetic else None
        solution = self._solution.message
        self._orientation = _Floats(solution.orientation_xyzw)
        self._solution_rate = _Floats(solution.angular_velocity)
        self._solution_accel = _Floats(solution.linear_acceleration)
        if self._raw_imu is not None:
            raw = self._raw_imu.message
            raw.integration_interval = 0.0  # only the latest samples are valid (DSDL comment)
            self._raw_rate = _Floats(raw.rate_gyro_latest)
            self._raw_accel = _Floats(raw.accelerometer_latest)
        if self._magnetic is not None:
            self._field = _Floats(self._magnetic.message.magnetic_field_ga)
        self._status = _Subject(dronecan.uavcan.protocol.NodeStatus(),
                                _priority("status_priority", status_priority))
        self._next_status_ns = start_ns
        self._health = HEALTH["ok"]
        self._mode = MODES["operational"]
        self.frames_sent = 0
        self.send_failures = 0
        self.last_send_error: can.CanError | None = None

    # -- node state -------------------------------------------------------------------------------
    @property
    def health(self) -> str:
        return next(k for k, v in HEALTH.items() if v == self._health)

    @health.setter
    def health(self, value: str) -> None:
        self._health = _choice("health", value, HEALTH)

    @property
    def mode(self) -> str:
        return next(k for k, v in MODES.items() if v == self._mode)

    @mode.setter
    def mode(self, value: str) -> None:
        self._mode = _choice("mode", value, MODES)

    @property
    def transfers_sent(self) -> dict[str, int]:
        """Transfers sent so far, by DroneCAN message type name."""
        subjects = (self._solution, self._raw_imu, self._magnetic, self._status)
        return {str(self._transport.get_dronecan_data_type(s.message)): s.transfers
                for s in subjects if s is not None}

    # -- publishing -------------------------------------------------------------------------------
    def publish(self, t_ns: int, quaternion_wxyz_enu: Sequence[float],
                body_rate_rfu: Sequence[float] | None = None,
                accel_rfu: Sequence[float] | None = None,
                mag_rfu_gauss: Sequence[float] | None = None) -> int:
        """Send one frame's messages stamped ``t_ns`` (virtual time); return the CAN frames sent.

        ``quaternion_wxyz_enu`` rotates Right-Forward-Up body vectors into ENU; the vectors are
        body rate (rad/s), specific force (m/s^2) and magnetic field (gauss) in RFU axes.
        """
        if not isinstance(t_ns, int) or t_ns < 0:
            raise ConfigError("t_ns", t_ns, "a virtual time >= 0 in integer ns")
        q = quaternion_ned_frd(quaternion_wxyz_enu)
        rate = _vector("body_rate_rfu", body_rate_rfu)
        accel = _vector("accel_rfu", accel_rfu)
        mag = _vector("mag_rfu_gauss", mag_rfu_gauss)
        if self._raw_imu is not None and (rate is None or accel is None):
            missing = "body_rate_rfu" if rate is None else "accel_rfu"
            raise ConfigError(missing, None, "a 3-vector in body axes when raw_imu=True")
        if self._magnetic is not None and mag is None:
            raise ConfigError("mag_rfu_gauss", None, "a 3-vector in gauss when magnetic=True")
        rate_frd = NAN3 if rate is None else vector_frd(rate)
        accel_frd = NAN3 if accel is None else vector_frd(accel)
        usec = t_ns // 1000

        self._solution.message.timestamp.usec = usec
        self._orientation.set((q[1], q[2], q[3], q[0]))
        self._solution_rate.set(rate_frd)
        self._solution_accel.set(accel_frd)
        sent = self._send(t_ns, self._solution)

        if self._raw_imu is not None:
            self._raw_imu.message.timestamp.usec = usec
            self._raw_rate.set(rate_frd)
            self._raw_accel.set(accel_frd)
            sent += self._send(t_ns, self._raw_imu)

        if self._magnetic is not None:
            self._field.set(vector_frd(mag))
            sent += self._send(t_ns, self._magnetic)

        return sent + self.tick(t_ns)

    def tick(self, t_ns: int) -> int:
        """Send NodeStatus if a 1 Hz slot has come; return the CAN frames sent."""
        if t_ns < self._next_status_ns:
            return 0
        uptime_ns = t_ns - self.start_ns
        status = self._status.message
        status.uptime_sec = uptime_ns // NODE_STATUS_PERIOD_NS
        status.health = self._health
        status.mode = self._mode
        self._next_status_ns = (self.start_ns + (uptime_ns // NODE_STATUS_PERIOD_NS + 1)
                                * NODE_STATUS_PERIOD_NS)
        return self._send(t_ns, self._status)

    def _send(self, t_ns: int, subject: _Subject) -> int:
        timestamp = t_ns / 1e9
        sent = 0
        for frame in subject.frames(self._transport, self.node_id):
            msg = can.Message(timestamp=timestamp, arbitration_id=frame.message_id,
                              is_extended_id=True, data=frame.bytes)
            if self.log is not None:
                self.log.write(msg)
            try:
                self.bus.send(msg, timeout=self.send_timeout_s)
            except can.CanError as exc:
                self._failed(exc)
            else:
                sent += 1
        self.frames_sent += sent
        return sent

    def _failed(self, exc: can.CanError) -> None:
        if self.send_failures == 0:
            warnings.warn(f"CAN bus {self.bus.channel_info}: a frame could not be sent ({exc}); "
                          "counting further failures in send_failures", RuntimeWarning,
                          stacklevel=4)
        self.send_failures += 1
        self.last_send_error = exc
