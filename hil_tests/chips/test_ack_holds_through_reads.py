"""The IIC address ACK of the ADXL345, L3G4200D and HMC5883L holds through register reads.

Each declares ``ack_holds_through_reads``: only a clock event (a fault's window) or a register
write can turn its ACK into a NACK; time alone only turns the HMC5883L's power-up NACK into an
ACK (hmc5883l.md §3.3). The IIC port relies on it to ask once per run of reads
(``I2CRegisterPort.i2c_read_registers_singly``); the runs themselves are held to the general
transactions in hil_tests/foundation/test_i2c_single_register_runs.py.
"""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from emulator.chips.adxl345 import ADXL345
from emulator.chips.base import I2CRegisterPort, RegisterChip
from emulator.chips.hmc5883l import HMC5883L
from emulator.chips.l3g4200d import L3G4200D
from emulator.clock import VirtualClock

PARTS = {"ADXL345": ADXL345, "L3G4200D": L3G4200D, "HMC5883L": HMC5883L}

reads = st.lists(st.one_of(
    st.tuples(st.just("single"), st.integers(0, 0x7F), st.booleans()),
    st.tuples(st.just("block"), st.integers(0, 0x7F), st.integers(1, 8), st.booleans()),
    st.tuples(st.just("wait"), st.integers(0, 300_000))), min_size=1, max_size=40)


@settings(deadline=None, max_examples=40)
@given(st.sampled_from(sorted(PARTS)), reads)
def test_no_read_and_no_time_turns_an_ack_into_a_nack(part, ops):
    clock = VirtualClock()
    chip = PARTS[part](clock, rng=np.random.default_rng(1))
    assert chip.ack_holds_through_reads
    size = chip.register_map.size
    acked = chip.i2c_acknowledges()
    for op in ops:
        if op[0] == "wait":
            clock.advance(op[1])
        elif op[0] == "single":
            chip.read_single(op[1] % size, op[2])
            chip.end_access()
        else:
            chip.read_block(op[1] % size, op[2], op[3])
            chip.end_access()
        now = chip.i2c_acknowledges()
        assert now or not acked  # an ACK stays an ACK
        acked = now
    assert acked or part == "HMC5883L"  # only the HMC5883L's power-up NACKs at all


def test_the_port_asks_a_chip_whose_ack_holds_once_per_run():
    clock = VirtualClock()
    chip = L3G4200D(clock, rng=np.random.default_rng(1))
    asked = []
    chip.i2c_acknowledges = lambda: asked.append(clock.now_ns) or True  # type: ignore[method-assign]
    port = I2CRegisterPort(chip, chip.i2c_address)
    data, nacked = port.i2c_read_registers_singly(bytes(range(0x28, 0x2E)), clock, 0,
                                                  tuple((100 * i, 100 * i + 50) for i in range(6)),
                                                  10_000)
    assert (len(data), nacked, asked) == (6, False, [0])


def test_a_generic_register_chip_is_asked_at_every_address():
    assert RegisterChip.ack_holds_through_reads is False



def test_the_ports_decoded_runs_stay_those_of_the_pointer_bytes():
    """The port keeps each run's decoded pointers (a function of the bytes alone) and empties
    the store when many kinds of run come: every run still reads what one read_single per
    pointer gives, with L3G4200D sub-address bit 7 as the auto-increment flag (section 2.1)."""
    clocks = VirtualClock(), VirtualClock()
    run_chip, reference = (L3G4200D(c, rng=np.random.default_rng(1)) for c in clocks)
    port = I2CRegisterPort(run_chip, run_chip.i2c_address)
    instants = ((0, 50), (100, 150))
    for first in range(0x0F, 0x39):
        for auto in (0x00, 0x80):
            pointers = bytes((auto | first, auto | (first + 1)))
            data, nacked = port.i2c_read_registers_singly(pointers, clocks[0], 0, instants,
                                                          10_000)
            expected = b"".join(reference.read_single(p & 0x7F, bool(auto))[0] for p in pointers)
            after = reference.next_address(first + 1, bool(auto))
            assert (data, nacked, port.pointer, port.increment) == (expected, False, after,
                                                                    bool(auto))
    assert len(port._decoded_runs) <= 64
