"""The --can, --can-log and --can-node-id options (hil/can_options.py)."""

import argparse

import can
import pytest

from emulator.errors import ConfigError
from hil.can_options import add_can_arguments, open_can_output

from .dronecan_check import decode, of_type


def parse(*argv):
    parser = argparse.ArgumentParser(prog="uavhil run")
    add_can_arguments(parser)
    return parser.parse_args(list(argv))


def test_no_can_options_means_no_can_output():
    assert open_can_output(parse()) is None


def test_can_alone_publishes_on_the_virtual_bus():
    args = parse("--can")
    assert args.can == "virtual:uavhil"
    listener = can.Bus(interface="virtual", channel="uavhil")
    try:
        with open_can_output(args) as output:
            output.publisher.publish(0, (1.0, 0.0, 0.0, 0.0), (0, 0, 0), (0, 0, 9.8), (0, 0.4, 0))
        frames = []
        while (msg := listener.recv(timeout=0)) is not None:
            frames.append(msg)
    finally:
        listener.shutdown()
    assert len(of_type(decode(frames), "uavcan.equipment.ahrs.Solution")) == 1
    assert all(m.arbitration_id & 0x7F == 42 for m in frames)


def test_can_log_implies_can_and_records_on_virtual_time(tmp_path):
    path = tmp_path / "attitude.asc"
    args = parse("--can-log", str(path), "--can-node-id", "9")
    with open_can_output(args, start_ns=0) as output:
        for k in range(5):
            output.publisher.publish(k * 10_000_000, (1.0, 0.0, 0.0, 0.0), (0, 0, 0),
                                     (0, 0, 9.8), (0, 0.4, 0))
    decoded = decode(can.LogReader(path))
    solutions = of_type(decoded, "uavcan.equipment.ahrs.Solution")
    assert [round(t, 6) for t, *_ in solutions] == [0.0, 0.01, 0.02, 0.03, 0.04]
    assert {node for _, node, _, _ in decoded} == {9}


@pytest.mark.parametrize(("argv", "option"), [
    (("--can", "nosuch:x"), "--can"),
    (("--can-log", "attitude.txt"), "--can-log"),
    (("--can", "--can-node-id", "0"), "--can-node-id"),
])
def test_bad_values_name_their_option(tmp_path, monkeypatch, argv, option):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ConfigError, match=f"^{option}="):
        open_can_output(parse(*argv))
