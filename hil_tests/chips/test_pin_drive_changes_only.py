"""The ADXL345 and L3G4200D drive an interrupt pin only when its level changes.

The reference is the same chip driving both pins on every update (its memory of the levels it
drove always reads "unknown"): through random routing, polarity and enable writes, data reads
and waits, both give every pin the same level and the same edges at the same virtual times.
"""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st

from emulator.chips.adxl345 import ADXL345
from emulator.chips.l3g4200d import L3G4200D
from emulator.motion import turntable
from emulator.rigs import paper_rig

PINS = ("ADXL_INT1", "ADXL_INT2", "L3G_INT1", "L3G_DRDY")
# (address, register, value mask, value or) of the writes that route and invert the pins:
# ADXL345 INT_ENABLE, INT_MAP, DATA_FORMAT (INT_INVERT, full resolution, +-16 g), FIFO_CTL;
# L3G4200D CTRL_REG3 (routing, H_Lactive), CTRL_REG5 (FIFO_EN), FIFO_CTRL_REG
WRITES = [(0x53, 0x2E, 0xFF, 0x00), (0x53, 0x2F, 0xFF, 0x00), (0x53, 0x31, 0x20, 0x0B),
          (0x53, 0x38, 0xFF, 0x00), (0x69, 0x22, 0xFF, 0x00), (0x69, 0x24, 0x40, 0x00),
          (0x69, 0x2E, 0xFF, 0x00)]
READS = [(0x53, 0x32, 6), (0x53, 0x30, 1), (0x69, 0xA8, 6), (0x69, 0x28, 1), (0x69, 0x2D, 1),
         (0x69, 0x27, 1)]
pin_ops = st.lists(st.one_of(
    st.tuples(st.just("wait"), st.integers(0, 4_000_000)),
    st.tuples(st.just("read"), st.sampled_from(READS)),
    st.tuples(st.just("write"), st.integers(0, len(WRITES) - 1), st.integers(0, 255)),
    st.tuples(st.just("listen"), st.sampled_from(PINS))), min_size=4, max_size=30)
# the routing set up first: ADXL345 INT_ENABLE, INT_MAP, INT_INVERT; L3G4200D CTRL_REG3
routings = st.tuples(st.integers(0, 255), st.integers(0, 255), st.booleans(),
                     st.integers(0, 255))


def _forget_driven_levels(chip: ADXL345 | L3G4200D) -> None:
    """Make ``chip`` drive its pins on every update (what it drove always reads unknown)."""
    names = (("_pin_levels",) if isinstance(chip, ADXL345)
             else ("_int1_level", "_drdy_level"))
    forgetful = {name: property(lambda self: None, lambda self, value: None) for name in names}
    cls = type(chip)
    chip.__class__ = type(f"{cls.__name__}DrivingAlways", (cls,), forgetful)


@settings(deadline=None, max_examples=60)
@given(routings, pin_ops)
def test_pins_see_the_same_levels_and_edges_as_when_driven_on_every_update(routing, ops):
    runs = []
    for always in (False, True):
        rig = paper_rig(3)
        rig.world.set_motion(turntable())
        bus = rig.uav.i2c(1)
        if always:
            _forget_driven_levels(rig.chips["adxl345"])
            _forget_driven_levels(rig.chips["l3g4200d"])
        bus.write(0x53, bytes((0x2C, 0x0C)))
        bus.write(0x53, bytes((0x2D, 0x08)))
        bus.write(0x69, bytes((0x20, 0x8F)))
        rig.clock.advance(150_000_000)
        int_enable, int_map, invert, ctrl_reg3 = routing
        bus.write(0x53, bytes((0x2E, int_enable, int_map)))
        bus.write(0x53, bytes((0x31, 0x2B if invert else 0x0B)))
        bus.write(0x69, bytes((0x22, ctrl_reg3)))
        edges: list[tuple[str, int, int]] = []
        seen = []
        for op in ops:
            if op[0] == "wait":
                rig.clock.advance(op[1])
            elif op[0] == "read":
                address, register, length = op[1]
                seen.append(bus.write_read(address, bytes((register,)), length))
            elif op[0] == "write":
                address, register, mask, fixed = WRITES[op[1]]
                bus.write(address, bytes((register, (op[2] & mask) | fixed)))
            else:
                rig.uav.pin(op[1]).on_edge(
                    lambda pin, level, e=edges, c=rig.clock: e.append((pin.name, level, c.now_ns)))
            seen.append(tuple(rig.uav.pin(name).value for name in PINS))
        seen.append(tuple(rig.uav.pin(name).edges for name in PINS))
        runs.append((seen, edges))
    assert runs[0] == runs[1]
