"""The fixtures of hil.testing behave as docs/hil-suite.md says."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from drivers.telemetry import Status
from emulator.errors import ConfigError
from hil.schema import ScenarioError
from hil.testing import Golden, ScenarioFactory, differences

ROOT = Path(__file__).resolve().parents[2]


def test_rig_defaults_to_the_paper_rig_at_seed_0(rig):
    assert rig.seed == 0
    assert set(rig.chips) >= {"adxl345", "l3g4200d", "hmc5883l", "nrf24l01", "nrf24l01_ground"}
    assert sorted(rig.uav.i2c(1).scan()) == [0x1E, 0x53, 0x69]  # GY-80 addresses


@pytest.mark.hil_rig(seed=7, ideal=True)
def test_rig_takes_its_options_from_the_marker(rig):
    assert rig.seed == 7
    assert rig.chips["l3g4200d"].describe()["ideal"] is True


def test_chain_is_booted_and_uncalibrated_by_default(chain, firmware):
    assert firmware is chain.uav
    first, second = chain.frame(), chain.frame()
    assert (first.seq, second.seq) == (0, 1)
    period = second.timing.start_ns - first.timing.start_ns
    assert period == firmware.settings.frame_period_ns + second.timing.late_ns
    assert not firmware.calibration.complete
    assert not second.status & Status.CALIBRATED


@pytest.mark.hil_chain(seed=2, calibrated={"face_hold_s": 0.5, "gyro_still_s": 0.2,
                                           "mag_tumble_s": 6.0})
def test_chain_is_calibrated_by_the_emulated_procedures_when_marked(chain):
    assert chain.rig.seed == 2
    assert chain.uav.calibration.complete
    assert chain.frame().status & Status.CALIBRATED


@pytest.mark.hil_chain(profile="h1")
def test_chain_takes_a_timing_profile_by_name(chain):
    assert chain.profile.name == "h1"
    assert chain.uav.settings.acquisition.read_mode == "burst"


@pytest.mark.hil_chain(calibrated="yes")
def test_a_bad_calibrated_option_names_itself(request):
    with pytest.raises(ConfigError, match="calibrated='yes' is not allowed"):
        request.getfixturevalue("chain")


@pytest.mark.hil_chain(sed=1)
def test_a_misspelt_marker_option_is_refused_naming_the_allowed_ones(request):
    with pytest.raises(ConfigError, match=r"hil_chain\(sed=...\)=1 is not allowed: an option "
                                          r"of .*calibrated.*seed"):
        request.getfixturevalue("chain")


TOML = """seed = 3
[calibration]
accel = false
gyro = false
mag = false
[radio]
distance_m = 150.0
packets = 40
[[phase]]
name = "still"
kind = "static"
samples = 30
prepare_s = 0.2
"""


def test_scenario_from_toml_and_from_keywords_is_the_same_run(scenario):
    from_toml = scenario(TOML)
    from_keywords = scenario(
        seed=3, calibration={"accel": False, "gyro": False, "mag": False},
        radio={"distance_m": 150.0, "packets": 40},
        phase=[{"name": "still", "kind": "static", "samples": 30, "prepare_s": 0.2}])
    assert from_toml.report_json() == from_keywords.report_json()
    assert from_toml.figure("radio.0.sent") == 40
    assert from_toml.figure("static.samples") == 30
    assert "host" not in from_toml.report


def test_identical_scenarios_are_run_once_and_shared(scenario):
    assert scenario(TOML) is scenario(TOML)
    assert ScenarioFactory().run(scenario(TOML).scenario) is not scenario(TOML)


def test_scenario_refuses_bad_input_in_one_line(scenario):
    with pytest.raises(ScenarioError, match=r"<test TOML>: malformed TOML"):
        scenario("[radio\n")
    with pytest.raises(ScenarioError, match=r"\[radio\]: distance_m = -5.0 is not allowed"):
        scenario(radio={"distance_m": -5.0})
    with pytest.raises(ConfigError, match="a TOML string or keyword tables, not both"):
        scenario(TOML, seed=1)


def test_golden_passes_on_equal_figures_and_fails_naming_each_difference(tmp_path):
    writer = Golden(tmp_path, update=True)
    writer.check("g", {"a": 1.5, "b": {"c": [1, 2]}})
    Golden(tmp_path).check("g", {"a": 1.5, "b": {"c": [1, 2]}})
    with pytest.raises(pytest.fail.Exception) as failure:
        Golden(tmp_path, nodeid="t.py::test").check("g", {"a": 1.5000000000000002,
                                                         "b": {"c": [1, 3]}})
    message = str(failure.value)
    assert "a: 1.5 -> 1.5000000000000002" in message and "b.c.1: 2 -> 3" in message
    assert "python -m pytest 't.py::test' --update-goldens" in message


def test_golden_without_a_file_says_how_to_write_one(tmp_path):
    with pytest.raises(pytest.fail.Exception, match="--update-goldens"):
        Golden(tmp_path).check("absent", {"a": 1})


def test_golden_update_keeps_an_unchanged_file_as_it_is(tmp_path):
    records = []
    Golden(tmp_path, update=True, record=records.append).check("g", {"a": 1})
    stamp = (tmp_path / "g.json").stat().st_mtime_ns
    Golden(tmp_path, update=True, record=records.append).check("g", {"a": 1})
    assert (tmp_path / "g.json").stat().st_mtime_ns == stamp
    assert records == [f"{tmp_path / 'g.json'}: new file, 1 figures"]


def test_differences_lists_added_and_removed_figures():
    assert differences({"a": 1, "b": 2}, {"a": 1, "c": 3}) == ["  b: 2 -> '<absent>'",
                                                               "  c: '<absent>' -> 3"]


def test_update_goldens_under_xdist_prints_every_change(tmp_path):
    """Workers' updates reach the summary of the controlling process through the reports."""
    (tmp_path / "pytest.ini").write_text("[pytest]\n")
    (tmp_path / "test_g.py").write_text(
        "import os\n\nimport pytest\n\n\n"
        "@pytest.mark.parametrize('name', ['one', 'two'])\n"
        "def test_g(golden, name):\n"
        "    golden.check(name, {'value': int(os.environ['GOLDEN_VALUE'])})\n")
    env = {k: v for k, v in os.environ.items() if not k.startswith("PYTEST_")}
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")])
    env["PYTEST_DISABLE_PLUGIN_AUTOLOAD"] = "1"  # only the plugins named here: faster start

    def pytest_run(value, *options):
        return subprocess.run([sys.executable, "-m", "pytest", "-p", "hil.testing", "-p",
                               "xdist.plugin", "-p", "no:cacheprovider", *options, "test_g.py"],
                              cwd=tmp_path, env={**env, "GOLDEN_VALUE": str(value)},
                              capture_output=True, text=True, timeout=300)

    for name in ("one", "two"):
        Golden(tmp_path / "golden", update=True).check(name, {"value": 1})
    changed = pytest_run(2)
    assert changed.returncode == 1 and "value: 1 -> 2" in changed.stdout
    updated = pytest_run(2, "--update-goldens", "-n", "2")
    assert updated.returncode == 0
    assert "golden files updated" in updated.stdout
    assert updated.stdout.count("value: 1 -> 2") == 2
    assert json.loads((tmp_path / "golden" / "one.json").read_text())["figures"] == {"value": 2}
