"""A firmware-like workload on a faulted paper rig: what it observed, as one digest.

Every 10 ms it reads the three sensors' data registers (recovering the IIC bus when arbitration
is lost) and the radio's STATUS over SPI, sends a telemetry frame to the PC over the ground UART
and a packet over the radio channel between two recording radios; everything it sees (bytes,
errors, receptions, times) goes into a SHA-256 digest.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

from drivers.adxl345 import ADXL345Driver
from drivers.hmc5883l import HMC5883LDriver
from drivers.l3g4200d import L3G4200DDriver
from drivers.telemetry import encode_frame
from emulator.i2c import ArbitrationLostError
from emulator.rigs import paper_rig
from hil.faults import install_faults, validate_fault
from hil.scenario import Scenario, parse_scenario
from hil_tests.radio.air_rig import ADDRESS, Recorder, air_packet
from hil_tests.radio.esb_bits import esb_packet

DOCS = Path(__file__).resolve().parents[2] / "docs" / "faults.md"
READS = ((0x53, 0x32), (0x69, 0xA8), (0x1E, 0x03))  # data registers, 6 bytes each
FRAME_NS = 10_000_000


class SPILoopback:
    """A device that is not a radio, for a chip select: it answers each byte with its
    complement."""

    def spi_select(self) -> None:
        """Nothing to do at the start of a frame."""

    def spi_exchange(self, data: bytes) -> bytes:
        return bytes(b ^ 0xFF for b in data)

    def spi_deselect(self) -> None:
        """Nothing to do at the end of a frame."""


def example_scenario() -> Scenario:
    """The worked example of docs/faults.md, validated."""
    import tomllib

    text = DOCS.read_text(encoding="utf-8")
    block = text.split("```toml\n", 1)[1].split("```", 1)[0]
    return parse_scenario(tomllib.loads(text and block), str(DOCS), validate_fault)


def faulted_rig(scenario: Scenario, seed: int):
    rig = paper_rig(seed)
    registry = install_faults(rig, scenario.faults, seed)
    return rig, registry


def run(scenario: Scenario, seed: int, duration_s: float = 10.0) -> tuple[str, dict[str, int]]:
    rig, registry = faulted_rig(scenario, seed)
    uav_radio = Recorder("uav").attach_to(rig.channel)
    ground_radio = Recorder("ground").attach_to(rig.channel)
    bus = rig.uav.i2c(1)
    bus.set_timeout(20_000)
    ADXL345Driver(bus, delay=rig.uav).configure()
    L3G4200DDriver(bus, delay=rig.uav, clock=rig.uav).configure()
    HMC5883LDriver(bus, delay=rig.uav, clock=rig.uav).configure(rate_hz=75.0)
    spi = rig.uav.spi(0).device(0)
    uart = rig.ground.uart(1)
    digest = hashlib.sha256()
    frames = round(duration_s * 1e9 / FRAME_NS)
    for frame in range(frames):
        due = (frame + 1) * FRAME_NS
        for address, register in READS:
            try:
                digest.update(bus.write_read(address, bytes((register,)), 6))
            except ArbitrationLostError:
                digest.update(b"arbitration %d" % bus.recover())
            except OSError as error:
                digest.update(b"errno %d" % error.errno)
        digest.update(spi.transfer(bytes((0x07, 0xFF))))  # R_REGISTER STATUS on the radio
        uart.write(encode_frame(frame & 0xFFFF, bytes(16)))
        bits, nbits = esb_packet(ADDRESS, frame.to_bytes(4, "big"), pid=frame % 4)
        rig.channel.transmit(air_packet(uav_radio, rig.clock.now_ns, bits, nbits))
        if rig.clock.now_ns < due:
            rig.clock.advance_to(due)
        digest.update(rig.pc_port.read())
        digest.update(rig.clock.now_ns.to_bytes(8, "big"))
    for reception in ground_radio.received:
        digest.update(reception.bits)
        digest.update(repr(reception.power_dbm).encode())
    return digest.hexdigest(), registry.injected
