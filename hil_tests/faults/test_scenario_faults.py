"""[[fault]] tables: the schema refuses bad input in one line, the docs example installs on the
paper rig, and a run with it reaches every fault."""

import json

import pytest

from emulator.errors import ConfigError
from emulator.faults import FAULT_KINDS
from emulator.rigs import paper_rig
from hil.faults import KEYS, fault_schema_docs, install_faults, validate_fault
from hil.scenario import load_scenario, parse_scenario
from hil.schema import ScenarioError

from .workload import DOCS, SPILoopback, example_scenario, faulted_rig, run


def parse(*tables):
    return parse_scenario({"fault": list(tables)}, "f.toml", validate_fault)


def test_every_fault_kind_has_a_schema_and_a_builder():
    assert set(KEYS) == set(FAULT_KINDS)


def test_a_table_is_validated_and_completed():
    (fault,) = parse({"kind": "i2c.nack_address", "address": 0x1E, "at_s": 1.5}).faults
    assert fault == {"kind": "i2c.nack_address", "name": "i2c.nack_address#1", "at_s": 1.5,
                     "for_s": None, "every_s": None, "probability": 1.0, "bus": "uav.i2c1",
                     "address": 0x1E}


@pytest.mark.parametrize("table, message", [
    ({"address": 0x1E}, r"f.toml: \[fault 1\]: missing key 'kind'"),
    ({"kind": "i2c.melt"}, r"\[fault 1\]: kind = 'i2c.melt' is not allowed: one of"),
    ({"kind": "i2c.nack_address"}, r"missing key 'address'"),
    ({"kind": "i2c.nack_address", "address": 0x1E, "adress": 1},
     r"unknown key 'adress': allowed keys are"),
    ({"kind": "i2c.nack_address", "address": "0x1E"},
     r"address = '0x1E' has the wrong type: expected an integer"),
    ({"kind": "i2c.nack_address", "address": 0x80},
     r"address = 128 is not allowed: an integer from 8"),
    ({"kind": "uart.drop", "probability": 2.0}, r"probability = 2.0 is not allowed"),
    ({"kind": "uart.drop", "at_s": -1.0}, r"at_s = -1.0 is not allowed"),
    ({"kind": "uart.drop", "for_s": 2.0, "every_s": 1.0},
     r"for_s = 2.0 is not allowed: a window length <= every_s"),
    ({"kind": "uart.drop", "every_s": 1.0}, r"for_s = None is not allowed"),
    ({"kind": "uart.drop", "for_s": 0.0}, r"for_s = 0.0 is not allowed"),
    ({"kind": "register.nack", "chip": "hmc5883l", "register": "STATUS"},
     r"register = 'STATUS' is not allowed: a register of the HMC5883L: CRA"),
    ({"kind": "register.nack", "chip": "adxl345", "register": 0x7F},
     r"register = 127 is not allowed"),
    ({"kind": "sensor.bias_step", "chip": "adxl345", "bias": [1.0, 2.0]},
     r"bias = \[1.0, 2.0\] is not allowed: three numbers"),
    ({"kind": "sensor.saturation", "chip": "adxl345", "axes": "xw"}, r"axes = 'xw'"),
    ({"kind": "sensor.dropout", "chip": "bmp180"}, r"chip = 'bmp180' is not allowed"),
    ({"kind": "uart.corrupt", "port": "usb"}, r"port = 'usb' is not allowed"),
    ("fault", r"\[fault 1\]: expected a table, found str"),
])
def test_bad_fault_tables_are_one_line_errors(table, message):
    with pytest.raises(ScenarioError, match=message) as info:
        parse(table)
    assert "\n" not in str(info.value)


def test_the_second_table_is_named_in_its_error():
    with pytest.raises(ScenarioError, match=r"\[fault 2\]: unknown key 'x'"):
        parse({"kind": "uart.drop"}, {"kind": "uart.drop", "x": 1})


def test_a_scenario_file_with_a_bad_fault_is_refused(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text("[[fault]]\nkind = 'i2c.stuck_sda'\nhold = 'yes'\n")
    with pytest.raises(ScenarioError, match=r"bad.toml: \[fault 1\]: hold = 'yes' has the wrong"):
        load_scenario(path, fault_schema=validate_fault)


def test_register_names_become_addresses():
    (fault,) = parse({"kind": "register.stuck", "chip": "l3g4200d",
                      "register": "WHO_AM_I", "value": 0}).faults
    assert fault["register"] == 0x0F and fault["value"] == 0


def test_the_docs_example_installs_every_fault_where_it_says():
    scenario = example_scenario()
    _, registry = faulted_rig(scenario, scenario.seed)
    targets = {f.name: f.target for f in registry}
    assert len(registry) == len(scenario.faults) == 19
    assert targets["bus lock-up"] == "uav.i2c1"
    assert targets["i2c.clock_stretch#2"] == "uav.i2c1 0x1E"
    assert targets["sensor.stuck#9"] == "uav.i2c1 0x1E"
    assert targets["sensor.saturation#5"] == "ADXL345"
    assert targets["spi.floating_miso#13"] == "uav.spi0 cs0"
    assert targets["uart.framing#17"] == "pc"
    assert {f.layer for f in registry} == {"i2c", "sensor", "spi", "radio", "uart"}
    assert all(f.installed for f in registry)


def test_the_registry_summary_is_json_for_a_report():
    scenario = example_scenario()
    _, registry = faulted_rig(scenario, scenario.seed)
    summary = json.loads(json.dumps(registry.summary()))
    assert [entry["name"] for entry in summary] == [f["name"] for f in scenario.faults]
    first = summary[1]
    assert first["kind"] == "i2c.clock_stretch" and first["unit"] == "read message"
    assert first["parameters"] == {"address": 0x1E, "stretch_us": 40000.0}
    assert first["timing"] == {"at_s": 1.5, "for_s": 0.5, "every_s": None, "probability": 0.2}
    assert registry.total_injected == 0


def test_a_run_with_the_docs_example_reaches_every_fault():
    scenario = example_scenario()
    _, injected = run(scenario, scenario.seed)
    missed = [name for name, count in injected.items() if count == 0]
    assert missed == []


def test_radio_by_board_is_the_radio_on_that_boards_spi():
    scenario = parse({"kind": "radio.out_of_range", "radio": "uav"},
                     {"kind": "radio.burst_loss", "radio": "ground"})
    rig = paper_rig(0)
    out_of_range, burst = install_faults(rig, scenario.faults, 0)
    assert out_of_range.radio is rig.chips["nrf24l01"]
    assert burst.radio is rig.chips["nrf24l01_ground"]
    assert burst.describe()["parameters"] == {"radio": "nrf24l01_ground"}


def test_radio_by_board_needs_a_radio_on_that_board():
    scenario = parse({"kind": "radio.out_of_range", "radio": "uav"})
    rig = paper_rig(0)
    rig.uav.spi(0).replace_device(0, SPILoopback())
    with pytest.raises(ConfigError, match=r"\[radio.out_of_range#1\] radio='uav' is not allowed"):
        install_faults(rig, scenario.faults, 0)


def test_duplicate_names_are_refused_at_install():
    scenario = parse({"kind": "uart.drop", "name": "x"}, {"kind": "uart.framing", "name": "x"})
    with pytest.raises(ConfigError, match="name='x'"):
        install_faults(paper_rig(0), scenario.faults, 0)


def test_docs_list_the_generated_keys():
    assert DOCS.read_text(encoding="utf-8").rstrip().endswith(fault_schema_docs().rstrip())
