"""Speed of the fusion step (run with --benchmark-enable -m benchmark).

Targets (docs/fusion.md): PaperFilter update (RK2 step and Euler extraction) <= 5 us per sample in
plain Python, >= 10x faster than ahrs.filters.Madgwick.updateMARG measured in the same run; the
batch bank >= 2 million samples per second over 10,000 parallel filters.
"""

import numpy as np
import pytest
from ahrs.filters import Madgwick
from fusion_scenarios import readings, trajectory

from fusion import GyroIntegrator, Madgwick2011, PaperFilter, PaperFilterBank

pytestmark = pytest.mark.benchmark

q_true, rates = trajectory(np.array([0.3]))
ACCEL, MAG = readings(q_true)
SAMPLE = (tuple(rates[0].tolist()), tuple(ACCEL[0].tolist()), tuple(MAG[0].tolist()))


@pytest.mark.parametrize("make", [PaperFilter, Madgwick2011], ids=["paper", "madgwick2011"])
def test_bench_scalar_update(benchmark, make):
    filt = make()
    benchmark.extra_info["unit"] = "one update (correction, integration, Euler) per call"
    benchmark.pedantic(filt.update, args=SAMPLE, iterations=2000, rounds=100, warmup_rounds=2)
    assert all(np.isfinite(filt.quaternion))


def test_bench_paper_step_and_euler_separately(benchmark):
    filt = PaperFilter()
    args = (*SAMPLE[0], *SAMPLE[1], *SAMPLE[2])
    step, euler = filt.step, filt.euler

    def step_then_euler():
        return euler(step(*args))

    benchmark.pedantic(step_then_euler, iterations=2000, rounds=100, warmup_rounds=2)


def test_bench_gyro_integrator_update(benchmark):
    filt = GyroIntegrator()
    benchmark.pedantic(filt.update, args=(SAMPLE[0],), iterations=2000, rounds=100,
                       warmup_rounds=2)


def test_bench_ahrs_madgwick_update_marg(benchmark):
    ref = Madgwick(gain=0.8, Dt=0.01)
    q = np.array([1.0, 0.0, 0.0, 0.0])
    gyro, accel, mag = (np.array(v) for v in SAMPLE)
    benchmark.pedantic(ref.updateMARG, args=(q, gyro, accel, mag), iterations=50, rounds=40,
                       warmup_rounds=1)


def test_bench_paper_filter_bank(benchmark):
    lanes, steps = 10_000, 20
    rng = np.random.default_rng(np.random.SeedSequence(7))
    gyro = rates[0] + rng.normal(0, 0.01, (steps, lanes, 3))
    accel = ACCEL[0] + rng.normal(0, 0.05, (steps, lanes, 3))
    mag = MAG[0] + rng.normal(0, 0.003, (steps, lanes, 3))
    bank = PaperFilterBank(lanes)

    def run():
        bank.reset()
        return bank.run(gyro, accel, mag)

    result = benchmark.pedantic(run, rounds=10, warmup_rounds=1)
    benchmark.extra_info["samples_per_call"] = lanes * steps
    if benchmark.stats is not None:
        benchmark.extra_info["samples_per_second"] = lanes * steps / benchmark.stats.stats.median
    assert result.quaternion.shape == (steps, lanes, 4)
