"""The firmware's sensor reads: a bus error is counted, the bus recovered and the read tried
again, ``READ_RETRIES`` times at most (docs/faults.md)."""

import pytest

from drivers.telemetry import Status
from drivers.uav_firmware import READ_RETRIES, UAVFirmware
from emulator.clock import VirtualClock
from emulator.mcu import MCU

SAMPLE = (10, -20, 256)


class _FlakySensor:
    """A sensor whose first ``failures`` reads raise the NACK's OSError."""

    def __init__(self, failures: int) -> None:
        self.failures = failures
        self.reads = 0

    def read_raw_samples(self, count: int, per_register: bool) -> list[tuple[int, int, int]]:
        self.reads += 1
        if self.reads <= self.failures:
            raise OSError(121, "NACK")
        return [SAMPLE] * count


class _Recovery:
    def __init__(self) -> None:
        self.calls = 0

    def recover(self) -> bool:
        self.calls += 1
        return True


@pytest.mark.parametrize("failures", range(READ_RETRIES + 3))
@pytest.mark.parametrize("with_recovery", [True, False])
def test_a_failed_read_is_counted_recovered_and_retried_a_limited_number_of_times(
        failures, with_recovery):
    mcu = MCU(VirtualClock())
    accel, gyro, mag = _FlakySensor(failures), _FlakySensor(0), _FlakySensor(0)
    recovery = _Recovery() if with_recovery else None
    firmware = UAVFirmware(accel, gyro, mag, None, clock=mcu, delay=mcu,
                           bus_recovery=recovery)
    means, _, status = firmware._acquire()
    attempts = min(failures, READ_RETRIES) + 1
    succeeded = failures <= READ_RETRIES
    assert accel.reads == attempts
    assert firmware.faults.read_errors == {"accel": min(failures, attempts), "gyro": 0,
                                           "mag": 0}
    recovered = min(failures, READ_RETRIES) if with_recovery else 0
    assert firmware.faults.recoveries == recovered and (recovery is None
                                                        or recovery.calls == recovered)
    assert bool(status & Status.BUS_RECOVERED) == (recovered > 0)
    assert bool(status & Status.ACCEL_FAULT) == (not succeeded)
    assert means[0] == (None if not succeeded else tuple(float(v) for v in SAMPLE))
    assert means[1] == means[2] == tuple(float(v) for v in SAMPLE)
