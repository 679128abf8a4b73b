"""Exact selection: the limit of seed 000's Monte Carlo union, without sampling.

A star s belongs to the union of "the N brightest of the circumscribed field"
over all boresights iff some boresight p within r of s has fewer than N
brighter stars within r (docs/exact_selection.md). The count of brighter
stars is constant on each face of the arrangement of the radius-r circles
around s and its brighter neighbours (all closer than 2r to s), so it is
enough to evaluate one point in every face: points nudged off each vertex
of the arrangement into its four quadrants, points nudged off each circle
(faces bounded by whole circles) and s itself.
"""

from __future__ import annotations

import math

import numpy as np

from ...sky.geometry import chord_for_angle, unit_to_radec
from ...sky.mesh import MeshIndex
from ..ranking import selection_rank
from ..steps.result import StepResult

__all__ = ["exact_union", "exact_selection", "NUDGE_RAD"]

NUDGE_RAD = 1e-7  # 0.02 arcsec off a vertex or an arc: inside the face, far above rounding


def _unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _test_points(centres, cos_r):
    """One point in every face of the arrangement of equal circles (radius r) around ``centres`` (k, 3)."""
    k = len(centres)
    i, j = np.triu_indices(k, 1)
    a, b = centres[i], centres[j]
    c = np.einsum("ij,ij->i", a, b)
    ok = c > math.cos(2.0 * math.acos(cos_r)) - 1e-15  # the circles meet
    a, b, c, i, j = a[ok], b[ok], c[ok], i[ok], j[ok]
    # p . a = p . b = cos r, |p| = 1: p = alpha (a + b) +- beta (a x b)
    alpha = cos_r / (1.0 + c)
    cross = np.cross(a, b)
    beta = np.sqrt(np.clip(1.0 - 2.0 * alpha * alpha * (1.0 + c), 0.0, None) / np.clip(1.0 - c * c, 1e-300, None))
    pts = []
    for sign in (1.0, -1.0):
        p = alpha[:, None] * (a + b) + sign * beta[:, None] * cross
        # outward normals of both circles at p, in the tangent plane
        ta = _unit(p * np.einsum("ij,ij->i", p, a)[:, None] - a)
        tb = _unit(p * np.einsum("ij,ij->i", p, b)[:, None] - b)
        for sa in (1.0, -1.0):
            for sb in (1.0, -1.0):
                pts.append(_unit(p + NUDGE_RAD * (sa * ta + sb * tb)))
    # faces bounded by whole circles: just inside and outside each circle
    ref = np.array([0.0, 0.0, 1.0]) if abs(centres[0, 2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    u = _unit(np.cross(centres, ref))
    for step in (-NUDGE_RAD, NUDGE_RAD):
        ang = math.acos(cos_r) + step
        pts.append(math.cos(ang) * centres + math.sin(ang) * u)
    pts.append(centres[:1])
    return np.concatenate(pts)


def exact_union(xyz, rank, radius_deg, n_best, progress=None, only=None, engine="c"):
    """Mask of stars among the ``n_best`` brightest within ``radius_deg`` of some direction.

    ``xyz`` (n, 3) unit vectors; ``rank`` gives the brightness order (0 the
    brightest; ties already broken). Same closed test as the cone queries:
    a star at exactly r is inside. ``only`` (bool mask) limits the stars
    decided; the others stay False. ``engine='c'`` runs the C core's
    ``ss_exact_union`` (the same points in the same arithmetic) slice by
    slice; ``'python'`` is the numpy reference it is tested against.
    """
    if engine == "c" and len(xyz):
        return _exact_union_c(np.asarray(xyz, np.float64), np.asarray(rank, np.int64), radius_deg, n_best, progress,
                              only)
    n = len(xyz)
    cos_r = math.cos(math.radians(radius_deg))
    from scipy.spatial import cKDTree  # the reference only

    tree = cKDTree(xyz)
    near = tree.query_ball_point(xyz, chord_for_angle(min(2.0 * radius_deg, 180.0)) * (1 + 1e-12))
    chosen = np.zeros(n, dtype=bool)
    for s in range(n):
        if only is not None and not only[s]:
            continue
        nb = np.asarray(near[s], dtype=np.int64)
        brighter = nb[rank[nb] < rank[s]]
        if brighter.size < n_best:
            chosen[s] = True
        else:
            d = xyz[brighter] @ xyz[s]
            if np.count_nonzero(d >= cos_r) < n_best:  # the boresight on s itself will do
                chosen[s] = True
            else:
                centres = np.concatenate([xyz[s:s + 1], xyz[brighter]])
                pts = _test_points(centres, cos_r)
                pts = pts[pts @ xyz[s] >= cos_r]  # s inside the field
                for lo in range(0, len(pts), 4096):
                    counts = np.count_nonzero(pts[lo:lo + 4096] @ xyz[brighter].T >= cos_r, axis=1)
                    if counts.size and counts.min() < n_best:
                        chosen[s] = True
                        break
        if progress is not None and (s % 256 == 255 or s == n - 1):
            progress(s % 256 + 1, n, "exact selection: stars")
    return chosen


def _exact_union_c(xyz, rank, radius_deg, n_best, progress, only, slice_size=64):
    ra, dec = unit_to_radec(xyz)
    index = MeshIndex(ra, dec, radius_deg=min(2.0 * radius_deg, 90.0))
    chosen = np.zeros(len(xyz), dtype=bool)
    work = np.empty(3 * len(xyz), np.int64)
    only = None if only is None else np.ascontiguousarray(only, bool)
    for lo in range(0, len(xyz), slice_size):
        count = min(slice_size, len(xyz) - lo)
        index.exact_union_part(xyz, rank, radius_deg, n_best, lo, count, chosen, only, work)
        if progress is not None:
            progress(count, len(xyz), "exact selection: stars")
    return chosen


def exact_selection(catalog, sensor, progress=None, pool=None):
    """Step 3 without sampling: the stars of every possible field's N brightest.

    Stars of the ``pool`` (bool per star, optional) are left out of that, then
    join where some boresight's inscribed circle holds fewer than
    ``min_stars`` of the chosen stars and brighter pool stars: the limit of
    ``mc``'s pool rule (:func:`~starsieve.screening.steps.brightest_per_fov.pool_fill`).
    """
    pool = np.zeros(len(catalog), bool) if pool is None else np.asarray(pool, bool)
    main = np.flatnonzero(~pool)
    sub = catalog.take(main)
    rank = selection_rank(sub)  # ties by index, as step 3
    chosen = np.zeros(len(catalog), bool)
    chosen[main[exact_union(sub.unit_vectors(), rank, sensor.circumscribed_radius_deg, sensor.stars_per_fov,
                            progress)]] = True
    record = {"stars_per_fov": sensor.stars_per_fov, "radius_deg": sensor.circumscribed_radius_deg,
              "nudge_rad": NUDGE_RAD}
    if pool.any():
        cand = np.flatnonzero(chosen | pool)
        both = catalog.take(cand)
        fill = exact_union(both.unit_vectors(), selection_rank(both, pool[cand]), sensor.inscribed_radius_deg,
                           min(sensor.min_stars, sensor.stars_per_fov), only=pool[cand])
        chosen[cand[fill]] = True
        record.update(pool_radius_deg=sensor.inscribed_radius_deg, pool_stars=int(np.count_nonzero(chosen & pool)))
    kept = catalog.take(np.flatnonzero(chosen))
    return StepResult("exact", kept, {**record, "input": len(catalog), "kept": len(kept)})
