"""The world's shortcuts give the state's own numbers, bit for bit.

A sensor sample asks the world for one input; the world then evaluates only what that input
needs (``body_rate_at`` for the angular rate, ``attitude_and_accel_at`` for specific force,
``attitude_at`` for the field and for the specific force of a motion that never accelerates).
These tests hold those against ``Motion.state`` for every order in which the three inputs can
be asked at one instant.
"""

from __future__ import annotations

import math
import struct

from hypothesis import given, settings
from hypothesis import strategies as st

from emulator import rotation as rot
from emulator.clock import VirtualClock
from emulator.motion import EulerMotion, sinusoid, static, tumble, turntable
from emulator.world import QUANTITIES, Airframe, World


def _bits(v: tuple[float, ...]) -> tuple[bytes, ...]:
    """Each component's IEEE 754 bits (so that -0.0 and 0.0 differ)."""
    return tuple(struct.pack("<d", x) for x in v)


def _shaking(t: float) -> tuple[float, float, float]:
    return (0.3 * math.sin(7.0 * t), -0.2 * math.cos(5.0 * t), 0.1 * math.sin(3.0 * t))


MOTIONS = {
    "turntable": turntable(),
    "turntable roll": turntable(("roll",)),
    "static": static(10.0, -5.0, 90.0),
    "flat": static(),
    "upside down at yaw 180": static(0.0, 180.0, 180.0),
    "tumble": tumble(),
    "shaken": EulerMotion(sinusoid(1.0, 3.0, 2.0), sinusoid(-2.0, 4.0, 1.5, 30.0),
                          sinusoid(170.0, 15.0, 0.5), _shaking),
}
times_s = st.floats(0.0, 100.0, allow_nan=False)


@settings(max_examples=60)
@given(st.sampled_from(sorted(MOTIONS)), times_s)
def test_motion_shortcuts_give_the_states_numbers(name, t):
    motion = MOTIONS[name]
    s = motion.state(t)
    q, a = motion.attitude_and_accel_at(t)
    assert _bits(q) == _bits(s.attitude)
    assert _bits(a) == _bits(s.linear_accel)
    assert _bits(motion.attitude_at(t)) == _bits(s.attitude)
    assert _bits(motion.body_rate_at(t)) == _bits(s.body_rate)
    if not motion.accelerates:  # the world then takes the acceleration as (0, 0, 0)
        assert _bits(s.linear_accel) == _bits((0.0, 0.0, 0.0))


def test_only_a_motion_with_an_acceleration_accelerates():
    assert [name for name, motion in MOTIONS.items() if motion.accelerates] == ["shaken"]


@given(st.floats(-180, 180), st.floats(0, 90), st.floats(0.01, 20), st.floats(-180, 180),
       times_s)
def test_sinusoid_is_its_formula(mean, amplitude, f, phase, t):
    m, a = math.radians(mean), math.radians(amplitude)
    w, p = 2 * math.pi * f, math.radians(phase)
    expected = (m + a * math.sin(w * t + p), a * w * math.cos(w * t + p))
    assert _bits(sinusoid(mean, amplitude, f, phase)(t)) == _bits(expected)


@settings(max_examples=60)
@given(st.sampled_from(sorted(MOTIONS)), st.permutations(QUANTITIES),
       st.lists(st.integers(0, 10**11), min_size=1, max_size=4))
def test_world_inputs_do_not_depend_on_which_is_asked_first(name, order, times):
    world = World(VirtualClock(), airframe=Airframe((0.01, -0.02, 0.03),
                                                    ((1.01, 0.0, 0.002), (0.0, 0.98, 0.0),
                                                     (0.001, 0.0, 1.0))))
    world.set_motion(MOTIONS[name])
    for t_ns in times:
        s = world.state(t_ns / 1e9)
        c = rot.to_matrix(s.attitude)
        a = s.linear_accel
        field = rot.apply(world.airframe.soft_iron, rot.transpose_apply(c, world.earth.field_enu))
        h = world.airframe.hard_iron_gauss
        expected = {
            "angular_rate": s.body_rate,
            "specific_force": rot.transpose_apply(c, (a[0], a[1], a[2] + world.earth.gravity_mps2)),
            "magnetic_field": (field[0] + h[0], field[1] + h[1], field[2] + h[2]),
        }
        for quantity in order:
            assert _bits(world.source(quantity)(t_ns)) == _bits(expected[quantity])


angles = st.one_of(
    st.floats(-10.0, 10.0),
    st.sampled_from([0.0, -0.0, 5e-324, -5e-324, 1e-310, math.pi, -math.pi, 2 * math.pi,
                     math.pi / 2, 1e-160, 1e-300]),
    st.floats(allow_nan=False, allow_infinity=False))


@settings(max_examples=400)
@given(angles, angles, angles)
def test_from_euler_is_the_product_of_the_axis_rotations(pitch, roll, yaw):
    expected = rot.quat_multiply(rot.quat_multiply(rot.axis_angle((0.0, 0.0, 1.0), yaw),
                                                   rot.axis_angle((1.0, 0.0, 0.0), pitch)),
                                 rot.axis_angle((0.0, 1.0, 0.0), roll))
    assert _bits(rot.from_euler(pitch, roll, yaw)) == _bits(expected)


@settings(max_examples=200)
@given(st.tuples(angles, angles, angles, angles))
def test_to_matrix_is_eq_13(q):
    w, x, y, z = q
    expected = ((1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)),
                (2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)),
                (2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)))
    got = rot.to_matrix(q)
    assert [_bits(row) for row in got] == [_bits(row) for row in expected]


special_angles = st.sampled_from([0.0, -0.0, math.pi / 2, -math.pi / 2, math.pi, -math.pi])
angles = st.one_of(special_angles, st.floats(-4.0, 4.0, allow_nan=False))


@settings(max_examples=300)
@given(st.tuples(angles, angles, angles, angles), st.tuples(angles, angles, angles))
def test_the_rotation_in_one_step_is_transpose_apply_of_to_matrix(q, v):
    assert _bits(rot.transpose_apply_rotation(q, v)) == _bits(rot.transpose_apply(rot.to_matrix(q),
                                                                                  v))


@settings(max_examples=300)
@given(angles, angles, angles, st.sampled_from([0.0, -0.0]), st.sampled_from([0.0, -0.0]),
       st.one_of(st.just(0.0), st.floats(-30.0, 30.0, allow_nan=False)))
def test_the_vertical_short_form_is_the_full_product(pitch, roll, yaw, ax, ay, az):
    """Gravity with no horizontal acceleration: C's third row alone gives ``transpose_apply``'s
    bits whenever it answers, and it leaves every zero-term case to the full product."""
    q = rot.from_euler(pitch, roll, yaw)
    v_z = az + 9.80665
    full = rot.transpose_apply(rot.to_matrix(q), (ax, ay, v_z))
    short = rot.transpose_apply_vertical(q, v_z)
    if short is not None:
        assert _bits(short) == _bits(full)
    else:
        assert 0.0 in full or v_z == 0.0
