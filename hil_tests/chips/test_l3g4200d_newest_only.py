"""L3G4200D in bypass: a catch-up over many samples delivers only the newest in full.

The samples before it are replaced in the OUT registers before anyone can read them, so they
only set STATUS_REG's flags (l3g4200d.md section 3.8: ZYXDA/xDA set, ZYXOR/xOR when the
previous data were unread). The reference is the same chip brought up to date at every sample
instant, so that each catch-up delivers exactly one sample through the general path.
"""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from emulator.motion import turntable
from emulator.rigs import paper_rig

GYRO = 0x69
READS = [(0x27, 1), (0xA8, 6), (0x28, 1), (0x2B, 1), (0x2D, 1), (0xA7, 7)]
# waits in sample periods: short enough that the chip computes every sample (longer gaps skip
# what no register can show, l3g4200d.py _skip_unobservable, which is tested elsewhere)
steps = st.lists(st.tuples(st.integers(0, 30), st.floats(0.0, 0.99), st.sampled_from(READS)),
                 min_size=1, max_size=12)


@settings(deadline=None, max_examples=40)
@given(st.sampled_from((0x00, 0x40, 0x80, 0xC0)), st.integers(1, 7),
       st.sampled_from((0x00, 0x01, 0x02, 0x12)), st.booleans(), steps)
def test_long_catch_ups_read_like_sample_by_sample_ones(rate, axes, ctrl_reg5, bdu, ops):
    runs = []
    for each_sample in (False, True):
        rig = paper_rig(5)
        rig.world.set_motion(turntable())
        bus = rig.uav.i2c(1)
        bus.write(GYRO, bytes((0x20, rate | 0x08 | axes)))
        bus.write(GYRO, bytes((0x23, 0x80 if bdu else 0x00)))
        bus.write(GYRO, bytes((0x24, ctrl_reg5)))
        gyro = rig.chips["l3g4200d"]
        rig.clock.advance(150_000_000)
        gyro.sync()  # past the turn-on time, caught up the same way in both runs
        period = gyro._period_ns
        seen = []
        for periods, fraction, (register, length) in ops:
            wait = periods * period + int(fraction * period)
            if each_sample:
                end = rig.clock.now_ns + wait
                while rig.clock.now_ns < end:
                    rig.clock.advance(min(period, end - rig.clock.now_ns))
                    gyro.sync()
            else:
                rig.clock.advance(wait)
            seen.append(bus.write_read(GYRO, bytes((register,)), length))
        runs.append(seen)
    assert runs[0] == runs[1]
