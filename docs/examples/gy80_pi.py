"""Bring up a GY-80 and an nRF24L01+ on a Raspberry Pi through the bench's HAL, or on the emulator.

On the Pi (docs/integration.md, "Real boards", has the wiring and setup):

    python3 gy80_pi.py                      # /dev/i2c-1, /dev/spidev0.0, CE GPIO25, IRQ GPIO24
    python3 gy80_pi.py --samples 500 --rate 100

The same script against the emulated UAV board of ``emulator.rigs.paper_rig()``:

    python3 gy80_pi.py --emulate

Both run the same code below: the Linux backend of the HAL (``drivers.linux``) over smbus2 and
spidev -- on the Pi the real libraries, on the emulator the board's smbus2/spidev-compatible
front ends -- and GPIO lines for the radio's CE and IRQ. Everything after ``open_*_platform``
talks only to ``drivers.hal`` objects, as the project's firmware does.

What it does: checks each chip's identity (ADXL345 DEVID 0xE5 at 0x53, L3G4200D WHO_AM_I 0xD3
at 0x69, HMC5883L "H43" at 0x1E) and that the radio holds what is written to it; configures the
sensors for a 100 Hz loop; then reads accelerometer, gyroscope and magnetometer at ``--rate``,
prints them in g, deg/s and gauss, and sends each sample's raw counts as one 32-byte
nRF24L01+ packet at 250 kbps without acknowledgement, waiting for TX_DS on the IRQ line.
"""

from __future__ import annotations

import argparse
import math
import struct
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, TextIO

from drivers.hal import Clock, Delay, GPIOLine, I2CMaster, Platform, SPIDevice, is_nack
from drivers.linux import LinuxGPIO, LinuxI2C, LinuxSPI, LinuxTime

STANDARD_GRAVITY = 9.80665

# ADXL345 (datasheets/adxl345.md): DEVID §1.1; BW_RATE 0x0A = 100 Hz §4.1; DATA_FORMAT 0x0B =
# full resolution, +-16 g, right-justified §2.3/§3.2; POWER_CTL 0x08 = measure §4.6; data
# 0x32-0x37 little-endian, 256 LSB/g in full resolution §3.1.
ADXL345_ADDRESS, ADXL345_DEVID, ADXL345_ID = 0x53, 0x00, b"\xe5"
ADXL345_SETUP = ((0x2C, 0x0A), (0x31, 0x0B), (0x2D, 0x08))
ADXL345_DATA, ADXL345_LSB_PER_G = 0x32, 256.0

# L3G4200D (datasheets/l3g4200d.md): WHO_AM_I §1; CTRL_REG1 0x0F = 100 Hz, all axes, normal
# mode §3.1/§5.1; CTRL_REG4 0x80 = block data update, +-250 dps, little-endian §3.4; data
# 0x28-0x2D read with the auto-increment bit 7 of the sub-address §2.1; 8.75 mdps/digit §5.4.
L3G4200D_ADDRESS, L3G4200D_WHO_AM_I, L3G4200D_ID = 0x69, 0x0F, b"\xd3"
L3G4200D_SETUP = ((0x20, 0x0F), (0x23, 0x80))
L3G4200D_DATA, L3G4200D_AUTO_INCREMENT, L3G4200D_DPS_PER_LSB = 0x28, 0x80, 0.00875

# HMC5883L (datasheets/hmc5883l.md): identification "H43" at 0x0A §1.1; CRA 0x18 = 1 sample,
# 75 Hz §2.1; CRB 0x20 = 1090 LSB/gauss §2.2; mode 0x00 = continuous §2.3; data 0x03-0x08
# big-endian in X, Z, Y order, -4096 on overflow §2.4.
HMC5883L_ADDRESS, HMC5883L_IDA, HMC5883L_ID = 0x1E, 0x0A, b"H43"
HMC5883L_SETUP = ((0x00, 0x18), (0x01, 0x20), (0x02, 0x00))
HMC5883L_DATA, HMC5883L_LSB_PER_GAUSS, HMC5883L_OVERFLOW = 0x03, 1090.0, -4096

# nRF24L01+ (datasheets/nrf24l01.md): commands §1.3; CONFIG 0x0E = CRC 2 bytes, powered up,
# transmitter §2.2; EN_AA 0 = no acknowledgement §2.3; SETUP_AW 3 = 5-byte address §2.5;
# SETUP_RETR 0 §2.6; RF_CH §2.7; RF_SETUP 0x26 = 250 kbps, 0 dBm §2.8; STATUS TX_DS/MAX_RT are
# write-1-to-clear and hold IRQ low §2.9; CE pulse >= 10 us, settling 130 us §3.3.
R_REGISTER, W_REGISTER, W_TX_PAYLOAD, FLUSH_TX, NOP = 0x00, 0x20, 0xA0, 0xE1, 0xFF
CONFIG, EN_AA, SETUP_AW, SETUP_RETR, RF_CH, RF_SETUP, STATUS = 0x00, 0x01, 0x03, 0x04, 0x05, \
    0x06, 0x07
TX_DS, MAX_RT = 0x20, 0x10
RADIO_SETUP = ((EN_AA, 0x00), (SETUP_RETR, 0x00), (SETUP_AW, 0x03), (RF_CH, 76),
               (RF_SETUP, 0x26), (STATUS, TX_DS | MAX_RT), (CONFIG, 0x0E))
PAYLOAD_BYTES = 32
POWER_UP_US = 5000        # Tpd2stby is 1.5 ms with a crystal; RF24 waits 5 ms (§3.2, §3.3)
CE_PULSE_US = 15          # Thce >= 10 us
TX_TIMEOUT_US = 10_000    # 130 us settling + 1316 us on air for 32 bytes at 250 kbps (§4.4)
IRQ_POLL_US = 20
SETTLE_US = 300_000       # L3G4200D turn-on (about 100 ms, §5.2) and HMC5883L's 2/ODR (§2.3)


class BringUpError(Exception):
    """A chip is missing, answers with the wrong identity, or does not hold what is written."""


@dataclass(frozen=True)
class Sample:
    """One reading of the three sensors, in the body axes of an aligned GY-80 (X right,
    Y forward, Z up) and SI units (field in gauss); ``sent`` says whether the radio's TX_DS came."""

    t_ns: int
    raw: tuple[int, ...]
    specific_force_mps2: tuple[float, float, float]
    rate_rps: tuple[float, float, float]
    field_gauss: tuple[float, float, float]
    sent: bool


# -- the two platforms ----------------------------------------------------------------------------
def open_linux_platform(i2c_bus: int = 1, spi_bus: int = 0, spi_device: int = 0,
                        gpiochip: str = "/dev/gpiochip0", ce_line: int = 25,
                        irq_line: int = 24) -> Platform:
    """The Raspberry Pi: /dev/i2c-N, /dev/spidevB.D (SPI mode 0, 8 MHz), CE and IRQ lines."""
    host = LinuxTime()
    return Platform(
        i2c={i2c_bus: LinuxI2C(i2c_bus)},
        spi={(spi_bus, spi_device): LinuxSPI(spi_bus, spi_device, mode=0, hz=8_000_000)},
        pins={"NRF_CE": LinuxGPIO(gpiochip, ce_line, "out", consumer="nrf24-ce"),
              "NRF_IRQ": LinuxGPIO(gpiochip, irq_line, "in", consumer="nrf24-irq")},
        delay=host, clock=host)


def open_emulated_platform(board: Any, i2c_bus: int = 1, spi_bus: int = 0,
                           spi_device: int = 0) -> Platform:
    """An emulated board through the same Linux backend, over its smbus2/spidev front ends."""
    spidev = board.spidev()
    spidev.open(spi_bus, spi_device)
    return Platform(
        i2c={i2c_bus: LinuxI2C(i2c_bus, smbus=board.smbus(i2c_bus))},
        spi={(spi_bus, spi_device): LinuxSPI(spi_bus, spi_device, mode=0, hz=8_000_000,
                                             spi=spidev)},
        pins={"NRF_CE": board.pin("NRF_CE"), "NRF_IRQ": board.pin("NRF_IRQ")},
        delay=board, clock=board)


# -- the GY-80 ------------------------------------------------------------------------------------
def check_identity(i2c: I2CMaster, part: str, address: int, register: int,
                   expected: bytes) -> None:
    try:
        got = i2c.write_read(address, bytes((register,)), len(expected))
    except OSError as exc:
        if is_nack(exc):
            raise BringUpError(f"no {part} answered at 0x{address:02X} (NACK): check power, "
                               "SDA/SCL and that I2C is enabled") from exc
        raise
    if got != expected:
        raise BringUpError(f"the chip at 0x{address:02X} is not an {part}: identity reads "
                           f"{got.hex()}, expected {expected.hex()}")


def configure(i2c: I2CMaster, address: int, writes: Sequence[tuple[int, int]]) -> None:
    for register, value in writes:
        i2c.write(address, bytes((register, value)))


def bring_up_gy80(i2c: I2CMaster) -> None:
    check_identity(i2c, "ADXL345", ADXL345_ADDRESS, ADXL345_DEVID, ADXL345_ID)
    check_identity(i2c, "L3G4200D", L3G4200D_ADDRESS, L3G4200D_WHO_AM_I, L3G4200D_ID)
    check_identity(i2c, "HMC5883L", HMC5883L_ADDRESS, HMC5883L_IDA, HMC5883L_ID)
    configure(i2c, ADXL345_ADDRESS, ADXL345_SETUP)
    configure(i2c, L3G4200D_ADDRESS, L3G4200D_SETUP)
    configure(i2c, HMC5883L_ADDRESS, HMC5883L_SETUP)


def read_gy80(i2c: I2CMaster) -> tuple[tuple[int, ...], tuple[float, ...], tuple[float, ...],
                                      tuple[float, ...]]:
    """Raw counts (accel, gyro, mag in X, Y, Z) and the three vectors in SI units / gauss."""
    accel = struct.unpack("<3h", i2c.write_read(ADXL345_ADDRESS, bytes((ADXL345_DATA,)), 6))
    gyro = struct.unpack("<3h", i2c.write_read(
        L3G4200D_ADDRESS, bytes((L3G4200D_DATA | L3G4200D_AUTO_INCREMENT,)), 6))
    mx, mz, my = struct.unpack(">3h", i2c.write_read(HMC5883L_ADDRESS,
                                                     bytes((HMC5883L_DATA,)), 6))
    mag = (mx, my, mz)
    force = tuple(c / ADXL345_LSB_PER_G * STANDARD_GRAVITY for c in accel)
    rate = tuple(math.radians(c * L3G4200D_DPS_PER_LSB) for c in gyro)
    field = tuple(math.nan if c == HMC5883L_OVERFLOW else c / HMC5883L_LSB_PER_GAUSS
                  for c in mag)
    return accel + gyro + mag, force, rate, field


# -- the nRF24L01+ --------------------------------------------------------------------------------
def radio_register(spi: SPIDevice, register: int) -> int:
    return spi.transfer(bytes((R_REGISTER | register, NOP)))[1]


def bring_up_radio(spi: SPIDevice, ce: GPIOLine, delay: Delay) -> None:
    ce.value = 0
    for register, value in RADIO_SETUP:
        spi.transfer(bytes((W_REGISTER | register, value)))
        if register not in (STATUS, CONFIG):
            got = radio_register(spi, register)
            if got != value:
                raise BringUpError(f"no nRF24L01+ on SPI: register 0x{register:02X} reads "
                                   f"0x{got:02X} after writing 0x{value:02X}; check CSN, "
                                   "MOSI/MISO/SCK and its 3.3 V supply")
    spi.transfer(bytes((FLUSH_TX,)))
    delay.delay_us(POWER_UP_US)


def send_packet(spi: SPIDevice, ce: GPIOLine, irq: GPIOLine, delay: Delay,
                payload: bytes) -> bool:
    """Upload, pulse CE, wait for IRQ; True if TX_DS came. Flags are cleared either way."""
    spi.transfer(bytes((W_TX_PAYLOAD,)) + payload)
    ce.value = 1
    delay.delay_us(CE_PULSE_US)
    ce.value = 0
    waited = CE_PULSE_US
    while irq.value and waited < TX_TIMEOUT_US:
        delay.delay_us(IRQ_POLL_US)
        waited += IRQ_POLL_US
    status = spi.transfer(bytes((W_REGISTER | STATUS, TX_DS | MAX_RT)))[0]
    if not status & TX_DS:
        spi.transfer(bytes((FLUSH_TX,)))
    return bool(status & TX_DS)


# -- the loop -------------------------------------------------------------------------------------
def run(platform: Platform, samples: int, rate_hz: float, out: TextIO) -> list[Sample]:
    """Bring everything up, then read ``samples`` samples at ``rate_hz``, printing each."""
    (i2c,) = platform.i2c.values()
    (spi,) = platform.spi.values()
    ce, irq = platform.pins["NRF_CE"], platform.pins["NRF_IRQ"]
    delay: Delay = platform.delay
    clock: Clock = platform.clock
    bring_up_gy80(i2c)
    bring_up_radio(spi, ce, delay)
    delay.delay_us(SETTLE_US)
    period_ns = round(1e9 / rate_hz)
    print("t_ms      ax_g    ay_g    az_g   gx_dps  gy_dps  gz_dps    mx_G    my_G    mz_G  tx",
          file=out)
    taken: list[Sample] = []
    next_ns = clock.monotonic_ns()
    start_ns = next_ns
    for seq in range(samples):
        t_ns = clock.monotonic_ns()
        raw, force, rate, field = read_gy80(i2c)
        payload = struct.pack("<H9h", seq & 0xFFFF, *raw).ljust(PAYLOAD_BYTES, b"\0")
        sent = send_packet(spi, ce, irq, delay, payload)
        taken.append(Sample(t_ns, raw, force, rate, field, sent))
        g = tuple(f / STANDARD_GRAVITY for f in force)
        dps = tuple(math.degrees(r) for r in rate)
        print(f"{(t_ns - start_ns) / 1e6:8.1f} " + " ".join(f"{v:7.3f}" for v in g) + " "
              + " ".join(f"{v:7.2f}" for v in dps) + " "
              + " ".join(f"{v:7.3f}" for v in field) + ("  ok" if sent else "  --"), file=out)
        next_ns += period_ns
        wait_ns = next_ns - clock.monotonic_ns()
        if wait_ns > 0:
            delay.delay_us(wait_ns / 1000)
    sent_count = sum(s.sent for s in taken)
    print(f"{len(taken)} samples, {sent_count} packets sent, {len(taken) - sent_count} without "
          "TX_DS" + ("" if sent_count == len(taken) else " (check the IRQ line and CE wiring)"),
          file=out)
    return taken


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--emulate", action="store_true",
                        help="run on the emulated UAV board of emulator.rigs.paper_rig()")
    parser.add_argument("--seed", type=int, default=0, help="rig seed with --emulate")
    parser.add_argument("--samples", type=int, default=100, help="samples to read (100)")
    parser.add_argument("--rate", type=float, default=50.0, help="sample rate in Hz (50)")
    parser.add_argument("--i2c-bus", type=int, default=1, help="N of /dev/i2c-N (1)")
    parser.add_argument("--spi", default="0.0", help="B.D of /dev/spidevB.D (0.0)")
    parser.add_argument("--gpiochip", default="/dev/gpiochip0", help="GPIO character device")
    parser.add_argument("--ce", type=int, default=25, help="GPIO line of the radio's CE (25)")
    parser.add_argument("--irq", type=int, default=24, help="GPIO line of the radio's IRQ (24)")
    return parser


def main(argv: Sequence[str] | None = None, *, board: Any = None,
         out: TextIO = sys.stdout) -> int:
    """Run the bring-up; ``board`` replaces the rig's UAV board with --emulate."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.samples < 1 or not 0 < args.rate <= 1000:
        parser.error("--samples must be >= 1 and --rate between 0 and 1000 Hz")
    try:
        spi_bus, spi_device = (int(p) for p in args.spi.split("."))
    except ValueError:
        parser.error(f"--spi {args.spi!r}: expected B.D, e.g. 0.0")
    try:
        if args.emulate:
            if board is None:
                from emulator.rigs import paper_rig  # only the emulated run needs the emulator

                board = paper_rig(seed=args.seed).uav
            platform = open_emulated_platform(board, args.i2c_bus, spi_bus, spi_device)
        else:
            platform = open_linux_platform(args.i2c_bus, spi_bus, spi_device, args.gpiochip,
                                           args.ce, args.irq)
    except OSError as exc:
        print(f"gy80_pi: cannot open the buses ({exc}); are I2C and SPI enabled?",
              file=sys.stderr)
        return 1
    try:
        run(platform, args.samples, args.rate, out)
    except BringUpError as exc:
        print(f"gy80_pi: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
