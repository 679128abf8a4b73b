"""The one seeding scheme of every random step: a seed spawns independent streams.

``generators(seed, n)`` gives n generators (PCG64) from ``SeedSequence(seed).spawn(n)``: the same seed
gives the same streams on every machine, and each stream is independent of the others, so adding a
random step of its own never moves the draws of another.
"""

from __future__ import annotations

import numpy as np

__all__ = ["generators", "rngs_for"]


def generators(seed, n):
    """``n`` independent generators from ``seed``."""
    return [np.random.Generator(np.random.PCG64(s)) for s in np.random.SeedSequence(seed).spawn(n)]


def rngs_for(seed):
    """The screening's three streams: (build samples, statistics, rolls)."""
    return generators(seed, 3)
