"""SPI faults (bit errors, floating MISO) and UART line faults (framing, drops, corruption)."""

import pytest

from drivers.adxl345 import ADXL345Driver, WrongChipError
from drivers.telemetry import encode_frame
from emulator.chips.adxl345 import ADXL345
from emulator.clock import VirtualClock
from emulator.errors import ConfigError
from emulator.faults import (
    CorruptedBytes,
    DroppedBytes,
    FaultTiming,
    FloatingMISO,
    FramingErrors,
    SPIBitErrors,
)
from emulator.spi import SPIBus
from emulator.uart import UART, UARTFormat
from hil.pc_link import FrameDecoder

MS = 1_000_000


def _spi_accel():
    clock = VirtualClock()
    bus = SPIBus(clock, hz=5_000_000, mode=3)
    chip = ADXL345(clock, ideal=True)
    bus.attach(0, chip.spi_port(), mode=ADXL345.SPI_MODE)
    return clock, bus, chip


def test_floating_miso_reads_ones_in_its_window_and_the_chip_still_listens():
    clock, bus, chip = _spi_accel()
    driver = ADXL345Driver.over_spi(bus.device(0))
    fault = FloatingMISO(0, FaultTiming(at_s=0.001, for_s=0.001)).install(bus)
    assert driver.probe() == 0xE5
    clock.advance_to(1 * MS)
    with pytest.raises(WrongChipError):
        driver.probe()  # DEVID reads 0xFF
    driver.write_register(0x2C, 0x0A)
    assert chip.regs.peek(0x2C) == 0x0A  # MOSI still reached the chip
    clock.advance_to(2 * MS)
    assert driver.probe() == 0xE5
    assert fault.injected == 2


def test_miso_bit_errors_change_what_the_master_reads_only():
    _, bus, chip = _spi_accel()
    fault = SPIBitErrors(0, line="miso", bits=2, seed=3).install(bus)
    for _ in range(10):
        frame = bus.transfer(0, bytes((0x80 | 0x40 | 0x1E, 0, 0, 0)))  # OFSX..OFSZ and on
        assert sum(bin(b).count("1") for b in frame[1:]) + bin(frame[0] ^ 0xFF).count("1") == 2
    assert fault.injected == 10 and chip.regs.peek(0x1E) == 0


def test_mosi_bit_errors_reach_the_device():
    value_hits = 0
    for seed in range(20):
        _, bus, chip = _spi_accel()
        SPIBitErrors(0, line="mosi", bits=1, seed=seed).install(bus)
        bus.transfer(0, bytes((0x1E, 0x00)))  # write 0 to OFSX, one of its 16 bits flipped
        ofsx = chip.regs.peek(0x1E)
        assert bin(ofsx).count("1") <= 1
        value_hits += ofsx != 0
    assert 4 <= value_hits <= 16  # about half the flips land in the value byte


def test_spi_faults_unwrap_and_check_their_target():
    _, bus, _ = _spi_accel()
    port = bus.attached(0)
    first = FloatingMISO(0).install(bus)
    second = SPIBitErrors(0).install(bus)
    first.remove()
    second.remove()
    assert bus.attached(0) is port
    with pytest.raises(ConfigError):
        FloatingMISO(3).install(bus)
    with pytest.raises(ConfigError):
        SPIBitErrors(0, line="sck")


def _line():
    clock = VirtualClock()
    fmt = UARTFormat(115_200)
    ground, pc = UART(clock, "ground", fmt), UART(clock, "pc", fmt)
    ground.connect(pc)
    return clock, ground, pc


def test_framing_errors_arrive_as_zero_bytes_and_are_counted():
    _, ground, pc = _line()
    fault = FramingErrors(FaultTiming(probability=0.5), seed=2).install(pc)
    ground.write(b"\x55" * 200)
    ground.flush()
    data = pc.read()
    assert len(data) == 200
    assert data.count(0) == fault.injected == pc.framing_errors
    assert 70 < fault.injected < 130


def test_dropped_bytes_leave_gaps_in_time_not_shifted_bytes():
    _, ground, pc = _line()
    byte_ns = UARTFormat(115_200).byte_ps / 1000
    DroppedBytes(FaultTiming(at_s=3.5 * byte_ns / 1e9, for_s=2 * byte_ns / 1e9)).install(pc)
    ground.write(bytes(range(10)))
    ground.flush()
    assert pc.read() == bytes((0, 1, 2, 5, 6, 7, 8, 9))  # bytes 3 and 4 end inside the window


def test_corrupted_bytes_break_the_frame_checksum_and_the_decoder_counts_it():


    _, ground, pc = _line()
    frames = [encode_frame(i, bytes(range(20))) for i in range(50)]
    sent = b"".join(frames)
    fault = CorruptedBytes(bits=1, timing=FaultTiming(probability=0.01), seed=9).install(pc)
    ground.write(sent)
    ground.flush()
    received = pc.read()
    changed = [i for i, (a, b) in enumerate(zip(sent, received, strict=True)) if a != b]
    assert len(changed) == fault.injected > 0
    hit = {i // len(frames[0]) for i in changed}
    decoder = FrameDecoder()
    good = decoder.feed(received) + decoder.flush()
    assert {f.seq for f in good} == set(range(50)) - hit
    assert 0 < decoder.corrupt <= len(hit)  # a hit sync byte is skipped, not a CRC failure
    fault.remove()
    assert pc.rx_faults is None
