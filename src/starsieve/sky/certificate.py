"""A certified lower bound on the stars of the true field over every attitude.

Sampled fields only say that the fields tried hold enough stars. The
certificate proves it for every boresight and every roll
(docs/certificate.md):

1. The boresights are cut into RA/Dec cells; every direction of a cell lies
   within ``rho`` of its centre g (along its meridian to the centre's Dec,
   then along that parallel: rho = h_dec / 2 + (dRA / 2) cos(dec_g)).
2. An attitude A with boresight b and the attitude G = A R^T, where R is the
   smallest rotation taking b to g, differ by a rotation of angle
   |b g| <= rho; G looks at g. Every star moves by at most 2 sin(rho / 2) in
   the camera frame between the two.
3. The true field is the intersection of four half-spaces n_i . p <= 0 (its
   four edges' great circles). A star with n_i . p <= -2 sin(rho / 2) for all
   four in G's frame is therefore inside A's field: the field of G shrunk by
   that margin lies inside the field of A.
4. At a fixed boresight g the shrunk field's stars as a function of roll are
   piecewise constant, and each star's set of rolls is one or two intervals
   found in closed form. Their minimum over the roll, taken over open
   intervals (never more than the true count), is exact up to endpoints.

So the smallest of these minima over all cells is a lower bound on the stars
of the true field at every attitude. Cells whose bound falls short are cut in
four (smaller rho, smaller margin, tighter bound) down to a finest size. The attitudes that reach it
are real attitudes whose shrunk field holds that few stars; the true field
there holds at least as many.
"""

from __future__ import annotations

import math

import numpy as np

from .. import _core
from .fields import FieldIndex
from .geometry import in_rectangle, radec_to_unit, sensor_axes

__all__ = ["certificate_grid", "cell_radius_deg", "fewest_over_roll", "certify", "in_shrunk_field", "DEFAULT_CELL_DEG"]

DEFAULT_CELL_DEG = 1.0
_CHUNK = 20_000


def certificate_grid(cell_deg=DEFAULT_CELL_DEG):
    """RA/Dec cells at most ``cell_deg`` across: (ra_lo, ra_hi, dec_lo, dec_hi), each an array in degrees.

    Rows of equal height h <= cell_deg; row j has ceil(360 cos(dec_j) / cell_deg) cells,
    dec_j its centre's Dec.
    """
    n_rows = int(math.ceil(180.0 / cell_deg))
    h = 180.0 / n_rows
    dec_lo = -90.0 + h * np.arange(n_rows)
    cos_rows = np.cos(np.radians(dec_lo + h / 2))
    n_ra = np.maximum(1, np.ceil(360.0 * cos_rows / cell_deg - 1e-9)).astype(np.int64)
    ra_lo = np.concatenate([np.arange(n) * (360.0 / n) for n in n_ra])
    ra_hi = np.concatenate([(np.arange(n) + 1) * (360.0 / n) for n in n_ra])
    dec_lo = np.repeat(dec_lo, n_ra)
    return ra_lo, ra_hi, dec_lo, dec_lo + h


def cell_radius_deg(ra_lo, ra_hi, dec_lo, dec_hi):
    """(centre ra, centre dec, rho): every direction of a cell is within rho of its centre.

    A direction reaches the centre along its meridian to the centre's Dec
    (<= half the cell's height) and then along that parallel (an arc of
    half the cell's width times cos(dec_centre), longer than the great circle).
    """
    ra_c, dec_c = 0.5 * (ra_lo + ra_hi), 0.5 * (dec_lo + dec_hi)
    rho = 0.5 * (dec_hi - dec_lo) + 0.5 * (ra_hi - ra_lo) * np.cos(np.radians(dec_c))
    return ra_c, dec_c, rho


def _split(ra_lo, ra_hi, dec_lo, dec_hi):
    """Each cell cut in four (2 x 2)."""
    ra_m, dec_m = 0.5 * (ra_lo + ra_hi), 0.5 * (dec_lo + dec_hi)
    return (np.concatenate([ra_lo, ra_m, ra_lo, ra_m]), np.concatenate([ra_m, ra_hi, ra_m, ra_hi]),
            np.concatenate([dec_lo, dec_lo, dec_m, dec_m]), np.concatenate([dec_m, dec_m, dec_hi, dec_hi]))


def fewest_over_roll(catalog, sensor, ra_deg, dec_deg, margin_rad=0.0, index=None):
    """(fewest, roll_deg): the fewest stars of the field shrunk by ``margin_rad`` at each boresight over every roll.

    ``margin_rad`` is one number or one per boresight.

    The count is over open roll intervals, so it never exceeds the true count
    at the roll returned. ``margin_rad`` is the chord 2 sin(rho / 2) of step 3
    of the module doc; 0 gives the true field's own minimum over roll.
    """
    ra_deg, dec_deg = np.asarray(ra_deg, float), np.asarray(dec_deg, float)
    margin_rad = np.broadcast_to(np.asarray(margin_rad, float), ra_deg.shape)
    index = index or FieldIndex(catalog.ra_deg, catalog.dec_deg, radius_deg=sensor.circumscribed_radius_deg)
    xyz = catalog.unit_vectors()
    half_x, half_y = math.radians(sensor.fov_x_deg / 2), math.radians(sensor.fov_y_deg / 2)
    fewest = np.empty(ra_deg.size, np.int64)
    roll = np.empty(ra_deg.size)
    g = radec_to_unit(ra_deg, dec_deg)
    for lo in range(0, ra_deg.size, _CHUNK):
        sl = slice(lo, lo + _CHUNK)
        offsets, stars = index.cone_batch(ra_deg[sl], dec_deg[sl], sensor.circumscribed_radius_deg)
        _core.fewest_over_roll(np.ascontiguousarray(g[sl]), np.ascontiguousarray(margin_rad[sl]), offsets, stars, xyz,
                               half_x, half_y, fewest[sl], roll[sl])
    return fewest, np.degrees(roll)


def certify(catalog, sensor, min_stars=None, cell_deg=DEFAULT_CELL_DEG, finest_deg=None, worst=10, progress=None):
    """The certificate as a JSON-ready dict: certified minimum, its cells and margins, and where it falls short.

    Cells of ``cell_deg`` whose bound is below ``min_stars`` (default the
    sensor's) are cut in four, again and again down to ``finest_deg``
    (default ``cell_deg`` / 16): a smaller cell has a smaller margin and a
    tighter bound. ``certified_min`` is the smallest bound over the final
    cells, a lower bound on the stars of the true field at every attitude;
    ``passes`` says whether it reaches ``min_stars``. ``worst`` lists the
    attitudes (cell centre and roll) of the smallest bounds, ``holes`` the
    final cells below ``min_stars`` (centre, roll, bound, rho).
    """
    k = min_stars or sensor.min_stars
    finest = finest_deg or cell_deg / 16.0
    index = FieldIndex(catalog.ra_deg, catalog.dec_deg, radius_deg=sensor.circumscribed_radius_deg)
    cells = certificate_grid(cell_deg)
    levels, leaves = [], []
    size = cell_deg
    while True:
        ra, dec, rho = cell_radius_deg(*cells)
        margin = 2.0 * np.sin(np.radians(rho) / 2.0)
        bound, roll = fewest_over_roll(catalog, sensor, ra, dec, margin, index)
        short = bound < k
        final = ~short if size / 2.0 >= finest else np.ones(ra.size, bool)
        leaves.append((ra[final], dec[final], roll[final], bound[final], rho[final]))
        levels.append({"cell_deg": round(size, 6), "cells": int(ra.size), "rho_max_deg": round(float(rho.max()), 6),
                       "below_min_stars": int(np.count_nonzero(short))})
        if progress is not None:
            progress(1, 1, f"certificate: {ra.size} cells of {size:g} deg")
        if final.all():
            break
        cells = _split(*(c[short] for c in cells))
        size /= 2.0
    ra, dec, roll, bound, rho = (np.concatenate(x) for x in zip(*leaves))
    order = np.lexsort((np.arange(ra.size), bound))
    holes = order[bound[order] < k]
    return {"min_stars": int(k), "cell_deg": float(cell_deg), "finest_deg": float(finest), "levels": levels,
            "cells": int(ra.size), "certified_min": int(bound.min()), "passes": bool(bound.min() >= k),
            "holes": int(holes.size),
            "worst": [{"ra_deg": round(float(ra[i]), 5), "dec_deg": round(float(dec[i]), 5),
                       "roll_deg": round(float(roll[i]), 4), "bound": int(bound[i]), "rho_deg": round(float(rho[i]), 6)}
                      for i in order[:worst]],
            "hole_cells": [[round(float(ra[i]), 5), round(float(dec[i]), 5), round(float(roll[i]), 4), int(bound[i]),
                            round(float(rho[i]), 6)] for i in holes[:5000]]}


def in_shrunk_field(xyz, sensor, ra_deg, dec_deg, roll_deg, rho_deg):
    """Whether each star (n, 3) lies in the field at one attitude shrunk by the margin of ``rho_deg``
    (every edge's half-space n . p <= -2 sin(rho / 2); rho = 0 is the true field)."""
    b, u, v = (a[0] for a in sensor_axes(np.array([ra_deg]), np.array([dec_deg]), np.array([roll_deg])))
    margin = 2.0 * math.sin(math.radians(rho_deg) / 2.0)
    return in_rectangle(xyz, b, u, v, sensor.fov_x_deg / 2, sensor.fov_y_deg / 2, margin)


def shortfall(cert, catalog, sky, sensor, sky_mag_limit):
    """Where a certificate falls short of its ``min_stars``: its worst attitude with the stars the catalog and
    the source ``sky`` (to ``sky_mag_limit``, at the catalog's epoch) hold there, counted in the true field.
    None when it proves ``min_stars``. JSON-ready."""
    if cert["passes"] or not cert["worst"]:
        return None
    w = cert["worst"][0]
    deep = sky.take(np.flatnonzero(np.asarray(sky.vmag) <= sky_mag_limit))

    def count(cat):
        xyz = radec_to_unit(cat.ra_deg, cat.dec_deg)
        return int(np.count_nonzero(in_shrunk_field(xyz, sensor, w["ra_deg"], w["dec_deg"], w["roll_deg"], 0.0)))

    return {"proved": int(cert["certified_min"]), "asked": int(cert["min_stars"]), "ra_deg": w["ra_deg"],
            "dec_deg": w["dec_deg"], "roll_deg": w["roll_deg"], "catalog_stars": count(catalog),
            "sky_stars": count(deep), "sky_mag_limit": float(sky_mag_limit)}

