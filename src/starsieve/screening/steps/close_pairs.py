"""Step 2: resolve pairs of stars closer than the detector can separate.

Two named policies, which give different counts:

``fainter-of-pair``
    For every pair closer than the threshold, drop the fainter star. A star
    is dropped if any star brighter than it lies within the threshold, even
    one that is itself dropped (so a chain A-B-C keeps only A).
``greedy``
    Brightest first: keep a star unless a star already *kept* lies within
    the threshold (so in a chain A-B-C, with A-C apart, A and C are kept).

"Fainter" is by V, ties broken by id; separations equal to the threshold do
not count as close.
"""

from __future__ import annotations

import numpy as np

from ...errors import ParameterError
from ...sky.mesh import MeshIndex
from .magnitude_limit import magnitude_limit
from .result import StepResult

PAIR_POLICIES = ("fainter-of-pair", "greedy")


def close_pairs_of(catalog, min_sep_deg):
    """(i, j) rows of ``catalog`` with i ranked brighter than j, closer than ``min_sep_deg``."""
    if len(catalog) < 2 or min_sep_deg <= 0.0:
        return np.zeros((0, 2), dtype=np.int64)
    rank = np.empty(len(catalog), dtype=np.int64)
    rank[np.lexsort((catalog.id, catalog.vmag))] = np.arange(len(catalog))
    # strictly closer: shrink the radius by a relative hair below the threshold; each pair once, from
    # its lower row (the cone test is symmetric bit for bit)
    r = min_sep_deg * (1.0 - 1e-12)
    index = MeshIndex(catalog.ra_deg, catalog.dec_deg, radius_deg=r)
    offsets, near = index.cone_batch(catalog.ra_deg, catalog.dec_deg, r)
    owner = np.repeat(np.arange(len(catalog), dtype=np.int64), np.diff(offsets))
    keep = near > owner
    pairs = np.stack([owner[keep], near[keep]], axis=1)
    swap = rank[pairs[:, 0]] > rank[pairs[:, 1]]
    pairs[swap] = pairs[swap][:, ::-1]
    return pairs


def close_pairs(catalog, min_sep_deg, policy="fainter-of-pair"):
    """Drop one star of each close pair according to ``policy`` (see module doc)."""
    pairs = close_pairs_of(catalog, min_sep_deg)
    return _kept(catalog, pairs, _dropped(catalog, pairs, policy), min_sep_deg, policy)


def _kept(catalog, pairs, drop, min_sep_deg, policy):
    kept = catalog.take(np.flatnonzero(~drop))
    return StepResult("close_pairs", kept, {"min_sep_deg": float(min_sep_deg), "policy": policy,
                                            "pairs_closer": int(pairs.shape[0]), "input": len(catalog),
                                            "dropped": int(drop.sum()), "kept": len(kept)})


class DepthSteps:
    """Steps 1 and 2 at every depth to ``depth`` from one run at ``depth``.

    Whether a star is dropped depends only on the stars brighter than it (both policies), and every one of
    them is in any magnitude-limited catalog that holds it: so steps 1 and 2 at a shallower limit are
    this run's stars to that limit, each record as its own run would write it (what ``--pool-mag auto``
    tries at each depth without finding the close pairs again).
    """

    def __init__(self, catalog, depth, min_sep_deg, policy="fainter-of-pair"):
        self.source_stars, self.depth, self.min_sep_deg, self.policy = len(catalog), float(depth), min_sep_deg, policy
        self.base = magnitude_limit(catalog, depth).catalog  # brightest first: a shallower limit is a prefix
        self.pairs = close_pairs_of(self.base, min_sep_deg)  # (brighter, fainter) rows: i < j
        self.drop = _dropped(self.base, self.pairs, policy)

    def steps(self, mag_limit):
        """[magnitude_limit, close_pairs] at ``mag_limit`` (at most ``depth``), as :func:`magnitude_limit` and
        :func:`close_pairs` give them."""
        if mag_limit > self.depth:
            raise ParameterError(f"mag_limit = {mag_limit} is deeper than the steps' {self.depth}")
        n = int(np.count_nonzero(np.asarray(self.base.vmag) <= mag_limit))
        cat = self.base.take(np.arange(n))
        step1 = StepResult("magnitude_limit", cat, {"mag_limit": float(mag_limit), "input": self.source_stars,
                                                    "kept": n})
        return [step1, _kept(cat, self.pairs[self.pairs[:, 1] < n], self.drop[:n], self.min_sep_deg, self.policy)]


def _dropped(catalog, pairs, policy):
    """Mask of the stars ``policy`` drops for ``pairs`` (see module doc)."""
    if policy not in PAIR_POLICIES:
        raise ParameterError(f"pair_policy = {policy!r} is not one of {', '.join(PAIR_POLICIES)}")
    drop = np.zeros(len(catalog), dtype=bool)
    if policy == "fainter-of-pair":
        drop[pairs[:, 1]] = True
    else:
        rank = np.empty(len(catalog), dtype=np.int64)
        order = np.lexsort((catalog.id, catalog.vmag))
        rank[order] = np.arange(len(catalog))
        # brighter neighbours of each star, then one pass brightest first
        by_faint = pairs[np.argsort(rank[pairs[:, 1]], kind="stable")]
        starts = np.searchsorted(rank[by_faint[:, 1]], np.arange(len(catalog)), side="left")
        ends = np.searchsorted(rank[by_faint[:, 1]], np.arange(len(catalog)), side="right")
        for r, star in enumerate(order):
            if starts[r] != ends[r] and not drop[by_faint[starts[r]:ends[r], 0]].all():
                drop[star] = True
    return drop
