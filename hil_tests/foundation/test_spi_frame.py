"""``SPIBus.transfer`` hands a device with ``spi_frame`` the whole frame only when nothing can
happen between its instants, at the instants the three-call frame has.

A device whose one-call frame does exactly what its three calls do (here: records them) must
see the same calls at the same times, and the clock events must fire at the same times, as a
device that only has the three calls; whether events fall due before, inside or after a frame.
"""

from __future__ import annotations

from hypothesis import example, given
from hypothesis import strategies as st

from emulator.clock import LocalClock, VirtualClock
from emulator.spi import SPIBus
from hil_tests.foundation.test_fast_paths import TimedSPITarget as ThreeCallTarget


class OneCallTarget(ThreeCallTarget):
    def __init__(self, clock) -> None:
        super().__init__(clock)
        self.one_call_frames = 0

    def spi_frame(self, data: bytes, clock, start_ns: int, end_ns: int) -> bytes:
        assert clock is self.clock and start_ns == clock.now_ns and end_ns >= start_ns
        self.one_call_frames += 1
        self.spi_select()
        miso = self.spi_exchange(data)
        clock.now_ns = end_ns
        self.spi_deselect()
        return miso


@given(st.lists(st.binary(min_size=0, max_size=6), max_size=6),
       st.lists(st.one_of(st.integers(0, 30_000), st.sampled_from([8_000, 16_000, 24_000])),
                max_size=4),
       st.sampled_from([1_000_000, 9_000_000]), st.booleans())
@example([b"\x01", b"\x02\x03"], [8_000, 24_000], 1_000_000, False)
@example([b"\x01", b"\x02\x03"], [8_000, 24_000], 1_000_000, True)
def test_one_call_frames_happen_at_the_three_call_frames_instants(frames, events_at, hz, local):
    runs = []
    for target in (OneCallTarget, ThreeCallTarget):
        shared = VirtualClock()
        clock = LocalClock(shared) if local else shared
        bus = SPIBus(clock, hz=hz)
        device = target(clock)
        bus.attach(0, device)
        fired: list[int] = []
        for t in events_at:
            shared.schedule_at(t, lambda c=shared, f=fired, d=device: (
                f.append(c.now_ns), d.events.append(("event", c.now_ns))))
        replies = []
        for data in frames:
            replies.append(bus.transfer(0, data))
            if local:
                shared.advance_to(clock.now_ns)  # the local timeline's events fire
        runs.append((replies, device.events, fired, clock.now_ns, bus._carry_ps))
    assert runs[0] == runs[1]


def test_a_frame_with_an_event_inside_takes_the_three_calls():
    clock = VirtualClock()
    bus = SPIBus(clock, hz=1_000_000)  # 8 us per byte
    device = OneCallTarget(clock)
    bus.attach(0, device)
    clock.schedule_at(4_000, lambda: device.events.append(("event", clock.now_ns)))
    bus.transfer(0, b"\x01")
    assert device.one_call_frames == 0
    assert device.events == [("select", 0), ("exchange", 0, b"\x01"), ("event", 4_000),
                             ("deselect", 8_000)]
    bus.transfer(0, b"\x02")
    assert device.one_call_frames == 1


def test_a_replaced_device_brings_its_own_frame():
    clock = VirtualClock()
    bus = SPIBus(clock)
    bus.attach(0, OneCallTarget(clock))
    plain = ThreeCallTarget(clock)
    bus.replace_device(0, plain)
    bus.transfer(0, b"\x01\x02")
    assert [e[0] for e in plain.events] == ["select", "exchange", "deselect"]
    one_call = OneCallTarget(clock)
    bus.replace_device(0, one_call)
    bus.transfer(0, b"\x01\x02")
    assert one_call.one_call_frames == 1


def test_set_up_time_and_logging_set_after_wiring_take_the_general_frame():
    """The slot's ``direct`` flag (which lets ``transfer`` skip select/exchange/deselect) is
    recomputed when the bus gets a CS set-up time or a log after the device was attached."""
    clock = VirtualClock()
    bus = SPIBus(clock, hz=1_000_000)
    device = OneCallTarget(clock)
    bus.attach(0, device)
    bus.transfer(0, b"\x01")
    assert device.one_call_frames == 1
    bus.cs_setup_ns = 500
    bus.transfer(0, b"\x02")
    assert device.one_call_frames == 1
    assert device.events[-3:] == [("select", 8_500), ("exchange", 8_500, b"\x02"),
                                  ("deselect", 16_500)]
    bus.cs_setup_ns = 0
    bus.enable_log()
    miso = bus.transfer(0, b"\x03")
    assert device.one_call_frames == 1
    assert bus.log == [(0, 16_500, 24_500, b"\x03", miso)]
    bus.enable_log(False)
    bus.transfer(0, b"\x04")
    assert device.one_call_frames == 2


_changes = st.sampled_from(["hz_1m", "hz_9m", "setup", "no_setup", "log", "no_log", "one_call",
                            "three_call", "mode_1", "mode_0"])


@given(st.lists(st.one_of(st.binary(min_size=0, max_size=6), _changes), max_size=14),
       st.lists(st.integers(0, 60_000), max_size=4), st.booleans())
def test_a_handle_transfers_as_the_bus_does_through_every_change_of_the_slot(steps, events_at,
                                                                             local):
    """A device handle's bound transfer (``SPIBus._transfer_of``, rebound when the clock rate,
    set-up time, log, mode or device changes) against the frame in parts
    (``SPIBus._transfer_in_parts``): the same replies, device calls, event times, clock and
    carried picoseconds."""
    runs = []
    for through_handle in (True, False):
        shared = VirtualClock()
        clock = LocalClock(shared) if local else shared
        bus = SPIBus(clock, hz=1_000_000)
        device = OneCallTarget(clock)
        bus.attach(0, device)
        handle = bus.device(0)
        fired: list[int] = []
        for t in events_at:
            shared.schedule_at(t, lambda c=shared, f=fired: f.append(c.now_ns))
        replies = []
        for step in steps:
            if isinstance(step, bytes):
                replies.append(handle.transfer(step) if through_handle
                               else bus._transfer_in_parts(0, step))
                if local:
                    shared.advance_to(clock.now_ns)
            elif step.startswith("hz_"):
                bus.set_clock(1_000_000 if step == "hz_1m" else 9_000_000)
            elif step.endswith("setup"):
                bus.cs_setup_ns = 0 if step == "no_setup" else 300
            elif step.endswith("log"):
                bus.enable_log(step == "log")
            elif step.startswith("mode_"):
                bus.set_mode(int(step[-1]))
            else:
                device = (OneCallTarget if step == "one_call" else ThreeCallTarget)(clock)
                bus.replace_device(0, device)
        runs.append((replies, device.events, fired, clock.now_ns, bus._carry_ps, bus.log,
                     [(r.time_ns, r.message) for r in bus.misuse.records]))
    assert runs[0] == runs[1]
