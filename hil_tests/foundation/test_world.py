"""World: Earth's gravity and field, held and spinning attitudes, and their consistency."""

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from emulator import rotation as rot
from emulator.clock import VirtualClock
from emulator.errors import ConfigError
from emulator.world import Airframe, Earth, Mount, World

G = 9.80665


def close(a, b, tol=1e-9):
    return all(abs(x - y) <= tol for x, y in zip(a, b, strict=True))


def test_flat_and_still_reads_plus_one_g_up():
    world = World(VirtualClock())
    assert close(world.specific_force(0), (0.0, 0.0, G))
    assert world.angular_rate(0) == (0.0, 0.0, 0.0)


def test_nose_up_is_positive_pitch_and_puts_gravity_on_forward():
    world = World(VirtualClock())
    world.hold(pitch=30)
    f = world.specific_force(0)
    assert close(f, (0.0, G * math.sin(math.radians(30)), G * math.cos(math.radians(30))))


def test_positive_roll_lowers_the_right_side():
    # NOTES eq. 14 with the physical sign: f_x = -g sin(roll) cos(pitch)
    world = World(VirtualClock())
    world.hold(roll=20)
    f = world.specific_force(0)
    assert f[0] == pytest.approx(-G * math.sin(math.radians(20)))


def test_default_field_is_guangzhou_and_moves_to_x_after_a_left_turn():
    earth = Earth()
    world = World(VirtualClock(), earth)
    b = world.magnetic_field(0)
    total = math.sqrt(sum(c * c for c in b))
    assert total == pytest.approx(0.46)
    dip = math.degrees(math.atan2(-b[2], math.hypot(b[0], b[1])))
    assert dip == pytest.approx(34.17)
    assert abs(b[0]) < 0.012  # only the 1 deg 32' declination
    world.hold(yaw=90)  # nose to the west: the right side faces north
    b = world.magnetic_field(0)
    assert b[0] == pytest.approx(0.46 * math.cos(math.radians(34.17)) *
                                 math.cos(math.radians(earth.declination_deg)))
    assert abs(b[1]) < 0.012


@given(st.floats(-80, 80), st.floats(-179, 179), st.floats(-179, 179))
def test_hold_reports_the_attitude_it_was_given(pitch, roll, yaw):
    world = World(VirtualClock())
    world.hold(pitch=pitch, roll=roll, yaw=yaw)
    p, r, y = world.euler_deg(0)
    assert (p, r, y) == pytest.approx((pitch, roll, yaw), abs=1e-9)


def test_integrating_the_reported_rate_reproduces_the_attitude():
    clock = VirtualClock()
    world = World(clock)
    world.hold(pitch=10, roll=-5, yaw=30)
    world.spin(x=20, y=-35, z=50)
    q = world.state(0.0).attitude
    dt_ns = 100_000
    for step in range(20_000):  # 2 s
        w = world.angular_rate(step * dt_ns)
        q = rot.quat_multiply(q, rot.rotation_vector(tuple(c * dt_ns / 1e9 for c in w)))
    truth = world.state(2.0).attitude
    assert close(rot.quat_normalise(q), rot.quat_normalise(truth), 1e-9)


def test_spin_about_up_turns_yaw_by_rate_times_time():
    clock = VirtualClock()
    world = World(clock)
    world.spin(z=90)
    assert world.euler_deg(1_000_000_000)[2] == pytest.approx(90)


def test_specific_force_includes_linear_acceleration_and_iron_shifts_the_field():
    from emulator.world import MotionState

    class Accelerating:
        def state(self, t_s):
            return MotionState((1.0, 0.0, 0.0, 0.0), linear_accel=(0.0, 2.0, 0.0))

    world = World(VirtualClock(), airframe=Airframe(hard_iron_gauss=(0.1, 0.0, 0.0)))
    world.set_motion(Accelerating())
    assert close(world.specific_force(0), (0.0, 2.0, G))
    assert world.magnetic_field(0)[0] == pytest.approx(Earth().field_enu[0] + 0.1)


def test_mounts_map_body_axes_to_chip_axes():
    world = World(VirtualClock())
    world.hold(pitch=30)
    chip = world.source("specific_force", Mount.axes("y", "-x", "z"))
    f = chip(0)
    assert f[0] == pytest.approx(G * 0.5) and f[1] == pytest.approx(0.0)
    with pytest.raises(ConfigError, match="right-handed"):
        Mount.axes("x", "y", "-z")
    with pytest.raises(ConfigError, match="quantity="):
        world.source("pressure")


def test_bad_angles_name_the_argument():
    world = World(VirtualClock())
    with pytest.raises(ConfigError, match="pitch=nan"):
        world.hold(pitch=float("nan"))
    with pytest.raises(ConfigError, match="inclination_deg=100"):
        Earth(inclination_deg=100)


def test_changing_the_motion_keeps_the_past_for_lazy_chips():
    clock = VirtualClock()
    world = World(clock)
    world.hold(pitch=10)
    clock.advance(1_000_000_000)
    world.hold(pitch=-20)
    assert world.euler_deg(500_000_000)[0] == pytest.approx(10)
    assert world.euler_deg(1_500_000_000)[0] == pytest.approx(-20)


def test_local_time_motion_starts_at_its_own_zero():
    from emulator import motion

    clock = VirtualClock()
    world = World(clock)
    clock.advance(3_000_000_000)
    world.set_motion(motion.turntable(("pitch",)), local_time=True)
    assert world.euler_deg(3_000_000_000)[0] == pytest.approx(0.0, abs=1e-9)
    assert world.euler_deg(3_500_000_000)[0] == pytest.approx(25.0)
