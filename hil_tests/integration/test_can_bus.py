"""``INTERFACE:CHANNEL`` bus specs and CAN log files (hil/can_bus.py)."""

import can
import pytest
from hypothesis import given
from hypothesis import strategies as st

from emulator.errors import ConfigError
from hil.can_bus import CANLog, CANSpec, open_can_bus, parse_can_spec


@pytest.mark.parametrize(("spec", "parsed"), [
    ("virtual:uavhil", CANSpec("virtual", "uavhil")),
    ("socketcan:can0", CANSpec("socketcan", "can0")),
    ("SocketCAN:vcan1", CANSpec("socketcan", "vcan1")),
    ("slcan:/dev/ttyACM0", CANSpec("slcan", "/dev/ttyACM0")),
    ("udp_multicast:ff15:7079:7468:6f6e:6465:6d6f:6d63:6173",
     CANSpec("udp_multicast", "ff15:7079:7468:6f6e:6465:6d6f:6d63:6173")),
])
def test_specs_split_at_the_first_colon(spec, parsed):
    assert parse_can_spec(spec) == parsed
    assert str(parsed) == f"{parsed.interface}:{parsed.channel}"


@pytest.mark.parametrize("bad", ["virtual", "nosuchbus:can0", "socketcan:", ":can0", "", 42])
def test_bad_specs_name_the_option_and_the_interfaces(bad):
    with pytest.raises(ConfigError) as info:
        parse_can_spec(bad, option="--can")
    message = str(info.value)
    assert message.startswith(f"--can={bad!r} is not allowed")
    assert "INTERFACE:CHANNEL" in message
    for interface in ("socketcan", "virtual", "pcan", "slcan"):
        assert interface in message


@given(st.text(alphabet=st.characters(blacklist_characters=":"), max_size=12))
def test_a_spec_without_a_colon_is_always_refused(text):
    with pytest.raises(ConfigError):
        parse_can_spec(text)


def test_an_interface_the_host_cannot_open_is_a_clear_error():
    # No such serial port anywhere: python-can's slcan driver fails to open it.
    with pytest.raises(ConfigError, match=r"--can='slcan:/dev/uavhil-no-such-port'.*could not"):
        open_can_bus("slcan:/dev/uavhil-no-such-port")


def test_bitrate_must_be_positive():
    with pytest.raises(ConfigError, match="bitrate"):
        open_can_bus("virtual:x", bitrate=0)


def test_virtual_bus_keeps_the_senders_timestamps():
    tx = open_can_bus("virtual:uavhil-test-timestamps")
    rx = can.Bus(interface="virtual", channel="uavhil-test-timestamps")
    try:
        tx.send(can.Message(timestamp=12.345, arbitration_id=0x123, is_extended_id=True,
                            data=b"\x01"))
        msg = rx.recv(timeout=1.0)
        assert msg is not None and msg.timestamp == 12.345
    finally:
        tx.shutdown()
        rx.shutdown()


@pytest.mark.parametrize("ext", [".asc", ".blf", ".log", ".csv"])
def test_log_formats_round_trip_with_python_can(tmp_path, ext):
    path = tmp_path / f"frames{ext}"
    sent = [can.Message(timestamp=0.01 * i, arbitration_id=0x1003E82A, is_extended_id=True,
                        data=bytes([i, 0xC0 | i])) for i in range(10)]
    with CANLog(path) as log:
        for msg in sent:
            log.write(msg)
    assert log.frames == 10
    back = list(can.LogReader(path))
    assert [(m.arbitration_id, bytes(m.data), m.is_extended_id) for m in back] == \
        [(m.arbitration_id, bytes(m.data), True) for m in sent]
    assert [m.timestamp for m in back] == pytest.approx([m.timestamp for m in sent], abs=1e-6)


@pytest.mark.parametrize("name", ["frames.txt", "frames", "frames.mf4"])
def test_unsupported_log_formats_are_refused(tmp_path, name):
    with pytest.raises(ConfigError, match=r"--can-log=.*\.asc.*\.blf.*\.log.*\.csv"):
        CANLog(tmp_path / name)


def test_unwritable_log_is_a_clear_error(tmp_path):
    with pytest.raises(ConfigError, match="can be written"):
        CANLog(tmp_path / "no" / "such" / "dir" / "frames.asc")
