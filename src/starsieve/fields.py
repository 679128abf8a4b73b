"""Field-of-view queries: every "which stars does this field see" goes through here.

:class:`FieldIndex` answers cone queries over a fixed set of stars, one
boresight or many at once. The screening steps and the statistics use only
this class, so the backend (a k-d tree today) can be swapped for the mesh
index without touching them.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from .geometry import chord_for_angle, radec_to_unit

__all__ = ["FieldIndex"]


class FieldIndex:
    """Cone queries over stars given by RA/Dec (degrees).

    Indices returned refer to the arrays passed in. ``vmag`` orders
    :meth:`brightest_batch`; ties go to the lower input index.
    """

    def __init__(self, ra_deg, dec_deg, vmag=None):
        ra = np.asarray(ra_deg, dtype=np.float64)
        dec = np.asarray(dec_deg, dtype=np.float64)
        self.n = ra.shape[0]
        vmag = np.zeros(self.n) if vmag is None else np.asarray(vmag, dtype=np.float64)
        # Rank stars brightest first; the tree holds them in rank order so that
        # "brightest N in a cone" is "N smallest tree indices in the cone".
        self._order = np.lexsort((np.arange(self.n), vmag))
        self._xyz = radec_to_unit(ra, dec)[self._order]
        self._tree = cKDTree(self._xyz) if self.n else None

    def _ranked_cones(self, ra_deg, dec_deg, radius_deg):
        """(offsets, ranks): for each cone, the ranks of its stars, ascending."""
        centres = radec_to_unit(np.atleast_1d(ra_deg), np.atleast_1d(dec_deg))
        m = centres.shape[0]
        if self.n == 0:
            return np.zeros(m + 1, dtype=np.int64), np.zeros(0, dtype=np.int64)
        # Pad the chord by a hair so a star exactly on the rim counts (<= radius).
        chord = chord_for_angle(radius_deg) * (1.0 + 1e-12)
        lists = self._tree.query_ball_point(centres, chord, return_sorted=True)
        counts = np.fromiter((len(x) for x in lists), dtype=np.int64, count=m)
        offsets = np.zeros(m + 1, dtype=np.int64)
        np.cumsum(counts, out=offsets[1:])
        ranks = np.fromiter((i for x in lists for i in x), dtype=np.int64, count=int(offsets[-1]))
        return offsets, ranks

    def cone_batch(self, ra_deg, dec_deg, radius_deg):
        """Stars within ``radius_deg`` of each centre: (offsets, indices).

        Cone k's stars are ``indices[offsets[k]:offsets[k+1]]``, sorted ascending.
        """
        offsets, ranks = self._ranked_cones(ra_deg, dec_deg, radius_deg)
        idx = self._order[ranks]
        for k in range(offsets.size - 1):
            idx[offsets[k]:offsets[k + 1]].sort()
        return offsets, idx

    def count_batch(self, ra_deg, dec_deg, radius_deg):
        """Number of stars within ``radius_deg`` of each centre (int64 array)."""
        offsets, _ = self._ranked_cones(ra_deg, dec_deg, radius_deg)
        return np.diff(offsets)

    def brightest_batch(self, ra_deg, dec_deg, radius_deg, n):
        """The ``n`` brightest stars of each cone, brightest first: (offsets, indices)."""
        offsets, ranks = self._ranked_cones(ra_deg, dec_deg, radius_deg)
        counts = np.minimum(np.diff(offsets), n)
        take = np.concatenate([np.arange(offsets[k], offsets[k] + counts[k]) for k in range(counts.size)]) \
            if counts.size else np.zeros(0, dtype=np.int64)
        out_off = np.zeros(counts.size + 1, dtype=np.int64)
        np.cumsum(counts, out=out_off[1:])
        return out_off, self._order[ranks[take.astype(np.int64)]]
