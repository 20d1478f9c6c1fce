"""``uavhil bench``: the figures it prints and writes, and the ones the models fix exactly."""

import json

import pytest

from emulator import soft_i2c
from hil.cli import main
from hil.profiles import PAPER, SENSOR_PARTS, predict


@pytest.fixture(scope="module")
def bench_json(tmp_path_factory):
    path = tmp_path_factory.mktemp("bench") / "bench.json"
    assert main(["bench", "--quick", "--json", str(path)]) == 0
    return json.loads(path.read_text())


def test_bench_writes_the_headline_figures_and_the_host(bench_json):
    assert bench_json["realtime_factor"] > 0 and bench_json["fusion_us_per_sample"] > 0
    assert bench_json["fusion_as_printed_us_per_sample"] > 0
    assert bench_json["ahrs_madgwick_us_per_sample"] > 0  # ahrs is a test dependency
    assert bench_json["ahrs_madgwick_over_paper_filter"] == pytest.approx(
        bench_json["ahrs_madgwick_us_per_sample"] / bench_json["fusion_us_per_sample"])
    assert set(bench_json["i2c_read6_us"]) == {part for part, _, _ in SENSOR_PARTS.values()}
    assert bench_json["telemetry_packet_us"] > 0
    assert {"wall_s", "machine", "python", "cpu_count"} <= set(bench_json["host"])


def test_the_chain_keeps_100_hz_while_it_is_timed(bench_json):
    chain = bench_json["chain"]
    period_s = PAPER.frame_period_us / 1e6
    assert chain["sim_s"] == pytest.approx(chain["frames"] * period_s, abs=1e-6)
    assert chain["realtime_factor"] == pytest.approx(chain["sim_s"] / chain["wall_s"], rel=0.5)


def test_the_chain_does_every_register_access_of_the_paper_profile(bench_json):
    """36 transactions a frame: two samples of each sensor, six 1-byte register reads each
    (the GY-80 style acquisition of the paper profile, timing-notes 1.6 H2)."""
    budget = predict(PAPER)
    reads = sum(line.count for line in budget.lines if "register read" in line.item)
    assert bench_json["chain"]["i2c_transactions_per_frame"] == reads == 36


def test_a_six_byte_read_spends_the_modelled_bus_time(bench_json):
    timing = PAPER.bus.timing(PAPER.mcu())
    expected_us = soft_i2c.transaction_ps(timing, "register_read", data_bytes=6) / 1e6
    for part, _, _ in SENSOR_PARTS.values():
        assert bench_json["bus"][part]["virtual_us"] == pytest.approx(expected_us, abs=1e-3)


def test_the_table_names_every_figure(capsys, tmp_path):
    assert main(["bench", "--quick"]) == 0
    out = capsys.readouterr().out
    for text in ("real-time factor", "target >= 100 x", "fusion.PaperFilter ",
                 "fusion.PaperFilterAsPrinted", "ahrs.filters.Madgwick", "ADXL345", "L3G4200D",
                 "HMC5883L", "Telemetry packet end to end"):
        assert text in out
