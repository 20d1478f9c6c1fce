"""NoiseStream: standard-normal triples taken from blocks of draws, in draw order."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from emulator.chips.base import NoiseStream
from emulator.errors import ConfigError


def _expected_triples(seed: int, block: int, count: int) -> list[tuple[float, float, float]]:
    """Each block of ``block`` draws of the generator, cut into its ``block // 3`` triples."""
    rng = np.random.default_rng(seed)
    triples: list[tuple[float, float, float]] = []
    while len(triples) < count:
        draws = rng.standard_normal(block).tolist()
        triples += [tuple(draws[i:i + 3]) for i in range(0, block - 2, 3)]
    return triples[:count]


@given(block=st.integers(3, 40), count=st.integers(0, 120), seed=st.integers(0, 3))
def test_the_triples_are_the_blocks_draws_in_order(block, count, seed):
    stream = NoiseStream(np.random.default_rng(seed), block=block)
    assert [stream.next3() for _ in range(count)] == _expected_triples(seed, block, count)


@given(block=st.integers(3, 40), steps=st.lists(st.integers(0, 100), max_size=8))
def test_skipping_lands_where_drawing_lands(block, steps):
    stream = NoiseStream(np.random.default_rng(5), block=block)
    taken = 0
    for i, count in enumerate(steps):
        if i % 2:
            stream.skip3(count)
        else:
            for _ in range(count):
                stream.next3()
        taken += count
    assert stream.next3() == _expected_triples(5, block, taken + 1)[-1]


@pytest.mark.parametrize("block", [0, 2, 3.0, "4096"])
def test_a_block_too_small_for_a_triple_is_refused(block):
    with pytest.raises(ConfigError, match="block"):
        NoiseStream(np.random.default_rng(0), block=block)
