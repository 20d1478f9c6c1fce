"""One seed per rig, split by component name.

Each component's generator comes from ``SeedSequence(seed, spawn_key=(crc32(name),))``, so a
component's random stream depends only on the rig seed and its own name: adding a component
does not change another's noise.
"""

from __future__ import annotations

import zlib

import numpy as np

from .errors import ConfigError


def check_seed(seed: int) -> int:
    if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
        raise ConfigError("seed", seed, "an integer >= 0")
    return seed


def component_seed(seed: int, name: str) -> np.random.SeedSequence:
    """The seed sequence of component ``name`` in a rig seeded with ``seed``."""
    check_seed(seed)
    return np.random.SeedSequence(seed, spawn_key=(zlib.crc32(name.encode()),))


def component_rng(seed: int, name: str) -> np.random.Generator:
    """The random generator of component ``name`` in a rig seeded with ``seed``."""
    return np.random.default_rng(component_seed(seed, name))
