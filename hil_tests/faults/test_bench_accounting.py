"""A scenario injecting every class of fault runs to the end and accounts for everything."""

import re
from pathlib import Path

import pytest

from hil.bench import Bench
from hil.faults import validate_fault
from hil.report import build_report
from hil.scenario import load_scenario

DOCS = Path(__file__).parents[2] / "docs" / "faults.md"


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    example = re.search(r"```toml\n(seed = 11.*?)```", DOCS.read_text(), re.S).group(1)
    path = tmp_path_factory.mktemp("faults") / "every-fault.toml"
    path.write_text(example + "\n[radio]\ndistance_m = 100\npackets = 200\n")
    scenario = load_scenario(path, fault_schema=validate_fault)
    return build_report(Bench(scenario).run())


def test_every_frame_is_accounted_for(report):
    acc = report["accounting"]
    assert acc["frames"] == 1500  # 5 s at rest before the phase (prepare_s) and its 10 s
    assert (acc["delivered"] + acc["lost_on_air"] + acc["lost_on_uart"]
            + acc["not_transmitted"]) == acc["frames"]
    assert acc["lost_on_air"] > 0 and acc["lost_on_uart"] > 0  # out of range, UART faults
    assert acc["uart_frames_failing_crc"] > 0


def test_every_fault_is_listed_with_its_count_and_the_firmware_saw_them(report):
    faults = report["faults"]
    assert len(faults) == 19
    kinds = {f["kind"] for f in faults}
    for family in ("i2c.", "sensor.", "spi.", "radio.", "uart.", "register."):
        assert any(k.startswith(family) for k in kinds), family
    assert sum(f["injected"] for f in faults) > 0
    firmware = report["accounting"]["firmware"]
    assert firmware["bus_recoveries"] > 0  # the stuck SDA was cleared by the nine clocks
    assert sum(firmware["read_errors"].values()) > 0
    assert firmware["stale"]["accel"] > 0  # the brown-out left the accelerometer frozen
    assert report["accounting"]["frames_with_fault_flags"] > 0
