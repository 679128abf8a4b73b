"""The order in which selection methods prefer stars: brightest first, a deeper pool last.

A deeper pool (``--pool-mag``: stars between the limiting magnitude and the
pool's limit, :func:`starsieve.screening.pipeline.screen`) ranks after every
other star, so a method takes one of its stars only where the others leave a
field short.
"""

from __future__ import annotations

import numpy as np

__all__ = ["selection_rank"]


def selection_rank(catalog, pool=None):
    """Rank of each star (0 = first choice): ``pool`` stars (bool mask) last, then by V, ties by position."""
    n = len(catalog)
    pool = np.zeros(n, bool) if pool is None else np.asarray(pool, bool)
    rank = np.empty(n, np.int64)
    rank[np.lexsort((np.arange(n), catalog.vmag, pool))] = np.arange(n)
    return rank
