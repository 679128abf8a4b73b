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

from .fields import FieldIndex
from .geometry import radec_to_unit, sensor_axes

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


def _local(xyz, g):
    """Stars (k, 3) paired with centres (k, 3): (w, radial distance, position angle) in the tangent frame of g."""
    z = np.array([0.0, 0.0, 1.0])
    east = np.cross(z, g)
    norm = np.linalg.norm(east, axis=1)
    pole = norm < 1e-12
    east[pole] = [0.0, 1.0, 0.0]
    east /= np.where(pole, 1.0, norm)[:, None]
    north = np.cross(g, east)
    w = np.einsum("ij,ij->i", xyz, g)
    x = np.einsum("ij,ij->i", xyz, east)
    y = np.einsum("ij,ij->i", xyz, north)
    return w, np.hypot(x, y), np.arctan2(y, x)


def _roll_intervals(w, radial, phi, half_x, half_y, margin, square):
    """Each star's rolls inside the shrunk field as (owner-aligned) intervals.

    Returns (always, start, length, which): ``always`` marks stars inside at
    every roll; the others give intervals [start, start + length) of roll
    (mod pi, or mod pi / 2 for a ``square`` field) and ``which`` their index into the inputs.
    """
    sa, ca, sb, cb = math.sin(half_x), math.cos(half_x), math.sin(half_y), math.cos(half_y)
    with np.errstate(divide="ignore", invalid="ignore"):
        c_a = np.where(radial > 0, (w * sa - margin) / (radial * ca), np.inf)
        c_b = np.where(radial > 0, (w * sb - margin) / (radial * cb), np.inf)
    # the star is inside at roll psi iff theta = phi - psi has |cos theta| <= c_a and |sin theta| <= c_b
    inside_any = (w * sa > margin) & (w * sb > margin)
    ok_a, ok_b = c_a >= 1.0, c_b >= 1.0
    always = inside_any & ok_a & ok_b
    t1 = np.where(ok_a, 0.0, np.arccos(np.clip(c_a, -1.0, 1.0)))
    t2 = np.where(ok_b, np.pi / 2, np.arcsin(np.clip(c_b, -1.0, 1.0)))
    some = inside_any & ~always & (c_a >= 0.0) & (c_b >= 0.0) & (t1 < t2)
    starts, lengths, which = [], [], []
    idx = np.flatnonzero(some)
    a_full, b_full = ok_a[idx], ok_b[idx]
    lo, hi, ph = t1[idx], t2[idx], phi[idx]
    # theta in [lo, hi] and [pi - hi, pi - lo] (mod pi); the two touch when one bound is whole
    one_b = b_full & ~a_full  # |sin| always fine: theta in [lo, pi - lo]
    one_a = a_full & ~b_full  # |cos| always fine: theta in [pi - hi, pi + hi]
    two = ~(one_a | one_b)
    pieces = [(one_b, lo, np.pi - lo), (one_a, np.pi - hi, np.pi + hi), (two, lo, hi)]
    if not square:  # a square's second piece is its first turned by 90 deg, the same mod its period
        pieces.append((two, np.pi - hi, np.pi - lo))
    for mask, th_lo, th_hi in pieces:
        k = np.flatnonzero(mask)
        # psi = phi - theta: theta in [th_lo, th_hi] is psi in [phi - th_hi, phi - th_lo]
        starts.append(ph[k] - th_hi[k])
        lengths.append(th_hi[k] - th_lo[k])
        which.append(idx[k])
    period = np.pi / 2 if square else np.pi
    start = np.mod(np.concatenate(starts), period)
    return always, start, np.minimum(np.concatenate(lengths), period), np.concatenate(which)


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
    square = sensor.fov_x_deg == sensor.fov_y_deg
    period = np.pi / 2 if square else np.pi
    half_x, half_y = math.radians(sensor.fov_x_deg / 2), math.radians(sensor.fov_y_deg / 2)
    fewest = np.empty(ra_deg.size, np.int64)
    worst_roll = np.empty(ra_deg.size)
    for lo in range(0, ra_deg.size, _CHUNK):
        sl = slice(lo, lo + _CHUNK)
        n = ra_deg[sl].size
        offsets, stars = index.cone_batch(ra_deg[sl], dec_deg[sl], sensor.circumscribed_radius_deg)
        owner = np.repeat(np.arange(n), np.diff(offsets))
        g = radec_to_unit(ra_deg[sl], dec_deg[sl])
        w, radial, phi = _local(xyz[stars], g[owner])
        always, start, length, which = _roll_intervals(w, radial, phi, half_x, half_y, margin_rad[sl][owner], square)
        base = np.bincount(owner[always], minlength=n)
        grp = owner[which]
        end = start + length
        wrap = end > period
        # events: +1 at a start, -1 at an end. An interval past the period is also entered
        # turned back by one period, so each roll in [0, period) is covered once; the
        # pieces overhang both ends, so the cut makes no false dip
        ws, we, wg = start[wrap] - period, end[wrap] - period, grp[wrap]
        pos = np.concatenate([start, ws, end, we, np.zeros(n)])
        m = grp.size + wg.size
        delta = np.concatenate([np.ones(m, np.int64), -np.ones(m, np.int64), np.zeros(n, np.int64)])
        kind = np.concatenate([np.ones(m), np.zeros(m), np.zeros(n)])  # ends (and the probe at 0) first
        own = np.concatenate([grp, wg, grp, wg, np.arange(n)])
        order = np.lexsort((kind, pos, own))
        run = np.cumsum(delta[order])
        eligible = (kind[order] == 0) & (pos[order] >= 0.0) & (pos[order] < period)
        val = np.where(eligible, run, np.iinfo(np.int64).max)
        firsts = np.searchsorted(own[order], np.arange(n))
        mins = np.minimum.reduceat(val, firsts)
        # the roll where each minimum is reached: midway from the first event holding it to the next
        so, sp = own[order], pos[order]
        nxt = np.append(sp[1:], period)
        nxt = np.where(np.append(so[1:], -1) == so, np.minimum(nxt, period), period)
        hit = np.flatnonzero(eligible & (val == mins[so]))[::-1]
        at = np.zeros(n)
        at[so[hit]] = 0.5 * (sp[hit] + nxt[hit])
        fewest[sl] = base + mins
        worst_roll[sl] = np.degrees(at)
    return fewest, worst_roll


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
    w, x, y = xyz @ b, xyz @ u, xyz @ v
    hx, hy = math.radians(sensor.fov_x_deg / 2), math.radians(sensor.fov_y_deg / 2)
    return (np.abs(x) * math.cos(hx) - w * math.sin(hx) <= -margin) & \
        (np.abs(y) * math.cos(hy) - w * math.sin(hy) <= -margin)
