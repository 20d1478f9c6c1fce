"""Operations on the paper rig's IIC bus for the one-call read tests, and what they leave.

``run_operations`` plays a list of operations on a fresh paper rig, with the bus log on
(``general``: every transaction through ``I2CBus.transfer``, the reference) or off, and returns
everything an operation can change: bytes and errors, virtual times and the carry, transaction
counts, each chip's registers, pointer and answer, the spans a time filter saw, pin edges and
misuse reports. Operations:

- ``("read", address, pointer, length)``: one ``write_read`` of ``length`` bytes;
- ``("run", address, pointers)``: one ``read_registers_singly``;
- ``("write", index)``: ``writes[index]``, an (address, register, value);
- ``("wait", ns)``: the clock advances;
- ``("event", ns, address or None)``: a clock event after ``ns``; with an address, it turns
  that chip's answer around;
- ``("filter", address)``: a time filter on the chip (as a sensor fault installs) that notes
  every span and lets it through;
- ``("listen", pin)``: someone listens to the pin's edges.
"""

from __future__ import annotations

from emulator.errors import NackError
from emulator.i2c import I2CTiming
from emulator.motion import turntable
from emulator.rigs import paper_rig

CHIPS = {0x53: "adxl345", 0x69: "l3g4200d", 0x1E: "hmc5883l"}
# register writes that set the chips measuring, and some that move their schedules (ADXL345
# BW_RATE and POWER_CTL, L3G4200D CTRL_REG1, CTRL_REG4 (BDU) and CTRL_REG5 (FIFO), HMC5883L
# CRA and MR)
WRITES = [(0x53, 0x2C, 0x0C), (0x53, 0x2D, 0x08), (0x53, 0x2C, 0x0F), (0x53, 0x2D, 0x00),
          (0x69, 0x20, 0x8F), (0x69, 0x20, 0x0F), (0x69, 0x23, 0x80), (0x69, 0x24, 0x40),
          (0x69, 0x2E, 0x40), (0x1E, 0x00, 0x18), (0x1E, 0x02, 0x00), (0x1E, 0x02, 0x01)]
TIMINGS = {"hw-100k": I2CTiming.hardware(100_000), "hw-400k": I2CTiming.hardware(400_000),
           "bitbang": I2CTiming.bitbang(97), "bitbang+": I2CTiming.bitbang(13, 72_000_000, 5)}


def run_operations(ops: list[tuple], *, general: bool, settled: bool,
                   writes: list[tuple[int, int, int]] = WRITES) -> list:
    """Play ``ops`` on a paper rig in the turntable world; everything they left (above)."""
    rig = paper_rig(3, settled=settled)
    rig.world.set_motion(turntable())
    bus = rig.uav.i2c(1)
    if general:
        bus.enable_log()
    seen: list = []

    def passing(chip):
        """A time filter that notes each span and lets all of it through."""
        def let_through(then: int, now: int) -> None:
            seen.append(("span", chip.name, then, now))
            chip._advance(then, now)
        return let_through

    def toggle(address: int | None) -> None:
        seen.append(("event", rig.clock.now_ns))
        if address is not None:
            chip = rig.chips[CHIPS[address]]
            chip.responding = not chip.responding

    for op in ops:
        try:
            if op[0] == "read":
                _, address, pointer, length = op
                seen.append(bus.write_read(address, bytes((pointer,)), length))
            elif op[0] == "run":
                seen.append(bus.read_registers_singly(op[1], op[2]))
            elif op[0] == "write":
                address, register, value = writes[op[1]]
                bus.write(address, bytes((register, value)))
            elif op[0] == "wait":
                rig.clock.advance(op[1])
            elif op[0] == "filter":
                chip = rig.chips[CHIPS[op[1]]]
                chip.time_filter = passing(chip)
            elif op[0] == "listen":
                rig.uav.pin(op[1]).on_edge(
                    lambda _pin, level: seen.append(("edge", rig.clock.now_ns, level)))
            else:
                rig.clock.schedule_after(op[1], toggle, op[2])
        except NackError as error:
            seen.append(str(error))
        seen.append((rig.clock.now_ns, bus._carry_ps, bus.transactions))
    for address, name in CHIPS.items():
        chip = rig.chips[name]
        chip.sync()
        port = bus.devices[address]
        seen.append((bytes(chip.regs.values), port.pointer, port.increment, chip.responding))
    seen.append([(r.time_ns, r.source, r.message) for r in rig.misuse.records])
    return seen
