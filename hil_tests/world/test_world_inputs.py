"""A chip's world input (``World.source``): the function the world makes for itself as it is
gives the general path's numbers, bit for bit, and is made again whenever the world changes.

The general path is the reference: the state of the motion in force at the sample's time
(``World.state``), through C_b^n, gravity, Earth's field, the iron and the mounting.
"""

from __future__ import annotations

import math
import struct

from hypothesis import given, settings
from hypothesis import strategies as st

from emulator import rotation as rot
from emulator.clock import VirtualClock
from emulator.motion import (
    Constant,
    EulerMotion,
    MicroVibration,
    Sinusoid,
    sinusoid,
    static,
    tumble,
    turntable,
)
from emulator.world import QUANTITIES, Airframe, Earth, Hold, Mount, World


def _bits(v: tuple[float, ...]) -> tuple[bytes, ...]:
    """Each component's IEEE 754 bits (so that -0.0 and 0.0 differ)."""
    return tuple(struct.pack("<d", x) for x in v)


def _reference(world: World, quantity: str, t_ns: int, mount: Mount | None) -> tuple:
    """``quantity`` at ``t_ns`` from the state alone, the operations of the step-by-step path."""
    s = world.state(t_ns / 1e9)
    c = rot.to_matrix(s.attitude)
    a = s.linear_accel
    if quantity == "angular_rate":
        v = s.body_rate
    elif quantity == "specific_force":
        v = rot.transpose_apply(c, (a[0], a[1], a[2] + world.earth.gravity_mps2))
    else:
        b = rot.apply(world.airframe.soft_iron, rot.transpose_apply(c, world.earth.field_enu))
        h = world.airframe.hard_iron_gauss
        v = (b[0] + h[0], b[1] + h[1], b[2] + h[2])
    return v if mount is None else rot.apply(mount.chip_from_body, v)


def _pushed(t: float) -> tuple[float, float, float]:
    return (0.2 * math.sin(3.0 * t), 0.0, -0.1 * math.cos(2.0 * t))


def _wobble(t: float) -> tuple[float, float]:
    return 0.1 * math.sin(t), 0.1 * math.cos(t)


MOTIONS = (
    turntable(),
    turntable(("yaw",)),
    static(10.0, -5.0, 90.0),
    static(),
    tumble(),
    EulerMotion(_wobble, Constant(0.3), Sinusoid(1.0, 0.2, 4.0, 0.5), _pushed),
    EulerMotion(Constant(-0.0), _wobble, Constant(math.pi)),
    Hold(rot.from_euler(0.2, -0.4, 1.0)),
    MicroVibration(burst_rate_hz=4.0, burst_s=0.5, seed=2),
)
MOUNTS = (None, Mount(), Mount.axes("y", "-x", "z"), Mount.misaligned(1.0, -2.0, 0.5))
IRON = (Airframe(), Airframe((0.01, -0.02, 0.03), ((1.01, 0.0, 0.002), (0.0, 0.98, 0.0),
                                                   (0.001, 0.0, 1.0))))
EARTHS = (Earth(), Earth(gravity_mps2=9.79, field_gauss=0.5, inclination_deg=-40.0))

changes = st.one_of(
    st.tuples(st.just("motion"), st.integers(0, len(MOTIONS) - 1), st.booleans()),
    st.tuples(st.just("hold"), st.floats(-90, 90), st.floats(-180, 180)),
    st.tuples(st.just("spin"), st.floats(-200, 200), st.floats(-200, 200)),
    st.tuples(st.just("airframe"), st.integers(0, len(IRON) - 1)),
    st.tuples(st.just("earth"), st.integers(0, len(EARTHS) - 1)),
    st.tuples(st.just("assign motion"), st.integers(0, len(MOTIONS) - 1)),
)


def _change(world: World, change: tuple) -> None:
    kind = change[0]
    if kind == "motion":
        world.set_motion(MOTIONS[change[1]], local_time=change[2])
    elif kind == "hold":
        world.hold(change[1], change[2])
    elif kind == "spin":
        world.spin(change[1], 0.0, change[2])
    elif kind == "airframe":
        world.airframe = IRON[change[1]]
    elif kind == "earth":
        world.earth = EARTHS[change[1]]
    else:
        world.motion = MOTIONS[change[1]]


@settings(max_examples=120, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 3 * 10**9), changes), max_size=5),
       st.lists(st.integers(0, 12 * 10**9), min_size=1, max_size=6),
       st.integers(0, len(MOUNTS) - 1))
def test_inputs_made_for_the_world_give_the_general_paths_numbers(steps, times, mount_index):
    """After any sequence of changes, each input's ``at`` at any time (before the motion in
    force began too) is the state's numbers, and calling the input is the same."""
    clock = VirtualClock()
    world = World(clock)
    mount = MOUNTS[mount_index]
    inputs = {q: world.source(q, mount) for q in QUANTITIES}
    expected_mount = None if mount is None or mount == Mount() else mount
    for wait_ns, change in steps:
        clock.advance(wait_ns)
        _change(world, change)
    for t_ns in times:
        for quantity, world_input in inputs.items():
            want = _bits(_reference(world, quantity, t_ns, expected_mount))
            assert _bits(world_input.at(t_ns)) == want
            assert _bits(world_input(t_ns)) == want
            body = getattr(world, quantity)(t_ns)
            assert _bits(body) == _bits(_reference(world, quantity, t_ns, None))


def test_each_change_of_the_world_reaches_inputs_made_before_it():
    clock = VirtualClock()
    world = World(clock)
    force, field, rate = (world.source(q) for q in
                          ("specific_force", "magnetic_field", "angular_rate"))
    assert force.at(0) == (0.0, 0.0, 9.80665)
    world.earth = Earth(gravity_mps2=9.5)
    assert force.at(0) == (0.0, 0.0, 9.5)
    before = field.at(0)
    world.airframe = Airframe(hard_iron_gauss=(0.1, 0.0, 0.0))
    assert field.at(0) == (before[0] + 0.1, before[1], before[2])
    world.motion = turntable()
    assert rate.at(250_000_000) == turntable().body_rate_at(0.25)
    clock.advance(10**9)
    world.spin(z=90.0)
    assert rate.at(2 * 10**9) == (0.0, 0.0, math.radians(90.0))
    assert rate.at(250_000_000) == turntable().body_rate_at(0.25)  # the past stays the past


def test_inputs_nobody_keeps_are_let_go():
    world = World(VirtualClock())
    kept = world.source("angular_rate")
    for _ in range(50):
        world.source("specific_force")(0)
    assert set(world._inputs) == {kept}


@settings(max_examples=200)
@given(st.sampled_from(["sinusoid", "constant", "other"]),
       st.sampled_from(["sinusoid", "constant", "other"]),
       st.sampled_from(["sinusoid", "constant", "other"]),
       st.booleans(), st.floats(-50.0, 50.0, allow_nan=False))
def test_euler_motion_shortcuts_for_every_kind_of_angle_function(p, r, y, pushed, t):
    """Sinusoids and constants are written out in the motion's own functions, any other angle
    function is called: every mix gives ``state``'s bits."""
    kinds = {"sinusoid": sinusoid(5.0, 30.0, 0.7, 20.0), "constant": Constant(-0.0),
             "other": _wobble}
    motion = EulerMotion(kinds[p], kinds[r], kinds[y], _pushed if pushed else None)
    s = motion.state(t)
    q, a = motion.attitude_and_accel_at(t)
    assert _bits(q) == _bits(s.attitude)
    assert _bits(a) == _bits(s.linear_accel)
    assert _bits(motion.body_rate_at(t)) == _bits(s.body_rate)
