"""SPI frames and modes, GPIO edges, UART byte timing and FIFOs."""

import pytest
from hypothesis import given
from hypothesis import strategies as st

from emulator.clock import VirtualClock
from emulator.errors import ConfigError, MisuseLog
from emulator.gpio import Pin
from emulator.spi import SPIBus
from emulator.uart import UART, UARTFormat

from .targets import EchoSPITarget


def spi_bus(hz=8_000_000, mode=0, device_mode=0, lsb_first=False):
    clock = VirtualClock()
    bus = SPIBus(clock, hz=hz, mode=mode, misuse=MisuseLog())
    dev = EchoSPITarget()
    bus.attach(0, dev, mode=device_mode, lsb_first=lsb_first)
    return clock, bus, dev


def test_full_duplex_frame_and_timing():
    clock, bus, dev = spi_bus()
    assert bus.transfer(0, b"\x01\x02\x03") == b"\x00\x01\x02"
    assert dev.frames == [b"\x01\x02\x03"] and not dev.selected
    assert clock.now_ns == 3 * 8 * 125  # 8 MHz: 125 ns per bit


def test_frame_spans_several_exchanges_under_one_chip_select():
    _, bus, dev = spi_bus()
    handle = bus.device(0)
    handle.select()
    handle.exchange(b"\xaa")
    handle.exchange(b"\xbb\xcc")
    handle.deselect()
    assert dev.frames == [b"\xaa\xbb\xcc"]


def test_mode_mismatch_shifts_the_stream_one_bit_and_is_reported():
    _, bus, dev = spi_bus(mode=1, device_mode=3)
    bus.transfer(0, b"\x80\x01")
    assert dev.frames == [b"\x40\x00"]  # the device samples one bit late
    assert any("mode 1" in m for m in bus.misuse.messages())


def test_a_mode_change_after_wiring_reaches_every_frame():
    # transfer's fast path is taken only while the bus's mode and bit order are the device's;
    # set_mode re-marks the wired devices, so a later change still shifts the stream
    _, bus, dev = spi_bus(mode=0, device_mode=0)
    bus.transfer(0, b"\x80\x01")
    bus.set_mode(1)
    bus.transfer(0, b"\x80\x01")
    bus.set_mode(0, lsb_first=True)
    bus.transfer(0, b"\x01")
    bus.set_mode(0)
    bus.transfer(0, b"\x01")
    assert dev.frames == [b"\x80\x01", b"\x40\x00", b"\x80", b"\x01"]
    with pytest.raises(AttributeError):
        bus.mode = 2  # only set_mode changes it


def test_modes_sampling_on_the_same_edge_interoperate():
    _, bus, dev = spi_bus(mode=0, device_mode=3)
    bus.transfer(0, b"\x5a")
    assert dev.frames == [b"\x5a"]


def test_bit_order_mismatch_reverses_each_byte():
    _, bus, dev = spi_bus(lsb_first=True)
    bus.transfer(0, b"\x01")
    assert dev.frames == [b"\x80"]


def test_spi_misuse_errors_name_the_argument():
    clock = VirtualClock()
    with pytest.raises(ConfigError, match="hz="):
        SPIBus(clock, hz=0)
    bus = SPIBus(clock)
    with pytest.raises(ConfigError, match="mode=4"):
        bus.set_mode(4)
    with pytest.raises(ConfigError, match="cs=2"):
        bus.transfer(2, b"\x00")


@given(st.lists(st.binary(max_size=6), max_size=10))
def test_any_frames_reach_the_device_whole(frames):
    clock, bus, dev = spi_bus()
    for frame in frames:
        bus.transfer(0, frame)
    assert dev.frames == frames
    assert clock.now_ns == sum(len(f) for f in frames) * 1000


def test_pin_edges_fire_callbacks_and_refresh_runs_before_reads():
    clock = VirtualClock()
    pin = Pin("IRQ", clock)
    seen = []
    pin.on_edge(lambda p, level: seen.append(("both", level)))
    pin.on_edge(lambda p, level: seen.append(("falling", level)), "falling")
    pin.drive(1)
    pin.drive(1)
    pin.drive(0)
    assert seen == [("both", 1), ("both", 0), ("falling", 0)]
    calls = []
    pin.set_refresh(lambda: calls.append(clock.now_ns))
    _ = pin.value
    assert calls == [0]


@given(st.lists(st.tuples(st.sampled_from(("add", "remove", "drive")),
                          st.sampled_from(("rising", "falling", "both")), st.integers(0, 3)),
                max_size=30))
def test_each_edge_calls_its_callbacks_in_the_order_they_were_added(ops):
    # drive walks per-edge tuples rebuilt on every change; this is what they must equal
    clock = VirtualClock()
    pin = Pin("IRQ", clock)
    seen: list[tuple[int, int]] = []
    registered: list[tuple[str, object]] = []
    callbacks = [lambda p, level, k=k: seen.append((k, level)) for k in range(4)]
    for op, edge, k in ops:
        if op == "add":
            pin.on_edge(callbacks[k], edge)
            registered.append((edge, callbacks[k]))
        elif op == "remove":
            pin.remove_callback(callbacks[k])
            registered = [(e, c) for e, c in registered if c is not callbacks[k]]
        else:
            level = 1 - pin.value
            seen.clear()
            pin.drive(level)
            name = "rising" if level else "falling"
            expected = [c for e, c in registered if e in ("both", name)]
            assert seen == [(callbacks.index(c), level) for c in expected]
        assert pin.has_listeners == bool(registered)


def test_listen_hooks_run_when_someone_starts_listening():
    clock = VirtualClock()
    pin = Pin("INT1", clock)
    hooks = []
    pin.add_listen_hook(lambda: hooks.append(pin.has_listeners))
    pin.on_edge(lambda p, v: None)
    assert hooks == [True]


def test_writing_an_input_pin_is_ignored_and_reported():
    clock = VirtualClock()
    log = MisuseLog()
    pin = Pin("DRDY", clock, "in", misuse=log)
    pin.value = 1
    assert pin.value == 0
    assert "ignored" in log.messages()[0]
    out = Pin("CE", clock, "out")
    out.value = 1
    assert out.value == 1
    with pytest.raises(ConfigError, match="edge="):
        out.on_edge(lambda p, v: None, "up")


def test_uart_byte_takes_its_frame_bits_over_baud():
    clock = VirtualClock()
    a, b = UART(clock, "a"), UART(clock, "b")
    a.connect(b)
    a.write(b"hello")
    byte_ns = 10 * 1e9 / 115_200  # 8N1: start + 8 data + stop
    clock.advance(int(2 * byte_ns) + 1)
    assert b.read() == b"he"
    a.flush()
    assert clock.now_ns == -(-5 * UARTFormat().byte_ps // 1000)
    assert b.read() == b"llo"


def test_uart_parity_and_stop_bits_lengthen_the_byte():
    assert UARTFormat(9600, 8, "E", 2).byte_ps == round(12 * 1e12 / 9600)
    with pytest.raises(ConfigError, match="parity="):
        UARTFormat(parity="X")


def test_uart_overrun_and_framing_errors_are_counted():
    clock = VirtualClock()
    a = UART(clock, "a")
    b = UART(clock, "b", rx_fifo_size=4)
    a.connect(b)
    a.write(bytes(10))
    a.flush()
    assert b.read() == bytes(4)
    assert b.overruns == 6
    c = UART(clock, "c", UARTFormat(9600))
    a.connect(c)
    a.write(b"x")
    assert c.framing_errors == 1 and c.in_waiting == 0
