"""Field-of-view queries: every "which stars does this field see" goes through here.

:func:`field_members` is the one implementation of a field's stars for a
sensor: its circumscribed circle, inscribed circle or true Fx x Fy rectangle
at a roll. Counts, coverage maps, searches and covers are all built on it.

:class:`FieldIndex` answers cone queries over a fixed set of stars, one
boresight or many at once, on the seed-001 mesh index of the C core
(:class:`starsieve.sky.mesh.MeshIndex`). The screening steps and the
evaluation use only this module.
"""

from __future__ import annotations

import math

import numpy as np

from .geometry import in_rectangle, sensor_axes
from .mesh import MeshIndex

__all__ = ["FieldIndex", "field_members", "field_counts", "roll_span", "SHAPES"]

SHAPES = ("circumscribed", "inscribed", "rectangle")
# Counting many fields through a cell-cap table (its build included) repays the table from a batch of
# about this many fields, on catalogs up to about this many stars; past them the mesh index at its
# automatic level counts faster (benchmarks/bench_cone.py and bench_waits.py measure both sides).
COUNT_CAPS_FROM = 20_000  # fields per batch from which counting repays the table
COUNT_CAPS_STARS = 15_000  # stars up to which it does


class FieldIndex:
    """Cone queries over stars given by RA/Dec (degrees).

    Indices returned refer to the arrays passed in. ``vmag`` orders
    :meth:`brightest_batch`; ties go to the lower input index.
    ``radius_deg`` is the radius most queries will use (checked; the mesh level follows the number of stars).
    """

    def __init__(self, ra_deg, dec_deg, vmag=None, radius_deg=10.5468):
        self.n = len(ra_deg)
        self._index = MeshIndex(ra_deg, dec_deg, vmag, level="auto", radius_deg=radius_deg)

    def prepare_brightest(self, radius_deg):
        """Keep, per mesh cell, the stars of the cap around it brightest first, so that
        :meth:`brightest_union` at radii up to ``radius_deg`` scans one list per centre
        (:meth:`starsieve.sky.mesh.MeshIndex.prepare_caps`); False if it would not fit."""
        return self._index.prepare_caps(radius_deg, by="brightness") is not None

    def prepare_counts(self, radius_deg):
        """Keep, per mesh cell, the stars of the cap around it, so that counts in circles and true fields
        up to ``radius_deg`` scan one list per field (the same counts; False if it would not fit).
        A table already there that reaches ``radius_deg`` is kept."""
        caps = self._index.caps
        if caps is not None and caps.radius_deg >= radius_deg:
            return True
        return self._index.prepare_caps(radius_deg, level="coarse") is not None

    def cone_batch(self, ra_deg, dec_deg, radius_deg):
        """Stars within ``radius_deg`` of each centre: (offsets, indices).

        Cone k's stars are ``indices[offsets[k]:offsets[k+1]]``, sorted ascending.
        """
        return self._index.cone_batch(ra_deg, dec_deg, radius_deg)

    def pair_count(self, radius_deg):
        """Pairs of stars at most ``radius_deg`` apart, each pair once."""
        return self._index.pair_count(radius_deg)

    def rect_count_batch(self, ra_deg, dec_deg, roll_deg, half_x_deg, half_y_deg):
        """Stars in the true rectangle of each attitude (int64 array)."""
        return self._index.rect_count_batch(ra_deg, dec_deg, roll_deg, half_x_deg, half_y_deg)

    def count_batch(self, ra_deg, dec_deg, radius_deg):
        """Number of stars within ``radius_deg`` of each centre (int64 array)."""
        return self._index.count_batch(ra_deg, dec_deg, radius_deg)

    def brightest_batch(self, ra_deg, dec_deg, radius_deg, n):
        """The ``n`` brightest stars of each cone, brightest first: (offsets, indices)."""
        return self._index.brightest_batch(ra_deg, dec_deg, radius_deg, n)

    def brightest_union(self, ra_deg, dec_deg, radius_deg, n, chosen=None):
        """Mark the ``n`` brightest stars of every cone: (chosen bool array, min(n, stars in cone))."""
        return self._index.brightest_union(ra_deg, dec_deg, radius_deg, n, chosen)


def roll_span(sensor):
    """Roll range that covers every attitude of the field: 90 deg for a square, else 180."""
    return 90.0 if sensor.fov_x_deg == sensor.fov_y_deg else 180.0


MEMBER_ENTRIES = 250_000  # the cone stars one chunk of field_members holds (each ~130 bytes while tested)


def field_members(catalog, sensor, ra_deg, dec_deg, roll_deg=None, shape="rectangle", index=None, chunk=None):
    """(attitude, star) index pairs of the stars inside each field, grouped by attitude.

    ``shape`` is 'circumscribed', 'inscribed' or 'rectangle' (the true field
    at ``roll_deg``; for a circular sensor, its circle). ``index`` may be a
    :class:`FieldIndex` over ``catalog`` built for the circumscribed radius.
    Star indices ascend within an attitude. ``chunk``: the attitudes taken at once (default: as many as hold
    about MEMBER_ENTRIES cone stars, what bounds its memory whatever the field and catalog).
    """
    if shape not in SHAPES:
        raise ValueError(f"shape = {shape!r} is not one of {', '.join(SHAPES)}")
    ra_deg = np.asarray(ra_deg, dtype=np.float64)
    dec_deg = np.asarray(dec_deg, dtype=np.float64)
    r = sensor.inscribed_radius_deg if shape == "inscribed" else sensor.circumscribed_radius_deg
    index = index or FieldIndex(catalog.ra_deg, catalog.dec_deg, radius_deg=sensor.circumscribed_radius_deg)
    rect = shape == "rectangle" and sensor.shape != "circle"
    if rect:
        roll_deg = np.broadcast_to(np.asarray(roll_deg, dtype=np.float64), ra_deg.shape)
        xyz = catalog.unit_vectors()
    if chunk is None:
        per_cone = max(1.0, len(catalog) * (1.0 - math.cos(math.radians(r))) / 2.0)
        chunk = int(min(50_000, max(16, MEMBER_ENTRIES // per_cone)))
    owners, stars = [], []
    for lo in range(0, len(ra_deg), chunk):
        sl = slice(lo, lo + chunk)
        offsets, idx = index.cone_batch(ra_deg[sl], dec_deg[sl], r)
        owner = np.repeat(np.arange(offsets.size - 1), np.diff(offsets))
        if rect:
            b, u, v = sensor_axes(ra_deg[sl], dec_deg[sl], roll_deg[sl])
            keep = in_rectangle(xyz[idx], b[owner], u[owner], v[owner], sensor.fov_x_deg / 2, sensor.fov_y_deg / 2)
            owner, idx = owner[keep], idx[keep]
        owners.append(owner + lo)
        stars.append(idx)
    if not owners:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    return np.concatenate(owners), np.concatenate(stars)


def field_counts(catalog, sensor, ra_deg, dec_deg, roll_deg=None, shape="rectangle", index=None):
    """Stars in each field (int64), as ``len`` of :func:`field_members` per attitude, counted in the core
    without listing them (the same test; tests compare the two)."""
    if shape not in SHAPES:
        raise ValueError(f"shape = {shape!r} is not one of {', '.join(SHAPES)}")
    ra_deg = np.asarray(ra_deg, dtype=np.float64)
    dec_deg = np.asarray(dec_deg, dtype=np.float64)
    index = index or FieldIndex(catalog.ra_deg, catalog.dec_deg, radius_deg=sensor.circumscribed_radius_deg)
    if ra_deg.size >= COUNT_CAPS_FROM and index.n <= COUNT_CAPS_STARS:
        index.prepare_counts(sensor.circumscribed_radius_deg)
    if shape != "rectangle" or sensor.shape == "circle":
        r = sensor.inscribed_radius_deg if shape == "inscribed" else sensor.circumscribed_radius_deg
        return index.count_batch(ra_deg, dec_deg, r).astype(np.int64)
    return index.rect_count_batch(ra_deg, dec_deg, roll_deg, sensor.fov_x_deg / 2, sensor.fov_y_deg / 2)
