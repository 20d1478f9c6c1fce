"""The hot paths' shortcuts are the slow paths' results: same calls, same times, same bits.

* the clock's horizon never passes a pending event, so stepping ``now_ns`` under it skips
  nothing that ``advance`` would have fired;
* ``I2CBus.write_read`` and ``SPIBus.transfer`` show a device the calls, bytes and virtual
  times of the general transaction, also when clock events fall due in the middle of it (a
  register port's one-call read is held to the general path in ``test_i2c_register_read.py``);
* a chip that skips catching up between samples (``_quiet_until_ns``) reads exactly like the
  same chip catching up on every access, whatever the accesses, register writes and gaps;
* the world's per-input evaluation gives the state's own values.
"""

from __future__ import annotations

import struct

from hypothesis import example, given, settings
from hypothesis import strategies as st

from emulator import rotation as rot
from emulator.chips.base import RegisterChip
from emulator.clock import NO_EVENT_NS, VirtualClock
from emulator.i2c import I2CBus, I2CTiming
from emulator.motion import static, turntable
from emulator.rigs import paper_rig
from emulator.spi import SPIBus
from emulator.uart import UART
from emulator.world import Mount, World

from .targets import ScriptedI2CTarget

# -- the clock's horizon ------------------------------------------------------------------------
clock_ops = st.lists(st.one_of(
    st.tuples(st.just("schedule"), st.integers(0, 5_000)),
    st.tuples(st.just("cancel"), st.integers(0, 20)),
    st.tuples(st.just("advance"), st.integers(0, 3_000)),
    st.tuples(st.just("idle"), st.integers(0, 3_000))), max_size=40)


@given(clock_ops)
def test_the_horizon_never_passes_a_pending_event(ops):
    clock = VirtualClock()
    events = []
    fired: list[tuple[int, int]] = []  # (index, time fired)

    def note(index: int) -> None:
        fired.append((index, clock.now_ns))

    for kind, value in ops:
        if kind == "schedule":
            events.append(clock.schedule_after(value, note, len(events)))
        elif kind == "cancel" and events:
            events[value % len(events)].cancel()
        elif kind == "advance":
            clock.advance(value)
        else:
            clock.run_until_idle(clock.now_ns + value)
        done = {index for index, _ in fired}
        pending = [e.time_ns for i, e in enumerate(events) if not e.cancelled and i not in done]
        assert clock.horizon_ns <= min(pending, default=NO_EVENT_NS)
    clock.advance(0)
    # every event that fell due fired once, in time order (ties in scheduling order), at its time
    due = sorted((e.time_ns, i) for i, e in enumerate(events)
                 if i in {index for index, _ in fired} or not e.cancelled)
    assert fired == [(i, t) for t, i in due if t <= clock.now_ns]


def test_real_time_mode_keeps_the_horizon_below_now():
    clock = VirtualClock(realtime=True, realtime_factor=1e9)
    assert clock.horizon_ns < clock.now_ns + 1
    clock.advance(1000)
    assert clock.horizon_ns < clock.now_ns
    clock.set_realtime(False)
    assert clock.horizon_ns == NO_EVENT_NS


# -- the IIC register read ----------------------------------------------------------------------
class TimedTarget(ScriptedI2CTarget):
    """A scripted device that notes the virtual time of every call."""

    def __init__(self, clock: VirtualClock, **kwargs) -> None:
        super().__init__(**kwargs)
        self.clock = clock

    def i2c_start(self, read: bool) -> bool:
        self.events.append(("at", self.clock.now_ns))
        return super().i2c_start(read)

    def i2c_write(self, data: bytes) -> int:
        self.events.append(("at", self.clock.now_ns))
        return super().i2c_write(data)

    def i2c_read(self, length: int) -> bytes:
        self.events.append(("at", self.clock.now_ns))
        return super().i2c_read(length)

    def i2c_stop(self) -> None:
        self.events.append(("at", self.clock.now_ns))
        super().i2c_stop()


class AlwaysAdvancingClock(VirtualClock):
    """A clock whose horizon is always behind: every step goes through ``advance``."""

    horizon_ns = property(lambda self: -1, lambda self, value: None)


def _timed_bus(clock: VirtualClock, hz: int, nack_at: int | None, events_at: list[int]):
    bus = I2CBus(clock, I2CTiming.hardware(hz))
    device = TimedTarget(clock, nack_at=nack_at)
    bus.attach(0x53, device)
    fired: list[int] = []

    def event() -> None:  # noted in the device's log too, to see the order of both
        fired.append(clock.now_ns)
        device.events.append(("event", clock.now_ns))

    for t in events_at:
        clock.schedule_at(t, event)
    return bus, device, fired


def _read(bus: I2CBus, general: bool, data: bytes, length: int) -> bytes | type:
    try:
        if general:
            return bus.transfer([(0x53, data), (0x53, length)])[0]
        return bus.write_read(0x53, data, length)
    except OSError as error:
        return type(error)


# the instants a 1-byte pointer read steps to at 100 and 400 kHz (ACK of the pointer, address
# after Sr, STOP after 1 or 2 bytes): events there are the edge case of the horizon
STEP_INSTANTS = [190_000, 290_000, 390_000, 480_000, 47_500, 72_500, 97_500, 120_000]


@settings(max_examples=100)
@given(st.binary(min_size=1, max_size=3), st.integers(1, 8), st.sampled_from([100_000, 400_000]),
       st.sampled_from([None, 0, 1]),
       st.lists(st.one_of(st.integers(0, 400_000), st.sampled_from(STEP_INSTANTS)), max_size=4),
       st.integers(1, 4))
@example(b"\x00", 1, 100_000, None, [190_000, 290_000, 390_000], 1)
@example(b"\x32", 2, 400_000, None, [47_500, 72_500, 120_000], 2)
@example(b"\x32", 1, 100_000, 0, [190_000, 200_000], 1)
def test_write_read_steps_time_as_advance_would_and_ends_as_the_general_transaction(
        data, length, hz, nack_at, events_at, repeats):
    fast = _timed_bus(VirtualClock(), hz, nack_at, events_at)
    stepwise = _timed_bus(AlwaysAdvancingClock(), hz, nack_at, events_at)
    general = _timed_bus(VirtualClock(), hz, nack_at, events_at)
    for _ in range(repeats):
        results = [_read(fast[0], False, data, length), _read(stepwise[0], False, data, length),
                   _read(general[0], True, data, length)]
        assert results[0] == results[1] == results[2]
        ends = [(bus.clock.now_ns, bus._carry_ps) for bus, _, _ in (fast, stepwise, general)]
        assert ends[0] == ends[1] == ends[2]
    # the same device calls at the same times, the same events fired at the same times
    assert fast[1].events == stepwise[1].events
    assert fast[2] == stepwise[2] == general[2]
    assert [e for e in fast[1].events if e[0] not in ("at", "event")] == \
        [e for e in general[1].events if e[0] not in ("at", "event")]


def test_a_multi_byte_write_nacked_early_is_a_nack():
    bus, device, _ = _timed_bus(VirtualClock(), 100_000, 1, [])
    try:
        bus.write_read(0x53, b"\x10\x20\x30", 2)
    except OSError as error:
        assert "data byte 1" in str(error)
    else:
        raise AssertionError("the NACK was not reported")
    assert ("stop",) in device.events


# -- the SPI frame ------------------------------------------------------------------------------
class TimedSPITarget:
    def __init__(self, clock: VirtualClock) -> None:
        self.clock = clock
        self.events: list[tuple] = []

    def spi_select(self) -> None:
        self.events.append(("select", self.clock.now_ns))

    def spi_exchange(self, data: bytes) -> bytes:
        self.events.append(("exchange", self.clock.now_ns, bytes(data)))
        return bytes(b ^ 0x5A for b in data)

    def spi_deselect(self) -> None:
        self.events.append(("deselect", self.clock.now_ns))


@given(st.lists(st.binary(min_size=0, max_size=6), max_size=5),
       st.lists(st.one_of(st.integers(0, 30_000), st.sampled_from([8_000, 16_000, 24_000])),
                max_size=4),
       st.sampled_from([1_000_000, 9_000_000]))
@example([b"\x01", b"\x02\x03"], [8_000, 24_000], 1_000_000)
def test_spi_transfer_equals_select_exchange_deselect(frames, events_at, hz):
    runs = []
    for fast in (True, False):
        clock = VirtualClock()
        bus = SPIBus(clock, hz=hz)
        device = TimedSPITarget(clock)
        bus.attach(0, device)
        fired: list[int] = []
        for t in events_at:
            clock.schedule_at(t, lambda c=clock, f=fired, d=device: (
                f.append(c.now_ns), d.events.append(("event", c.now_ns))))
        replies = []
        for data in frames:
            if fast:
                replies.append(bus.transfer(0, data))
            else:
                bus.select(0)
                replies.append(bus.exchange(data))
                bus.deselect()
        runs.append((replies, device.events, fired, clock.now_ns, bus._carry_ps))
    assert runs[0] == runs[1]


# -- chips between samples ----------------------------------------------------------------------
def _always_catch_up(chip: RegisterChip) -> None:
    """Make ``chip`` call _advance on every sync (its quiet time always reads 0)."""
    cls = type(chip)
    chip.__class__ = type(f"{cls.__name__}Eager", (cls,), {
        "_quiet_until_ns": property(lambda self: 0, lambda self, value: None)})


# (address, register, values) of writes that move the chips' sample schedules: the ADXL345's
# BW_RATE and POWER_CTL, the L3G4200D's CTRL_REG1 (ODR, power, axes) and CTRL_REG5, the
# HMC5883L's CRA (rate) and MR (continuous, single, idle)
SCHEDULE_WRITES = [
    (0x53, 0x2C, (0x0A, 0x0C, 0x0D, 0x0F)), (0x53, 0x2D, (0x00, 0x08)),
    (0x69, 0x20, (0x0F, 0x4F, 0x8F, 0xCF, 0x08, 0x00)), (0x69, 0x24, (0x00, 0x80)),
    (0x1E, 0x00, (0x10, 0x14, 0x18)), (0x1E, 0x02, (0x00, 0x01, 0x02)),
]
READS = [(0x53, 0x30, 1), (0x53, 0x32, 1), (0x53, 0x37, 1), (0x53, 0x32, 6),
         (0x69, 0x27, 1), (0x69, 0x28, 1), (0x69, 0x2D, 1), (0x69, 0xA8, 6),
         (0x1E, 0x03, 1), (0x1E, 0x09, 1), (0x1E, 0x03, 6)]
chip_ops = st.lists(st.one_of(
    st.tuples(st.just("wait"), st.one_of(st.integers(0, 3_000_000), st.integers(0, 30_000_000))),
    st.tuples(st.just("read"), st.sampled_from(READS)),
    st.tuples(st.just("write"), st.integers(0, len(SCHEDULE_WRITES) - 1), st.integers(0, 5))),
    min_size=1, max_size=40)


def _configured_rig(eager: bool):
    rig = paper_rig(7)
    rig.world.set_motion(turntable())
    bus = rig.uav.i2c(1)
    bus.write(0x53, bytes((0x2C, 0x0C)))
    bus.write(0x53, bytes((0x2D, 0x08)))
    bus.write(0x69, bytes((0x20, 0x8F)))
    bus.write(0x69, bytes((0x23, 0x80)))
    bus.write(0x1E, bytes((0x00, 0x18)))
    bus.write(0x1E, bytes((0x02, 0x00)))
    rig.clock.advance(150_000_000)  # past every turn-on time: the outputs move
    if eager:
        for name in ("adxl345", "l3g4200d", "hmc5883l"):
            _always_catch_up(rig.chips[name])
    return rig, bus


@settings(deadline=None)
@given(chip_ops)
def test_chips_read_the_same_whether_or_not_they_skip_quiet_spans(ops):
    runs = []
    for eager in (False, True):
        rig, bus = _configured_rig(eager)
        seen = []
        for op in ops:
            if op[0] == "wait":
                rig.clock.advance(op[1])
            elif op[0] == "read":
                address, register, length = op[1]
                seen.append(bus.write_read(address, bytes((register,)), length))
            else:
                address, register, values = SCHEDULE_WRITES[op[1]]
                bus.write(address, bytes((register, values[op[2] % len(values)])))
        for name in ("adxl345", "l3g4200d", "hmc5883l"):
            chip = rig.chips[name]
            chip.sync()
            seen.append(bytes(chip.regs.values))
        runs.append(seen)
    assert runs[0] == runs[1]


# -- the world's inputs -------------------------------------------------------------------------
def _bits(v: tuple[float, ...]) -> tuple[bytes, ...]:
    """Each component's IEEE 754 bits (so that -0.0 and 0.0 differ)."""
    return tuple(struct.pack("<d", x) for x in v)


@settings(max_examples=50)
@given(st.lists(st.integers(0, 10**10), min_size=1, max_size=6),
       st.lists(st.integers(0, 10**10), max_size=2))
def test_world_inputs_are_the_states_own_values(times, switches):
    clock = VirtualClock()
    world = World(clock)
    motions = [turntable(), static(10.0, -5.0, 90.0), turntable(("roll",))]
    world.set_motion(motions[0])
    for i, t in enumerate(sorted(switches)):
        clock.advance_to(max(t, clock.now_ns))
        world.set_motion(motions[(i + 1) % len(motions)], local_time=bool(i % 2))
    for t_ns in times + times[:1]:
        for quantity in ("angular_rate", "magnetic_field", "specific_force"):
            s = world.state(t_ns / 1e9)
            c = rot.to_matrix(s.attitude)
            a = s.linear_accel
            field = rot.apply(world.airframe.soft_iron,
                              rot.transpose_apply(c, world.earth.field_enu))
            h = world.airframe.hard_iron_gauss
            expected = {
                "angular_rate": s.body_rate,
                "specific_force": rot.transpose_apply(
                    c, (a[0], a[1], a[2] + world.earth.gravity_mps2)),
                "magnetic_field": (field[0] + h[0], field[1] + h[1], field[2] + h[2]),
            }[quantity]
            got = world.source(quantity)(t_ns)
            assert _bits(got) == _bits(expected)
            mounted = world.source(quantity, Mount.axes("y", "-x", "z"))(t_ns)
            assert mounted == rot.apply(Mount.axes("y", "-x", "z").chip_from_body, got)


# -- the UART's byte times ----------------------------------------------------------------------
uart_ops = st.lists(st.one_of(
    st.tuples(st.just("write"), st.binary(min_size=0, max_size=12)),
    st.tuples(st.just("wait"), st.integers(0, 400_000)),
    st.tuples(st.just("read"), st.integers(-1, 8))), max_size=30)


@given(uart_ops, st.sampled_from([None, 1, 4, 16]))
def test_uart_delivers_each_byte_when_its_stop_bit_has_passed(ops, fifo_size):
    """Against a byte-by-byte model: byte i of a write is received at the end of its frame
    (start + (i + 1) byte times, writes queue up on the line), a full FIFO drops what comes."""
    clock = VirtualClock()
    sender, port = UART(clock, "a"), UART(clock, "b", rx_fifo_size=fifo_size)
    sender.connect(port)
    step_ps = sender.format.byte_ps
    line_free_ps = 0
    pending: list[tuple[int, int]] = []  # (end ps, byte) in line order
    model_rx = bytearray()
    overruns = received = 0
    for kind, value in ops:
        if kind == "write":
            start = max(clock.now_ns * 1000, line_free_ps)
            pending += [(start + (i + 1) * step_ps, b) for i, b in enumerate(value)]
            line_free_ps = start + len(value) * step_ps
            sender.write(value)
        elif kind == "wait":
            clock.advance(value)
        else:
            now_ps = clock.now_ns * 1000
            while pending and pending[0][0] <= now_ps:
                _, byte = pending.pop(0)
                if fifo_size is not None and len(model_rx) >= fifo_size:
                    overruns += 1
                else:
                    model_rx.append(byte)
                    received += 1
            n = len(model_rx) if value < 0 else min(value, len(model_rx))
            expected = bytes(model_rx[:n])
            del model_rx[:n]
            assert port.read(value) == expected
            assert port.overruns == overruns
    clock.advance(max(0, line_free_ps // 1000 + 1 - clock.now_ns))
    for _, byte in pending:
        if fifo_size is not None and len(model_rx) >= fifo_size:
            overruns += 1
        else:
            model_rx.append(byte)
            received += 1
    assert port.read() == bytes(model_rx)
    assert (port.overruns, port.bytes_received) == (overruns, received)
