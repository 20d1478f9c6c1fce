"""UniformDraws: an open draw is 1 - the uniform draw it takes, from the same place in the stream,
across block refills."""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from emulator.radio.draws import UniformDraws


@given(st.lists(st.booleans(), max_size=40), st.sampled_from([1, 3, 256]))
def test_open_draws_are_one_minus_the_same_uniform_draws(opens, block):
    mixed = UniformDraws(np.random.SeedSequence(11), block=block)
    plain = UniformDraws(np.random.SeedSequence(11), block=block)
    for is_open in opens:
        got = mixed.open_uniform() if is_open else mixed.uniform()
        u = plain.uniform()
        assert got == (1.0 - u if is_open else u)
        assert (0.0 < got <= 1.0) if is_open else (0.0 <= got < 1.0)
