"""Motion profiles: attitude and body rate agree (integrating the rate reproduces the attitude)."""

import math

import pytest

from emulator import motion
from emulator import rotation as rot
from emulator.clock import VirtualClock
from emulator.errors import ConfigError
from emulator.world import World


def integrate(profile, t0, t1, dt=1e-4):
    """RK4 on q' = 1/2 q (x) (0, w) from the profile's reported body rate."""
    q = profile.state(t0).attitude
    n = round((t1 - t0) / dt)

    def deriv(q, t):
        w = profile.state(t).body_rate
        return tuple(0.5 * c for c in rot.quat_multiply(q, (0.0, *w)))

    t = t0
    for _ in range(n):
        k1 = deriv(q, t)
        k2 = deriv(tuple(a + 0.5 * dt * b for a, b in zip(q, k1, strict=True)), t + dt / 2)
        k3 = deriv(tuple(a + 0.5 * dt * b for a, b in zip(q, k2, strict=True)), t + dt / 2)
        k4 = deriv(tuple(a + dt * b for a, b in zip(q, k3, strict=True)), t + dt)
        q = tuple(a + dt / 6 * (b + 2 * c + 2 * d + e)
                  for a, b, c, d, e in zip(q, k1, k2, k3, k4, strict=True))
        t += dt
    return rot.quat_normalise(q)


def angle_between(a, b):
    """Rotation angle between two attitudes, in degrees (asin of the relative vector part)."""
    w, x, y, z = a
    rel = rot.quat_multiply((w, -x, -y, -z), b)
    return math.degrees(2 * math.asin(min(1.0, math.sqrt(sum(c * c for c in rel[1:])))))


@pytest.mark.parametrize("profile", [
    motion.turntable(("pitch",)), motion.turntable(("roll",)), motion.turntable(("yaw",)),
    motion.turntable(), motion.tumble(), motion.six_faces(hold_s=0.3, move_s=0.4),
    motion.MicroVibration(burst_rate_hz=5, burst_s=0.5, seed=3),
], ids=["tt-pitch", "tt-roll", "tt-yaw", "tt-all", "tumble", "six-faces", "vibration"])
def test_reported_rate_integrates_to_reported_attitude(profile):
    assert angle_between(integrate(profile, 0.1, 1.1), profile.state(1.1).attitude) < 1e-6


def test_turntable_follows_the_paper_sinusoids():
    clock = VirtualClock()
    world = World(clock)
    world.set_motion(motion.turntable())
    pitch, roll, yaw = world.euler_deg(500_000_000)  # t = 0.5 s
    assert pitch == pytest.approx(25 * math.sin(2 * math.pi * 0.5 * 0.5), abs=1e-9)
    assert roll == pytest.approx(20 * math.sin(2 * math.pi * 0.5), abs=1e-9)
    assert abs(((yaw - 180 - 20 * math.sin(2 * math.pi * 0.5)) + 180) % 360 - 180) < 1e-9


def test_six_faces_put_each_axis_up_then_down():
    profile = motion.six_faces()
    world = World(VirtualClock())
    world.set_motion(profile)
    ups = []
    for start, end in profile.hold_windows():
        f = world.specific_force(int((start + end) / 2 * 1e9))
        axis = max(range(3), key=lambda k: abs(f[k]))
        ups.append((axis, 1 if f[axis] > 0 else -1))
    assert ups == [(2, 1), (2, -1), (0, 1), (0, -1), (1, 1), (1, -1)]


def test_tumble_points_every_axis_near_every_field_direction():
    profile = motion.tumble()
    world = World(VirtualClock())
    world.set_motion(profile)
    lo = [1.0] * 3
    hi = [-1.0] * 3
    for i in range(6000):
        b = world.magnetic_field(i * 10_000_000)
        for k in range(3):
            lo[k] = min(lo[k], b[k])
            hi[k] = max(hi[k], b[k])
    for k in range(3):
        assert hi[k] > 0.44 and lo[k] < -0.44


def test_micro_vibration_is_intermittent_and_adds_specific_force():
    profile = motion.MicroVibration(seed=1)
    world = World(VirtualClock())
    world.set_motion(profile)
    assert profile.bursts and all(b.duration_s == profile.burst_s for b in profile.bursts)
    quiet = profile.bursts[0].start_s / 2
    assert world.specific_force(int(quiet * 1e9)) == pytest.approx((0.0, 0.0, 9.80665))
    burst = profile.bursts[0]
    peak = max(abs(world.specific_force(int((burst.start_s + burst.duration_s * k / 200) * 1e9))[2]
                   - 9.80665) for k in range(200))
    assert 0.1 < peak < 1.5
    assert motion.MicroVibration(seed=1).bursts == profile.bursts
    assert motion.MicroVibration(seed=2).bursts != profile.bursts


def test_recorded_trajectory_from_csv(tmp_path):
    path = tmp_path / "traj.csv"
    path.write_text("t_s,pitch_deg,roll_deg,yaw_deg\n0,0,0,170\n1,10,0,-170\n2,10,5,-170\n")
    traj = motion.RecordedTrajectory(path)
    world = World(VirtualClock())
    world.set_motion(traj)
    pitch, _, yaw = world.euler_deg(500_000_000)
    assert pitch == pytest.approx(5.0)
    assert abs(yaw) == pytest.approx(180.0)  # yaw unwrapped through +-180
    assert angle_between(integrate(traj, 0.2, 0.9), traj.state(0.9).attitude) < 1e-6
    bad = tmp_path / "bad.csv"
    bad.write_text("t_s,pitch_deg\n0,1\n")
    with pytest.raises(ConfigError, match="missing roll_deg"):
        motion.RecordedTrajectory(bad)


def test_phased_motion_restarts_time_per_phase():
    phased = motion.PhasedMotion([motion.Phase("a", 1.0, motion.static(pitch=10)),
                                  motion.Phase("b", 2.0, motion.turntable(("roll",)))])
    assert phased.duration_s == 3.0
    assert phased.phase_at(1.5) == (1, 0.5)
    with pytest.raises(ConfigError, match="duration_s"):
        motion.PhasedMotion([motion.Phase("x", 0, motion.static())])
