"""The CAN options of a ``uavhil`` command, and the output they open.

``add_can_arguments(parser)`` adds ``--can [INTERFACE:CHANNEL]`` (alone: the virtual bus
``virtual:uavhil``), ``--can-log FILE`` (implies ``--can``) and ``--can-node-id``;
``open_can_output(args)`` turns them into a running :class:`CANOutput`, or None when CAN output
was not asked for. A command's frame loop then calls ``output.publisher.publish(...)`` once per
frame and closes the output at the end (it is a context manager).
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass
from types import TracebackType

import can

from emulator.errors import ConfigError

from .can_bus import DEFAULT_CAN_SPEC, LOG_FORMATS, CANLog, open_can_bus
from .can_output import AttitudeCANPublisher


def add_can_arguments(parser: argparse.ArgumentParser) -> None:
    group = parser.add_argument_group("CAN output (DroneCAN attitude, docs/integration.md)")
    group.add_argument("--can", nargs="?", const=DEFAULT_CAN_SPEC, default=None,
                       metavar="INTERFACE:CHANNEL",
                       help="publish the attitude on this python-can bus, e.g. socketcan:can0 "
                            f"(alone: {DEFAULT_CAN_SPEC}, the in-process virtual bus)")
    group.add_argument("--can-log", metavar="FILE", default=None,
                       help="record every CAN frame, on virtual time, in FILE ("
                            + ", ".join(LOG_FORMATS) + " by extension); implies --can")
    group.add_argument("--can-node-id", type=int, default=42, metavar="ID",
                       help="the bench's DroneCAN node ID, 1-127 (default 42)")


@dataclass
class CANOutput:
    """An open bus, its publisher and the optional log; ``close()`` ends all three."""

    bus: can.BusABC
    publisher: AttitudeCANPublisher
    log: CANLog | None

    def close(self) -> None:
        if self.log is not None:
            self.log.close()
        self.bus.shutdown()

    def __enter__(self) -> CANOutput:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()


def open_can_output(args: argparse.Namespace, start_ns: int = 0) -> CANOutput | None:
    """The CAN output ``args`` ask for, or None. Bad values raise :class:`ConfigError`."""
    spec = args.can if args.can is not None else (DEFAULT_CAN_SPEC if args.can_log else None)
    if spec is None:
        return None
    node_id = args.can_node_id
    if not isinstance(node_id, int) or not 1 <= node_id <= 127:
        raise ConfigError("--can-node-id", node_id, "a DroneCAN node ID from 1 to 127")
    log = CANLog(args.can_log) if args.can_log else None
    bus = None
    try:
        bus = open_can_bus(spec, option="--can")
        publisher = AttitudeCANPublisher(bus, node_id=node_id, log=log, start_ns=start_ns)
    except BaseException:
        if log is not None:
            log.close()
        if bus is not None:
            bus.shutdown()
        raise
    return CANOutput(bus, publisher, log)
