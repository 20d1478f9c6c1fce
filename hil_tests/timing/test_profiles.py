"""The paper profile: the models give the paper's timing; the what-ifs move the right way."""

import io
import tokenize
from pathlib import Path

import pytest

from emulator.errors import ConfigError
from hil import profiles
from hil.profiles import PAPER, SENSOR_PARTS, SENSORS, predict, what_if

from .helpers import BlockChip, line_master, mean_filter, transaction_bus

# Targets from the paper (paper/NOTES.md section 7), compared with what the models compute.
PAPER_ACQUISITION_MS = 6.2  # "one sensor acquisition + mean filtering (72 MHz, soft IIC)"
PAPER_ATTITUDE_MS = 0.96  # "one attitude solution (beta 0.8)"
PAPER_RATE_HZ = 100


@pytest.fixture(scope="module")
def paper_budget():
    return predict(PAPER, mean_filter=mean_filter)


def test_paper_profile_gives_the_paper_acquisition_time(paper_budget):
    assert paper_budget.acquisition_ms == pytest.approx(PAPER_ACQUISITION_MS, rel=0.05)


# timing-notes 2.3: the instruction-level cycle data are accurate to about +-15-25 %.
CYCLE_DATA_ACCURACY = 0.15


def test_paper_profile_attitude_time_is_within_the_accuracy_of_the_cycle_data(paper_budget):
    assert paper_budget.fusion_ms == pytest.approx(PAPER_ATTITUDE_MS, rel=CYCLE_DATA_ACCURACY)


def test_paper_profile_gives_the_paper_attitude_time_within_5_percent(paper_budget):
    assert paper_budget.fusion_ms == pytest.approx(PAPER_ATTITUDE_MS, rel=0.05)


def test_the_chosen_compute_hypothesis_is_the_closest_to_the_paper(paper_budget):
    for name in ("s1", "s2", "s3", "s4", "s5", "s5-printed", "s5-tilt"):
        fusion = predict(profiles.profile(name)).fusion_ms
        assert abs(fusion - PAPER_ATTITUDE_MS) > abs(paper_budget.fusion_ms - PAPER_ATTITUDE_MS)


def test_paper_profile_fits_a_100_hz_frame_with_slack(paper_budget):
    assert paper_budget.frame_period_ns == pytest.approx(1e9 / PAPER_RATE_HZ)
    assert paper_budget.slack_ms > 0
    assert not any("overrun" in w for w in paper_budget.warnings)


def test_budget_lines_add_up_and_name_each_transaction(paper_budget):
    acquisition = [line for line in paper_budget.lines if line.part == "acquisition"]
    assert sum(line.total_ns for line in acquisition) / 1e6 == \
        pytest.approx(paper_budget.acquisition_ms)
    reads = [line for line in acquisition if "register read" in line.item]
    assert [line.count for line in reads] == [6 * PAPER.acquisition.mean_samples[s]
                                              for s in SENSORS]
    assert all(line.scl_clocks == 36 for line in reads)  # one 1-byte register read


def test_every_profile_is_computed_from_the_models():
    for name, profile in profiles.PROFILES.items():
        budget = predict(profile, mean_filter=mean_filter)
        assert budget.acquisition_ms > 0 and budget.fusion_ms > 0, name


def test_the_rejected_acquisition_hypotheses_miss_the_paper_figure():
    """H1 as stated (5 bursts), H3 and H4 overshoot, H5 undershoots; H1' also fits."""
    for name in ("h1", "h3", "h4", "h5"):
        acq = predict(profiles.profile(name), mean_filter=mean_filter).acquisition_ms
        assert abs(acq / PAPER_ACQUISITION_MS - 1) > 0.05, name
    fifo = predict(profiles.profile("h1-fifo"), mean_filter=mean_filter).acquisition_ms
    assert fifo == pytest.approx(PAPER_ACQUISITION_MS, rel=0.05)


def test_doubling_the_mean_samples_adds_bus_time_and_no_fusion_time(paper_budget):
    n = int(PAPER.acquisition.mean_samples.accel)
    doubled = predict(what_if(PAPER, mean_samples=2 * n), mean_filter=mean_filter)
    assert doubled.fusion_ms == pytest.approx(paper_budget.fusion_ms)
    bus = sum(x.total_ns for x in paper_budget.lines if "read" in x.item)
    bus2 = sum(x.total_ns for x in doubled.lines if "read" in x.item)
    assert bus2 == pytest.approx(2 * bus)


def test_hardware_iic_at_400_khz_cuts_acquisition(paper_budget):
    fast = predict(what_if(PAPER, i2c="hw-400k"), mean_filter=mean_filter)
    assert fast.acquisition_ms < 0.7 * paper_budget.acquisition_ms
    assert fast.fusion_ms == pytest.approx(paper_budget.fusion_ms)
    assert fast.scl_hz == (400_000, 400_000)


def test_the_m4f_fpu_cuts_single_precision_fusion_by_an_order_of_magnitude(paper_budget):
    m4_single = predict(what_if(PAPER, cpu="stm32f407-168", float_precision="single"))
    assert m4_single.fusion_ms < paper_budget.fusion_ms / 10
    # the paper's code as it is on the M4F: its float arithmetic moves to the FPU while its
    # double libm calls stay in software, so it gains more than the clock ratio but far less
    # than the all-single build
    m4_same = predict(what_if(PAPER, cpu="stm32f407-168"))
    ratio = paper_budget.fusion_ms / m4_same.fusion_ms
    assert 168 / 72 < ratio < paper_budget.fusion_ms / m4_single.fusion_ms / 3
    # all-double code gains little more than the clock ratio (double stays in software)
    s5 = predict(profiles.profile("s5"))
    s5_m4 = predict(what_if(profiles.profile("s5"), cpu="stm32f407-168"))
    assert 168 / 72 * 0.9 < s5.fusion_ms / s5_m4.fusion_ms < 4


def test_float_precision_moves_the_paper_build_the_right_way(paper_budget):
    # the paper's build calls the double libm from float code: single-precision libm calls
    # save time, double arithmetic throughout costs far more, and acquisition does not move
    single = predict(what_if(PAPER, float_precision="single"))
    double = predict(what_if(PAPER, float_precision="double"))
    assert single.fusion_ms < 0.8 * paper_budget.fusion_ms
    assert double.fusion_ms > 1.3 * paper_budget.fusion_ms
    assert single.acquisition_ms == pytest.approx(paper_budget.acquisition_ms, rel=0.03)


def test_the_gy80_loop_on_a_faster_cpu_overclocks_the_sensors():
    budget = predict(what_if(PAPER, cpu="stm32f407-168"))
    assert max(budget.scl_hz) > 400_000
    assert any("400 kHz" in w for w in budget.warnings)


def test_the_paper_bus_is_within_the_sensors_scl_limit(paper_budget):
    assert max(paper_budget.scl_hz) <= 400_000


def test_transaction_and_line_level_agree_on_the_paper_profile():
    """The paper's acquisition (N rounds of 6 one-byte register reads per sensor), both ways."""
    mcu_t = PAPER.mcu()
    mcu_l = PAPER.mcu()
    addresses = [address for _, address, _ in SENSOR_PARTS.values()]
    tx = transaction_bus(mcu_t, PAPER.bus, {a: BlockChip(mcu_t.clock) for a in addresses})
    _, master = line_master(mcu_l, PAPER.bus, {a: BlockChip(mcu_l.clock) for a in addresses})
    for bus in (tx, master):
        for _ in range(int(PAPER.acquisition.mean_samples.accel)):
            for _, address, register in SENSOR_PARTS.values():
                for offset in range(6):
                    bus.write_read(address, bytes(((register & 0x7F) + offset,)), 1)
    assert mcu_l.clock.now_ns == pytest.approx(mcu_t.clock.now_ns, rel=0.02)
    modelled = sum(x.total_ns for x in predict(PAPER).lines if "register read" in x.item)
    assert mcu_t.clock.now_ns == pytest.approx(modelled, rel=1e-6)


def test_profile_names_and_what_if_options_are_checked():
    with pytest.raises(ConfigError, match="profile"):
        profiles.profile("papper")
    with pytest.raises(ConfigError, match="i2c"):
        what_if(PAPER, i2c="hw-1m")
    with pytest.raises(ConfigError, match="cpu"):
        what_if(PAPER, cpu="stm32f103-48")
    with pytest.raises(ConfigError, match="float"):
        what_if(PAPER, float_precision="half")
    with pytest.raises(ConfigError, match="mean_samples"):
        what_if(PAPER, mean_samples=0)


_MODEL_FILES = ("emulator/mcu.py", "emulator/opcount.py", "emulator/soft_i2c.py",
                "emulator/i2c_lines.py", "hil/costs.py", "hil/profiles.py", "drivers/soft_i2c.py")
_PAPER_RESULTS = {6.2, 0.96, 0.007, 0.019, 11793, 0.317, 1.392, 6200, 960}


@pytest.mark.parametrize("path", _MODEL_FILES)
def test_no_paper_result_is_typed_into_the_model(path):
    source = (Path(__file__).resolve().parents[2] / path).read_text()
    numbers = {float(t.string.replace("_", "")) for t in
               tokenize.generate_tokens(io.StringIO(source).readline)
               if t.type == tokenize.NUMBER and not t.string.startswith("0x")}
    assert not numbers & _PAPER_RESULTS
