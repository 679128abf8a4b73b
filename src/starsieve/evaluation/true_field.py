"""The fewest stars the real Fx x Fy field holds over all boresights and rolls.

Seed 000 checks coverage on the circumscribed circle; the sensor sees a
rectangle at any roll. :func:`worst_true_field` searches deterministically:
a Fibonacci lattice of boresights (spacing ``grid_deg``) times a roll grid
(``roll_step_deg`` over the field's symmetry), then a local refinement of the
worst attitudes on ever finer grids. The result is an upper bound on the true
minimum that the refinement drives down; the attitudes that reach it are listed.
"""

from __future__ import annotations

import math

import numpy as np

from .fields import FieldIndex
from ..sky.geometry import in_rectangle, sensor_axes

__all__ = ["fibonacci_lattice", "lattice_for_spacing", "rectangle_members", "rectangle_counts", "fewest_over_rolls",
           "roll_span", "worst_true_field", "true_field_probabilities"]


def fibonacci_lattice(n):
    """n nearly uniform directions: (ra_deg, dec_deg)."""
    k = np.arange(n) + 0.5
    dec = np.degrees(np.arcsin(1.0 - 2.0 * k / n))
    ra = (k * 180.0 * (3.0 - math.sqrt(5.0))) % 360.0
    return ra, dec


def lattice_for_spacing(spacing_deg):
    """A Fibonacci lattice whose points are about ``spacing_deg`` apart."""
    return fibonacci_lattice(max(1, int(round(41252.96 / spacing_deg ** 2))))


def rectangle_members(catalog, sensor, ra_deg, dec_deg, roll_deg, index=None, shape="rectangle", chunk=50_000):
    """(attitude, star) index pairs of the stars inside each field (``shape`` rectangle or inscribed)."""
    r = sensor.circumscribed_radius_deg if shape == "rectangle" else sensor.inscribed_radius_deg
    index = index or FieldIndex(catalog.ra_deg, catalog.dec_deg, radius_deg=r)
    xyz = catalog.unit_vectors()
    owners, stars = [], []
    for lo in range(0, len(ra_deg), chunk):
        sl = slice(lo, lo + chunk)
        offsets, idx = index.cone_batch(ra_deg[sl], dec_deg[sl], r)
        owner = np.repeat(np.arange(offsets.size - 1), np.diff(offsets))
        if shape == "rectangle" and sensor.shape != "circle":
            b, u, v = sensor_axes(ra_deg[sl], dec_deg[sl], roll_deg[sl])
            keep = in_rectangle(xyz[idx], b[owner], u[owner], v[owner], sensor.fov_x_deg / 2, sensor.fov_y_deg / 2)
            owner, idx = owner[keep], idx[keep]
        owners.append(owner + lo)
        stars.append(idx)
    cat = (lambda parts: np.concatenate(parts) if parts else np.zeros(0, np.int64))
    return cat(owners), cat(stars)


def rectangle_counts(catalog, sensor, ra_deg, dec_deg, roll_deg, index=None):
    """Stars of ``catalog`` inside the true field at each attitude (arrays of equal length)."""
    owner, _ = rectangle_members(catalog, sensor, ra_deg, dec_deg, roll_deg, index)
    return np.bincount(owner, minlength=len(ra_deg))


def fewest_over_rolls(catalog, sensor, ra_deg, dec_deg, rolls=12):
    """Fewest stars the true field holds at each boresight over ``rolls`` rolls spread over its symmetry."""
    ra, dec = np.asarray(ra_deg, float), np.asarray(dec_deg, float)
    roll = np.arange(rolls) * roll_span(sensor) / rolls
    counts = rectangle_counts(catalog, sensor, np.repeat(ra, rolls), np.repeat(dec, rolls), np.tile(roll, ra.size))
    return counts.reshape(ra.size, rolls).min(axis=1)


def roll_span(sensor):
    """Roll range that covers every attitude of the field: 90 deg for a square, else 180."""
    return 90.0 if sensor.fov_x_deg == sensor.fov_y_deg else 180.0


def _offsets(ra, dec, step_deg, n=2):
    """Boresights around (ra, dec) on a (2n+1)^2 tangent-plane grid of ``step_deg``."""
    d = np.arange(-n, n + 1) * step_deg
    dx, dy = np.meshgrid(d, d)
    dra = dx.ravel() / max(math.cos(math.radians(dec)), 1e-6)
    return (ra + dra) % 360.0, np.clip(dec + dy.ravel(), -90.0, 90.0)


def worst_true_field(catalog, sensor, grid_deg=1.0, roll_step_deg=7.5, keep=30, rounds=4):
    """(fewest, worst attitudes) of the true field over the sphere and all rolls.

    ``worst`` lists up to ``keep`` attitudes as dicts (ra_deg, dec_deg,
    roll_deg, stars), fewest first.
    """
    index = FieldIndex(catalog.ra_deg, catalog.dec_deg, radius_deg=sensor.circumscribed_radius_deg)
    ra, dec = lattice_for_spacing(grid_deg)
    span = roll_span(sensor)
    rolls = np.arange(0.0, span, roll_step_deg)
    A_ra, A_dec, A_roll = np.repeat(ra, rolls.size), np.repeat(dec, rolls.size), np.tile(rolls, ra.size)
    counts = rectangle_counts(catalog, sensor, A_ra, A_dec, A_roll, index)
    order = np.argsort(counts, kind="stable")[:keep]
    best = [(int(counts[i]), float(A_ra[i]), float(A_dec[i]), float(A_roll[i])) for i in order]
    step, rstep = grid_deg / 2.0, roll_step_deg / 2.0
    for _ in range(rounds):  # refine around each of the worst, on finer and finer grids
        cand = []
        for c, a, d, rl in best:
            pra, pdec = _offsets(a, d, step)
            for dr in (-rstep, 0.0, rstep):
                cand.append((pra, pdec, np.full(pra.size, (rl + dr) % span)))
        cra = np.concatenate([c[0] for c in cand])
        cdec = np.concatenate([c[1] for c in cand])
        croll = np.concatenate([c[2] for c in cand])
        cc = rectangle_counts(catalog, sensor, cra, cdec, croll, index)
        pool = best + [(int(cc[i]), float(cra[i]), float(cdec[i]), float(croll[i])) for i in range(cc.size)]
        pool.sort(key=lambda t: (t[0], round(t[1], 6), round(t[2], 6), round(t[3], 6)))
        best, seen = [], set()
        for t in pool:  # distinct attitudes only
            key = (round(t[1], 4), round(t[2], 4), round(t[3], 3))
            if key not in seen:
                seen.add(key)
                best.append(t)
            if len(best) == keep:
                break
        step, rstep = step / 2.0, rstep / 2.0
    # list distinct places: boresights at least a grid step apart
    worst, places = [], []
    for c, a, d, rl in best:
        v = np.array([math.cos(math.radians(d)) * math.cos(math.radians(a)),
                      math.cos(math.radians(d)) * math.sin(math.radians(a)), math.sin(math.radians(d))])
        if all(v @ w < math.cos(math.radians(grid_deg)) for w in places):
            places.append(v)
            worst.append({"ra_deg": round(a, 4), "dec_deg": round(d, 4), "roll_deg": round(rl, 3), "stars": c})
    return best[0][0], worst


def true_field_probabilities(catalog, sensor, ra_deg, dec_deg, roll_deg, k_max=None):
    """P(count >= k) for k = 1..k_max in the true field at the given random attitudes, and the counts."""
    counts = rectangle_counts(catalog, sensor, ra_deg, dec_deg, roll_deg)
    k_max = k_max or sensor.stars_per_fov
    return {str(k): round(float(np.mean(counts >= k)), 6) for k in range(1, k_max + 1)}, counts
