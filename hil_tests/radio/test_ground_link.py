"""The ground link end to end without the chips: telemetry packets over the calibrated channel,
CRC-checked at the ground, forwarded in UART frames at 115200 baud, decoded on the PC, where the
losses counted by sequence number are exactly the packets the air corrupted."""

import math

from drivers.telemetry import PAYLOAD_SIZE, FrameEncoder, pack_telemetry
from emulator.uart import UART
from hil.pc_link import TelemetryMonitor

from .air_rig import ADDRESS, air_packet, link
from .esb_bits import accepted, esb_packet, payload_of

FRAME_NS = 10_000_000  # 100 Hz


def test_pc_counts_the_packets_lost_on_the_air():
    channel, uav, ground = link(300.0, seed=9)
    clock = channel.clock
    station_uart, pc_uart = UART(clock, "ground"), UART(clock, "pc")
    station_uart.connect(pc_uart)
    encoder, monitor = FrameEncoder(), TelemetryMonitor()
    samples = []
    forwarded = 0
    packets = 3000
    for seq in range(65536 - packets // 2, 65536 + packets // 2):  # across the wrap
        angle = 30.0 * math.sin(seq / 40.0)
        bits, nbits = esb_packet(ADDRESS, pack_telemetry(seq, angle, -angle, 180.0 - angle))
        channel.transmit(air_packet(uav, clock.now_ns, bits, nbits))
        clock.advance(FRAME_NS // 2)
        rx = ground.received[-1]
        if accepted(rx.bits, nbits, ADDRESS):
            station_uart.write(encoder.encode(payload_of(rx.bits, len(ADDRESS), PAYLOAD_SIZE)))
            forwarded += 1
        clock.advance(FRAME_NS // 2)
        samples += monitor.feed(pc_uart.read())
    samples += monitor.flush()
    good = [accepted(rx.bits, rx.packet.nbits, ADDRESS) for rx in ground.received]
    first, last = good.index(True), len(good) - 1 - good[::-1].index(True)
    # Losses before the first and after the last good packet leave no gap to count.
    lost_between = good[first:last + 1].count(False)
    assert lost_between > 20 and len(samples) == forwarded == good.count(True)
    assert monitor.air.lost == lost_between and monitor.air.restarts == 0
    assert monitor.decoder.sequence.lost == 0 and monitor.decoder.corrupt == 0
    assert all(abs(s.pitch_deg + s.roll_deg) < 0.011 for s in samples)
