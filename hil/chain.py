"""The whole chain on one rig: UAV firmware on its emulated MCU, ground station, PC decoder.

:func:`build_chain` is the composition root of a bench run: it builds the paper rig, gives the
UAV an MCU of the chosen timing profile (its cost table, its IIC master's bus timing), builds
the drivers over the HAL, the UAV firmware with the profile's acquisition, the ground station
firmware running in the ground radio's IRQ handler on its own timeline, and the PC's decoder
on the serial port.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from drivers.acquisition import mean_filter
from drivers.adxl345 import ADXL345Driver
from drivers.ground_station import GroundStation
from drivers.hmc5883l import HMC5883LDriver
from drivers.l3g4200d import L3G4200DDriver
from drivers.nrf24l01 import NRF24L01Driver, RadioSettings
from drivers.radio_link import PAPER_LINK
from drivers.uav_firmware import (
    AcquisitionPlan,
    Calibration,
    FirmwareSettings,
    FrameRecord,
    SensorRates,
    UAVFirmware,
)
from emulator.mcu import MCU
from emulator.rigs import Rig, paper_rig
from emulator.world import STANDARD_GRAVITY, Airframe, Mount
from hil.pc_link import TelemetryMonitor
from hil.profiles import PAPER, SENSORS, TimingProfile

I2C_TIMEOUT_US = 2000.0  # the firmware's IIC master gives up on a slave stretching SCL longer


def firmware_settings(profile: TimingProfile, frame_rate_hz: float = 100.0,
                      link: RadioSettings | None = None) -> FirmwareSettings:
    """The firmware build a timing profile describes."""
    acq = profile.acquisition
    return FirmwareSettings(
        frame_period_ns=round(1e9 / frame_rate_hz),
        acquisition=AcquisitionPlan(
            read_mode=acq.read_mode,
            mean_samples=tuple(int(acq.mean_samples[s]) for s in SENSORS),
            mag_mode=acq.mag_mode, mag_wait=acq.mag_wait, mean_window=acq.mean_window),
        sensors=SensorRates(accel_hz=acq.odr_hz.accel, gyro_hz=acq.odr_hz.gyro,
                            mag_hz=acq.odr_hz.mag),
        accel_mag_attitude=profile.compute.accel_mag_attitude,
        gradient=profile.compute.gradient,
        radio=link or PAPER_LINK)


@dataclass
class Chain:
    """A rig with its firmware running."""

    rig: Rig
    profile: TimingProfile
    mcu: MCU
    uav: UAVFirmware
    ground: GroundStation
    monitor: TelemetryMonitor = field(default_factory=TelemetryMonitor)
    received: list = field(default_factory=list)
    can: Any = None

    def frame(self) -> FrameRecord:
        """One UAV frame, then whatever the PC has received by then."""
        record = self.uav.frame()
        self.received.extend(self.monitor.feed(self.rig.pc_port.read()))
        if self.can is not None:
            t_ns = record.timing.start_ns + record.acquisition_ns + record.fusion_ns
            g = STANDARD_GRAVITY
            a = record.accel_g
            self.can.publisher.publish(t_ns, record.quaternion, record.gyro_rad_s,
                                       (a[0] * g, a[1] * g, a[2] * g), record.mag_gauss)
        return record

    def attach_can(self, output: Any) -> None:
        """Publish every frame's attitude on CAN (``hil.can_options.open_can_output``)."""
        self.can = output

    def drain_pc(self) -> None:
        self.received.extend(self.monitor.feed(self.rig.pc_port.read()))


def build_chain(seed: int = 0, profile: TimingProfile = PAPER, *, frame_rate_hz: float = 100.0,
                link: RadioSettings | None = None, distance_m: float = 100.0,
                mount: Mount | None = None, airframe: Airframe | None = None,
                calibration: Calibration | None = None, ideal: bool = False,
                boot: bool = True) -> Chain:
    """The paper's chain with ``profile``'s firmware build (booted unless ``boot=False``)."""
    rig = paper_rig(seed, mount=mount, ideal=ideal, distance_m=distance_m,
                    ground_timeline="local")
    if airframe is not None:
        rig.world.airframe = airframe
    mcu = profile.mcu(rig.clock, mean_filter=mean_filter)
    bus = rig.uav.i2c(1)
    bus.set_timing(profile.bus.timing(mcu))
    uav_board, ground_board = rig.uav, rig.ground
    accel = ADXL345Driver(bus, delay=mcu)
    gyro = L3G4200DDriver(bus, delay=mcu, clock=mcu)
    mag = HMC5883LDriver(bus, delay=mcu, clock=mcu)
    radio = NRF24L01Driver(uav_board.spi(0).device(0), uav_board.pin("NRF_CE"),
                           uav_board.pin("NRF_IRQ"), delay=mcu, clock=mcu)
    settings = firmware_settings(profile, frame_rate_hz, link)
    bus.set_timeout(I2C_TIMEOUT_US)
    uav = UAVFirmware(accel, gyro, mag, radio, clock=mcu, delay=mcu, compute=mcu,
                      settings=settings, calibration=calibration, bus_recovery=bus)
    ground_radio = NRF24L01Driver(ground_board.spi(0).device(0), ground_board.pin("NRF_CE"),
                                  ground_board.pin("NRF_IRQ"), delay=ground_board,
                                  clock=ground_board)
    ground = GroundStation(ground_radio, ground_board.uart(1), settings.radio)
    chain = Chain(rig, profile, mcu, uav, ground)
    if boot:
        boot_chain(chain)
    return chain


def boot_chain(chain: Chain) -> None:
    """Boot the ground station (and hook its IRQ handler), then the UAV."""
    ground_board = chain.rig.ground
    chain.ground.boot()
    clock = ground_board.clock
    # the handler runs at the board's own time now (what schedule_after(0, ...) gives), put
    # straight into the queue of the clock that fires it (a local timeline's shared clock,
    # never ahead of the local time), without an Event: nobody cancels it
    call_at, service = getattr(clock, "shared", clock).call_at, chain.ground.service
    ground_board.pin("NRF_IRQ").on_edge(
        lambda _pin, _level: call_at(clock.now_ns, service), "falling")
    chain.uav.boot()
