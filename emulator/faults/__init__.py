"""Fault injection through every layer of the bench: buses, sensors, radio, UART.

Each fault is a :class:`Fault` with a :class:`FaultTiming` (``at_s``, ``for_s``, ``every_s``,
``probability``), a name and the rig seed (its random streams), ``install(target)`` and
``remove()``, and a count ``injected``. ``FAULT_KINDS`` maps every kind name (as written in a
scenario's ``[[fault]]`` table) to its class; a :class:`FaultRegistry` holds the faults installed
on a rig for the report. docs/faults.md describes each one.
"""

from .base import FAULT_KINDS, Fault
from .i2c import AddressNack, ByteNack, ClockStretch, ReadBitErrors, StuckSDA
from .matrix import fault_matrix
from .radio import BurstLoss, Interference, OutOfRange
from .registers import RegisterDelay, RegisterGarbage, RegisterNack, RegisterStuck, StuckOutput
from .registry import FaultRegistry
from .sensor import BiasStep, BrownOut, Dropout, NoiseBurst, NotAnswering, Saturation
from .spi import FloatingMISO, SPIBitErrors
from .timing import FaultTiming
from .uart import CorruptedBytes, DroppedBytes, FramingErrors

__all__ = [
    "FAULT_KINDS",
    "AddressNack",
    "BiasStep",
    "BrownOut",
    "BurstLoss",
    "ByteNack",
    "ClockStretch",
    "CorruptedBytes",
    "Dropout",
    "DroppedBytes",
    "Fault",
    "FaultRegistry",
    "FaultTiming",
    "FloatingMISO",
    "FramingErrors",
    "Interference",
    "NoiseBurst",
    "NotAnswering",
    "OutOfRange",
    "ReadBitErrors",
    "RegisterDelay",
    "RegisterGarbage",
    "RegisterNack",
    "RegisterStuck",
    "SPIBitErrors",
    "Saturation",
    "StuckOutput",
    "StuckSDA",
    "fault_matrix",
]
