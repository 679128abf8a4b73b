"""Field-of-view queries: every "which stars does this field see" goes through here.

:class:`FieldIndex` answers cone queries over a fixed set of stars, one
boresight or many at once, on the seed-001 mesh index of the C core
(:class:`starsieve.sky.mesh.MeshIndex`). The screening steps and the statistics
use only this class.
"""

from __future__ import annotations

from ..sky.mesh import MeshIndex

__all__ = ["FieldIndex"]


class FieldIndex:
    """Cone queries over stars given by RA/Dec (degrees).

    Indices returned refer to the arrays passed in. ``vmag`` orders
    :meth:`brightest_batch`; ties go to the lower input index.
    ``radius_deg`` is the radius most queries will use (it picks the mesh level).
    """

    def __init__(self, ra_deg, dec_deg, vmag=None, radius_deg=10.5468):
        self.n = len(ra_deg)
        self._index = MeshIndex(ra_deg, dec_deg, vmag, level="auto", radius_deg=radius_deg)

    def cone_batch(self, ra_deg, dec_deg, radius_deg):
        """Stars within ``radius_deg`` of each centre: (offsets, indices).

        Cone k's stars are ``indices[offsets[k]:offsets[k+1]]``, sorted ascending.
        """
        return self._index.cone_batch(ra_deg, dec_deg, radius_deg)

    def count_batch(self, ra_deg, dec_deg, radius_deg):
        """Number of stars within ``radius_deg`` of each centre (int64 array)."""
        return self._index.count_batch(ra_deg, dec_deg, radius_deg)

    def brightest_batch(self, ra_deg, dec_deg, radius_deg, n):
        """The ``n`` brightest stars of each cone, brightest first: (offsets, indices)."""
        return self._index.brightest_batch(ra_deg, dec_deg, radius_deg, n)

    def brightest_union(self, ra_deg, dec_deg, radius_deg, n, chosen=None):
        """Mark the ``n`` brightest stars of every cone: (chosen bool array, min(n, stars in cone))."""
        return self._index.brightest_union(ra_deg, dec_deg, radius_deg, n, chosen)
