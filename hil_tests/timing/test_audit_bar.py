"""The audit's measured budget reproduces the paper, and its what-ifs move for the right reason.

Each test runs the real audit (the whole chain: firmware on the MCU model, chips on the buses,
radio link, ground station) on a few frames.
"""

import pytest

from hil.audit import AuditOptions, run_audit

# The paper's figures (paper/NOTES.md section 7) that the measured budget must reproduce.
PAPER_ACQUISITION_MS = 6.2  # one sensor acquisition + mean filtering
PAPER_ATTITUDE_MS = 0.96  # one attitude solution
PAPER_PERIOD_MS = 10.0  # 100 Hz
FRAMES = 8


def audit(**options):
    return run_audit(AuditOptions(frames=options.pop("frames", FRAMES), **options))


@pytest.fixture(scope="module")
def paper():
    return audit()


def test_the_paper_profile_measures_the_paper_acquisition_time(paper):
    assert paper.acquisition_ms == pytest.approx(PAPER_ACQUISITION_MS, rel=0.05)
    # acquisition is the bus and the mean filter: every transaction is counted in it
    assert paper.bus_ms + paper.mean_filter_ms + paper.acquisition_wait_ms == \
        pytest.approx(paper.acquisition_ms)
    assert paper.acquisition_wait_ms == pytest.approx(0.0, abs=1e-6)


def test_the_paper_profile_measures_the_paper_attitude_solution_time(paper):
    assert paper.fusion_ms == pytest.approx(PAPER_ATTITUDE_MS, rel=0.05)
    # the attitude solution as the profile builds it: calibration, the fusion step and the
    # section 3.3 attitude, each run once per frame
    names = {r.name: r for r in paper.routines}
    assert paper.profile.compute.accel_mag_attitude
    parts = ("calibrate", "attitude", "accel_mag_attitude")
    assert all(names[n].calls_per_frame == 1 for n in parts)
    assert sum(names[n].per_frame_ms for n in parts) == pytest.approx(paper.fusion_ms)


def test_the_paper_profile_runs_a_100_hz_frame_without_overrun(paper):
    assert paper.frame_period_ms == pytest.approx(PAPER_PERIOD_MS)
    assert paper.overruns == 0
    assert paper.busy_max_ms < paper.frame_period_ms
    assert paper.slack_ms > 0
    assert paper.effective_rate_hz == pytest.approx(1000 / PAPER_PERIOD_MS, rel=1e-4)


def test_the_measured_budget_agrees_with_the_prediction_on_the_paper_profile(paper):
    assert paper.acquisition_ms == pytest.approx(paper.predicted.acquisition_ms, rel=1e-4)
    assert paper.fusion_ms == pytest.approx(paper.predicted.fusion_ms, rel=1e-4)
    for group in paper.transactions:
        assert group.each_ms == pytest.approx(group.analytic_each_ms, rel=1e-4)


def test_the_radio_budget_is_its_spi_load_and_the_wait_for_tx_ds(paper):
    r = paper.radio
    # no ACK on the paper's link: TX settling (130 us, nrf24l01.md 3.3) and one packet on air
    assert r.settle_ms == pytest.approx(0.130)
    assert r.tx_ds_wait_ms == pytest.approx(r.settle_ms + r.on_air_ms)
    assert r.spi_ms + r.tx_ds_wait_ms + r.notice_ms == pytest.approx(r.radio_ms, abs=1e-6)
    assert r.radio_ms == pytest.approx(r.analytic_ms, rel=0.01)
    # 10-byte payload, 5-byte address, CRC-16, ShockBurst format: 144 bits at 250 kbps
    assert r.on_air_ms == pytest.approx(8 * (1 + 5 + 10 + 2) / 250_000 * 1e3)


def test_the_uart_frame_is_its_bytes_times_ten_bits_at_115200(paper):
    u = paper.uart
    assert u.bytes_per_frame == 17  # sync 2, LEN 1, SEQ 2, payload 10, CRC 2
    assert u.frame_ms == pytest.approx(17 * 10 / 115_200 * 1e3)
    assert u.received_by_pc == u.forwarded > 0


def test_doubling_the_mean_samples_adds_bus_time_and_no_fusion_time(paper):
    n = int(paper.profile.acquisition.mean_samples.accel)
    doubled = audit(mean_samples=2 * n)
    assert doubled.bus_ms == pytest.approx(2 * paper.bus_ms, rel=1e-4)
    assert doubled.transactions_per_frame == tuple(2 * c for c in paper.transactions_per_frame)
    assert doubled.fusion_ms == pytest.approx(paper.fusion_ms, abs=1e-6)
    assert doubled.radio_ms == pytest.approx(paper.radio_ms, abs=1e-6)


def test_hardware_iic_at_400_khz_cuts_acquisition(paper):
    fast = audit(i2c="hw-400k")
    assert fast.acquisition_ms < 0.7 * paper.acquisition_ms
    # the same transactions, each shorter: SCL at 400 kHz instead of the delay loop's pace
    assert [(g.device, g.count, g.scl_clocks) for g in fast.transactions] == \
        [(g.device, g.count, g.scl_clocks) for g in paper.transactions]
    assert all(f.each_ms < p.each_ms for f, p in zip(fast.transactions, paper.transactions,
                                                     strict=True))
    assert fast.fusion_ms == pytest.approx(paper.fusion_ms, abs=1e-6)


def test_the_m4f_fpu_cuts_fusion_by_an_order_of_magnitude(paper):
    m4 = audit(cpu="stm32f407-168", float_precision="single")
    assert m4.fusion_ms < paper.fusion_ms / 10
    # the delay loop tuned at 72 MHz clocks the bus past the sensors' 400 kHz on the M4F
    assert any("400 kHz" in w for w in m4.warnings)


def test_an_added_radio_retry_shows_its_cost():
    # at 800 m the channel loses enough packets that retransmissions happen in a few frames
    one = audit(retries=1, distance_m=800.0, frames=30)
    none = audit(retries=0, distance_m=800.0, frames=30)
    r = one.radio
    assert r.retransmits > 0 and none.radio.retransmits == 0
    # each retry: ARD (1500 us) + TX settling (130 us) + the packet again (nrf24l01.md 4.5)
    assert r.per_retry_ms == pytest.approx(1.5 + 0.13 + r.on_air_ms)
    assert r.per_retry_measured_ms == pytest.approx(r.per_retry_ms, rel=1e-3)
    assert r.by_retransmits[1] - r.by_retransmits[0] == pytest.approx(r.per_retry_ms, rel=0.01)
    assert r.attempts > 1 and r.retry_cost_ms > 0
    assert r.worst_ms >= r.first_try_ms + r.per_retry_ms
    assert one.radio_ms > none.radio_ms


def test_the_acknowledged_link_costs_a_turnaround_and_the_ack(paper):
    acked = audit(retries=0)
    r = acked.radio
    # Enhanced ShockBurst adds the 9-bit control field; then RX settling and the ACK on air
    assert r.on_air_ms == pytest.approx(paper.radio.on_air_ms + 9 / 250_000 * 1e3)
    assert r.ack_ms == pytest.approx(8 * (1 + 5 + 2) / 250_000 * 1e3 + 9 / 250_000 * 1e3)
    assert r.first_try_ms - paper.radio.radio_ms == pytest.approx(
        (r.on_air_ms - paper.radio.on_air_ms) + 0.130 + r.ack_ms, rel=0.01)


@pytest.mark.parametrize("profile", ["paper", "h1"])
def test_transaction_and_line_level_iic_agree(profile):
    """The paper's acquisition over the real chips and drivers, decoded from SCL/SDA or not."""
    transactions = audit(profile=profile, frames=2)
    lines = audit(profile=profile, frames=2, lines=True)
    assert lines.acquisition_ms == pytest.approx(transactions.acquisition_ms, rel=0.02)
    assert lines.busy_ms == pytest.approx(transactions.busy_ms, rel=0.02)
    assert [(g.device, g.action, g.count, g.scl_clocks) for g in lines.transactions] == \
        [(g.device, g.action, g.count, g.scl_clocks) for g in transactions.transactions]
