"""The as-printed gradient (J^T e term by term) is the same filter as the factored one."""

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from fusion import PaperFilter, PaperFilterAsPrinted
from fusion.scalar_ops import MATH_OPS


@given(st.integers(0, 2**32 - 1))
def test_as_printed_gradient_follows_the_factored_filter(seed):
    rng = np.random.default_rng(seed)
    factored, printed = PaperFilter(), PaperFilterAsPrinted()
    for _ in range(50):
        gyro = tuple(rng.normal(0, 0.5, 3))
        accel = tuple(rng.normal(0, 1, 3) + np.array([0, 0, 9.8]))
        mag = tuple(rng.normal(0, 0.1, 3) + np.array([0, 0.38, -0.26]))
        qa = factored.update(gyro, accel, mag)
        qb = printed.update(gyro, accel, mag)
        assert np.max(np.abs(np.subtract(qa, qb))) < 1e-12


def test_as_printed_gradient_is_the_same_direction_without_a_magnetometer():
    q = (0.9, 0.1, -0.2, 0.3)
    n = np.linalg.norm(q)
    q = tuple(c / n for c in q)
    ref = (0.1, -0.2, -0.97, 0.0, 0.0, 0.0, False)
    a = PaperFilter(ops=MATH_OPS)._correction(*q, ref)
    b = PaperFilterAsPrinted(ops=MATH_OPS)._correction(*q, ref)
    assert np.allclose(a, b, atol=1e-15)
