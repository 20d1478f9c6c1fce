"""``uavhil audit``: the printed budget, its JSON, the what-ifs and bad options."""

import json

import pytest

from hil import cli
from hil.audit import AuditOptions, run_audit
from hil.profiles import PROFILES

REQUIRED_KEYS = {"acquisition_ms", "fusion_ms", "frame_period_ms", "frame_busy_ms",
                 "mean_samples", "overruns", "transactions", "radio_ms", "uart_ms", "slack_ms",
                 "skew_ms", "profile", "what_ifs"}


def _run(capsys, *argv):
    code = cli.main(["audit", *argv])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_the_command_prints_the_measured_budget_and_writes_its_json(capsys, tmp_path):
    path = tmp_path / "audit.json"
    code, out, err = _run(capsys, "--frames", "4", "--json", str(path))
    assert code == 0 and err == ""
    data = json.loads(path.read_text())
    assert set(data) >= REQUIRED_KEYS
    # every grouped transaction of the representative frame is printed with its clocks and time
    assert data["transactions"]
    for group in data["transactions"]:
        assert group["label"] in out
        assert f"{group['scl_clocks']} clocks" in group["label"]
    for item in ("mean filter", "calibration", "fusion step", "section 3.3", "SPI:",
                 "wait for TX_DS", "UART", "slack", "overrun", "skew", "analytic"):
        assert item in out, item
    assert data["overruns"] == 0
    assert data["mean_samples"] == {"accel": 2, "gyro": 2, "mag": 2}
    assert data["frame_busy_ms"] == pytest.approx(data["acquisition_ms"] + data["fusion_ms"]
                                                  + data["radio_ms"], rel=1e-6)
    assert data["slack_ms"] == pytest.approx(data["frame_period_ms"] - data["frame_busy_ms"])


def test_the_json_is_the_audit_function_s_result_and_deterministic(capsys, tmp_path):
    first, second = tmp_path / "a.json", tmp_path / "b.json"
    for path in (first, second):
        assert _run(capsys, "--frames", "3", "--seed", "5", "--json", str(path))[0] == 0
    assert first.read_text() == second.read_text()
    data = json.loads(first.read_text())
    direct = run_audit(AuditOptions(frames=3, seed=5))
    assert data["acquisition_ms"] == direct.acquisition_ms
    assert data["fusion_ms"] == direct.fusion_ms


def test_what_ifs_are_applied_and_named(capsys, tmp_path):
    path = tmp_path / "w.json"
    code, out, _ = _run(capsys, "--frames", "2", "--i2c", "hw-400k", "--mean-samples", "3",
                        "--cpu", "stm32f407-168", "--float", "single", "--json", str(path))
    assert code == 0
    data = json.loads(path.read_text())
    assert data["what_ifs"] == {"i2c": "hw-400k", "cpu": "stm32f407-168", "mean-samples": 3,
                                "float": "single"}
    assert data["mean_samples"] == {"accel": 3, "gyro": 3, "mag": 3}
    assert data["cpu"] == "stm32f407-168" and data["arithmetic"] == "fpv4-single"
    assert "hardware IIC 400 kHz" in out


def test_every_profile_can_be_audited(capsys):
    for name in PROFILES:
        code, out, _ = _run(capsys, "--profile", name, "--frames", "1")
        assert code == 0 and f"profile {name} " in out


def test_retries_print_their_cost(capsys):
    code, out, _ = _run(capsys, "--frames", "20", "--retries", "2", "--distance", "800")
    assert code == 0
    assert "Radio retries:" in out and "each retry: +" in out and "worst case" in out


@pytest.mark.parametrize(("argv", "option", "allowed"), [
    (["--i2c", "hw-1m"], "--i2c", "hw-400k"),
    (["--cpu", "stm32f103-48"], "--cpu", "stm32f407-168"),
    (["--mean-samples", "0"], "--mean-samples", "from 1"),
    (["--mean-samples", "two"], "--mean-samples", "from 1"),
    (["--float", "half"], "--float", "double"),
    (["--profile", "papper"], "--profile", "h1-fifo"),
    (["--retries", "16"], "--retries", "0 to 15"),
    (["--frames", "0"], "--frames", "from 1"),
    (["--seed", "-3"], "--seed", ">= 0"),
    (["--distance", "0.5"], "--distance", "1 to 100000"),
    (["--i2c", "hw-400k", "--lines"], "--lines", "soft IIC"),
])
def test_a_bad_option_is_one_line_naming_it_and_what_is_allowed(capsys, argv, option, allowed):
    code, out, err = _run(capsys, *argv)
    assert code == 2 and out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1
    assert lines[0].startswith(f"uavhil audit: {option}=") and allowed in lines[0]


def test_an_unwritable_json_path_is_refused_before_the_run(capsys, tmp_path):
    code, out, err = _run(capsys, "--json", str(tmp_path / "missing" / "x.json"))
    assert code == 2 and out == "" and "--json" in err
