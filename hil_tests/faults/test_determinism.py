"""Same seed, same injected faults, bit for bit: in one process, in a fresh one, and whatever
other faults are installed beside them."""

import json
import subprocess
import sys
from pathlib import Path

from emulator.faults import FaultTiming, FramingErrors, ReadBitErrors
from emulator.rigs import paper_rig

from .workload import example_scenario, run

ROOT = Path(__file__).resolve().parents[2]


def test_same_seed_same_run_and_another_seed_another():
    scenario = example_scenario()
    first = run(scenario, 11, duration_s=5.0)
    assert run(scenario, 11, duration_s=5.0) == first
    other = run(scenario, 12, duration_s=5.0)
    assert other[0] != first[0]
    assert other[1] != first[1]


def test_a_fresh_interpreter_gets_the_same_bits():
    scenario = example_scenario()
    here = run(scenario, 11, duration_s=2.0)
    script = ("import json; from hil_tests.faults.workload import example_scenario, run; "
              "print(json.dumps(run(example_scenario(), 11, duration_s=2.0)))")
    out = subprocess.run([sys.executable, "-c", script], cwd=ROOT, capture_output=True,
                         text=True, check=True, env={"PYTHONHASHSEED": "random", "PATH": ""})
    digest, injected = json.loads(out.stdout)
    assert (digest, injected) == here


def _framing_positions(extra_fault: bool) -> list[int]:
    rig = paper_rig(5)
    fault = FramingErrors(FaultTiming(probability=0.05), name="line", seed=5)
    fault.install(rig.pc_port)
    if extra_fault:
        ReadBitErrors(0x1E, timing=FaultTiming(probability=0.5), name="mag bits",
                      seed=5).install(rig.uav.i2c(1))
        for _ in range(20):
            rig.uav.i2c(1).write_read(0x1E, b"\x03", 6)
    rig.ground.uart(1).write(b"\x55" * 500)
    rig.clock.advance(100_000_000)
    data = rig.pc_port.read()
    return [i for i, b in enumerate(data) if b == 0]


def test_another_fault_does_not_change_a_faults_draws():
    alone = _framing_positions(extra_fault=False)
    assert alone and _framing_positions(extra_fault=True) == alone
