"""Nothing is lost without account: every packet the UAV sends is received or counted lost.

Three layers count independently: the radios (nRF24L01+ statistics), the ground station's
firmware, and the PC, which numbers losses on the air by the telemetry's sequence numbers and
losses on the serial line by the ground station's frame numbers.
"""

from drivers.telemetry import SEQ_MODULUS


def test_every_packet_sent_is_received_or_counted_lost(quick_bench):
    chain, report = quick_bench.bench.chain, quick_bench.report
    sent = report["timing"]["frames"] + sum(r["sent"] for r in report["radio"])
    uav_radio = chain.rig.chips["nrf24l01"].stats
    assert uav_radio.packets_sent == chain.rig.channel.stats.transmissions == sent
    assert chain.uav.seq == sent % SEQ_MODULUS
    air = chain.monitor.air
    assert air.duplicates == air.restarts == 0  # no retransmissions, no reboot
    before_first = chain.received[0].seq  # the count starts at 0 at boot
    after_last = (chain.uav.seq - 1 - chain.received[-1].seq) % SEQ_MODULUS
    assert air.received + air.lost + before_first + after_last == sent


def test_the_pc_counts_the_same_losses_as_the_radios(quick_bench):
    chain, report = quick_bench.bench.chain, quick_bench.report
    sent = chain.rig.chips["nrf24l01"].stats.packets_sent
    ground_radio = chain.rig.chips["nrf24l01_ground"].stats
    air = chain.monitor.air
    not_seen = chain.received[0].seq + (chain.uav.seq - 1 - chain.received[-1].seq) % SEQ_MODULUS
    assert sent - ground_radio.received == air.lost + not_seen
    assert ground_radio.crc_failures <= air.lost + not_seen  # rejected by CRC: among the lost
    assert sum(r["sent"] - r["received"] for r in report["radio"]) <= air.lost + not_seen


def test_the_ground_link_forwards_everything_the_ground_radio_receives(quick_bench):
    chain = quick_bench.bench.chain
    ground = chain.ground.counters
    decoder = chain.monitor.decoder
    assert chain.rig.chips["nrf24l01_ground"].stats.received == ground.received
    assert ground.received == ground.forwarded and ground.too_long == 0
    assert decoder.frames == ground.forwarded == chain.monitor.air.received
    assert chain.monitor.bad_payloads == 0
    assert decoder.corrupt == decoder.bad_length == decoder.skipped_bytes == 0
    assert decoder.sequence.lost == 0 and decoder.pending_bytes == 0
    assert all(r["corrupt_uart_frames"] == 0 for r in quick_bench.report["radio"])
