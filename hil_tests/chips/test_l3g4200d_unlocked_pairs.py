"""L3G4200D OUT registers: every pair that BDU does not lock shows the current data.

Section 3.4 (CTRL_REG4 BDU) and 6.1: with BDU a pair keeps its value from the read of its first
byte until its second; unlocked pairs show the newest sample in bypass, the FIFO's oldest entry
in the FIFO modes (an empty FIFO shows the last data again). The chip relies on this when BDU
releases a pair: only that pair is updated (l3g4200d.py ``_read_out_byte``). After any mix of
configuration writes, single and burst reads, INT1 events and time, refreshing every unlocked
pair must change nothing.
"""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from emulator.motion import turntable
from emulator.rigs import paper_rig

GYRO = 0x69
# CTRL_REG1 rates and power, CTRL_REG4 BDU/BLE, CTRL_REG5 FIFO_EN/Out_Sel, FIFO_CTRL_REG modes
# (bypass, FIFO, stream, stream-to-FIFO, bypass-to-stream), INT1 events that fire on the
# turntable's rates (INT1_CFG, a low threshold)
WRITES = [(0x20, 0x0F), (0x20, 0xCF), (0x20, 0x4B), (0x20, 0x00), (0x23, 0x80), (0x23, 0xC0),
          (0x23, 0x00), (0x24, 0x40), (0x24, 0x42), (0x24, 0x00), (0x2E, 0x00), (0x2E, 0x25),
          (0x2E, 0x45), (0x2E, 0x65), (0x2E, 0x85), (0x30, 0x2A), (0x30, 0x00), (0x32, 0x00),
          (0x33, 0x10)]
operations = st.lists(st.one_of(
    st.tuples(st.just("write"), st.sampled_from(WRITES)),
    st.tuples(st.just("read"), st.sampled_from([0x28, 0x29, 0x2A, 0x2B, 0x2C, 0x2D, 0xA8]),
              st.integers(1, 12)),
    st.tuples(st.just("wait"), st.integers(0, 30_000_000))), min_size=1, max_size=40)


@settings(deadline=None, max_examples=60)
@given(operations)
def test_every_unlocked_pair_shows_the_current_data(ops):
    rig = paper_rig(4)
    rig.world.set_motion(turntable())
    bus = rig.uav.i2c(1)
    gyro = rig.chips["l3g4200d"]
    bus.write(GYRO, bytes((0x20, 0x0F)))  # measuring at 100 Hz, past the turn-on, with BDU
    bus.write(GYRO, bytes((0x23, 0x80)))
    rig.clock.advance(150_000_000)
    for op in ops:
        if op[0] == "write":
            bus.write(GYRO, bytes(op[1]))
        elif op[0] == "read":
            bus.write_read(GYRO, bytes((op[1],)), op[2])
        else:
            rig.clock.advance(op[1])
        gyro.sync()
        shown = list(gyro._out)
        gyro._refresh_out()
        assert gyro._out == shown
