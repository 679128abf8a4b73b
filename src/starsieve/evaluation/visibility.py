"""What a sensor sees of a catalog: every count, summary and search of the stars in its fields.

All of it rests on :func:`starsieve.sky.fields.field_members` (the stars of a
field in the circumscribed circle, the inscribed circle or the true Fx x Fy
rectangle at a roll):
- :func:`field_counts` and :func:`summarize_counts`: stars per field over
  boresights independent of those used to build (seed 000 Table 1 and more);
- :func:`stars_around`: the stars of one field (seed 000 Table 2);
- :func:`coverage`: the fewest stars the true field holds over rolls at every
  direction of an RA/Dec grid, with its holes and worst directions;
- :func:`worst_true_field`: a deterministic search for the fewest stars the
  true field holds at any attitude (an upper bound on the minimum);
- :func:`pair_database`: the entries and bytes of a pair (k-vector) database.

These read catalogs and never change them; the report only draws what they return.
"""

from __future__ import annotations

import math

import numpy as np

from ..onboard import pair_section_size
from ..sky.fields import FieldIndex
from ..sky.fields import field_counts as _count
from ..sky.fields import field_members, roll_span
from ..sky.geometry import lattice_for_spacing, radec_to_unit

__all__ = ["field_counts", "summarize_counts", "histogram", "stars_around", "pair_database", "coverage",
           "coverage_grid", "fewest_over_rolls", "worst_true_field", "PERCENTILES", "W_THRESHOLD"]

PERCENTILES = (1, 5, 25, 50, 75, 95, 99)
W_THRESHOLD = 31  # seed 000's W: share of fields with fewer than 31 stars


def field_counts(catalog, sensor, ra_deg, dec_deg, roll_deg, shapes=("circumscribed", "inscribed", "rectangle"),
                 index=None):
    """Stars per field for each attitude: dict shape -> int64 counts (see :data:`~starsieve.sky.fields.SHAPES`)."""
    index = index or FieldIndex(catalog.ra_deg, catalog.dec_deg, radius_deg=sensor.circumscribed_radius_deg)
    return {shape: _count(catalog, sensor, ra_deg, dec_deg, roll_deg, shape, index) for shape in shapes}


def histogram(counts):
    """Fields holding 0, 1, 2, ... stars (a list; its length is max + 1)."""
    return np.bincount(np.asarray(counts, dtype=np.int64)).tolist()


def summarize_counts(counts, k_max, min_stars=None):
    """min, max, mode, mean, sd, CV, percentiles, share below 31, P(count >= k) for k = 1..k_max, histogram."""
    counts = np.asarray(counts, dtype=np.int64)
    hist = np.bincount(counts)
    n = counts.size
    mean, sd = float(counts.mean()), float(counts.std())
    summary = {
        "fields": int(n),
        "min": int(counts.min()),
        "max": int(counts.max()),
        "mode": int(np.argmax(hist)),
        "mean": round(mean, 4),
        "sd": round(sd, 4),
        "cv": round(sd / mean, 4) if mean else None,
        "percentiles": {str(p): float(v) for p, v in zip(PERCENTILES, np.percentile(counts, PERCENTILES))},
        "share_below_31": round(float(np.count_nonzero(counts < W_THRESHOLD) / n), 6),
        "p_at_least": {str(k): round(float(np.count_nonzero(counts >= k) / n), 6) for k in range(1, k_max + 1)},
        "histogram": hist.tolist(),
    }
    if min_stars is not None:
        summary["p_at_least_min_stars"] = round(float(np.count_nonzero(counts >= min_stars) / n), 6)
    return summary


def stars_around(catalog, sensor, ra_deg, dec_deg, roll_deg=0.0):
    """Stars of one field (seed 000 Table 2): indices in the circumscribed circle and the true field at ``roll_deg``."""
    one = (np.array([ra_deg], float), np.array([dec_deg], float), np.array([roll_deg], float))
    return {shape: field_members(catalog, sensor, *one, shape=shape)[1] for shape in ("circumscribed", "rectangle")}


def pair_database(catalog, sensor):
    """A pair (k-vector) database: star pairs closer than the field's diagonal, and its size as the flight
    image's pair section holds it (``onboard.pair_section_size``: two u16 record indices a pair up to
    65,536 stars, else two u32, the k-vector after them). Returns entries, bytes per entry, bytes.
    """
    n = len(catalog)
    entries = 0
    if n >= 2:  # each star's cone at the diagonal through the mesh index, counting the stars after it in
        # the index's order (MeshIndex.pair_count; a cell-cap table never repays its build for one cone a
        # star: benchmarks/bench_pairs.py measures both)
        if sensor.diagonal_deg <= 90.0:
            index = FieldIndex(catalog.ra_deg, catalog.dec_deg, radius_deg=sensor.diagonal_deg)
            entries = index.pair_count(sensor.diagonal_deg)
        else:  # a field wider than a hemisphere's cone: every pair but those further apart, found as the stars
            # near each star's antipode (each such pair twice)
            far = 180.0 - sensor.diagonal_deg
            index = FieldIndex(catalog.ra_deg, catalog.dec_deg, radius_deg=far)
            anti_ra, anti_dec = (np.asarray(catalog.ra_deg) + 180.0) % 360.0, -np.asarray(catalog.dec_deg)
            entries = n * (n - 1) // 2 - int(index.count_batch(anti_ra, anti_dec, far).sum()) // 2
    per = 4 if n <= 65536 else 8
    return {"radius_deg": sensor.diagonal_deg, "entries": entries, "bytes_per_entry": per,
            "bytes": pair_section_size(n, entries, 0.0, sensor.diagonal_deg)}


def fewest_over_rolls(catalog, sensor, ra_deg, dec_deg, rolls=12, index=None):
    """Fewest stars the true field holds at each boresight over ``rolls`` rolls spread over its symmetry."""
    ra, dec = np.asarray(ra_deg, float), np.asarray(dec_deg, float)
    roll = np.arange(rolls) * roll_span(sensor) / rolls
    counts = _count(catalog, sensor, np.repeat(ra, rolls), np.repeat(dec, rolls), np.tile(roll, ra.size), index=index)
    return counts.reshape(ra.size, rolls).min(axis=1)


def coverage_grid(step_deg=2.0):
    """Cell centres (ra_deg, dec_deg), each (n_dec, n_ra), of a regular RA/Dec grid."""
    ra = np.arange(step_deg / 2, 360.0, step_deg)
    dec = np.arange(-90.0 + step_deg / 2, 90.0, step_deg)
    return np.meshgrid(ra, dec)


def coverage(catalog, sensor, step_deg=2.0, rolls=12, worst=5, index=None):
    """The coverage map: fewest stars of the true field over ``rolls`` rolls at each direction of a grid.

    Returns a JSON-ready dict: the grid (``step_deg``, RA and Dec of the
    centres), ``fewest`` as rows of Dec, the overall minimum, the number of
    holes (directions below ``sensor.min_stars``) and the ``worst`` directions. ``index`` may be a
    :class:`~starsieve.sky.fields.FieldIndex` over ``catalog`` built for the circumscribed radius.
    """
    gra, gdec = coverage_grid(step_deg)
    fewest = fewest_over_rolls(catalog, sensor, gra.ravel(), gdec.ravel(), rolls, index=index).reshape(gra.shape)
    flat = fewest.ravel()
    order = np.argsort(flat, kind="stable")[:worst]
    return {"grid_deg": step_deg, "rolls": rolls, "boresights": int(flat.size),
            "ra_deg": gra[0].tolist(), "dec_deg": gdec[:, 0].tolist(), "fewest_grid": fewest.tolist(),
            "fewest": int(flat.min()), "holes": int(np.count_nonzero(flat < sensor.min_stars)),
            "worst": [[round(float(gra.ravel()[i]), 3), round(float(gdec.ravel()[i]), 3), int(flat[i])]
                      for i in order]}


def _offsets(ra, dec, step_deg, n=2):
    """Boresights around (ra, dec) on a (2n+1)^2 tangent-plane grid of ``step_deg``."""
    d = np.arange(-n, n + 1) * step_deg
    dx, dy = np.meshgrid(d, d)
    dra = dx.ravel() / max(math.cos(math.radians(dec)), 1e-6)
    return (ra + dra) % 360.0, np.clip(dec + dy.ravel(), -90.0, 90.0)


def _true_counts(catalog, sensor, ra, dec, roll, index):
    return _count(catalog, sensor, ra, dec, roll, index=index)


def worst_true_field(catalog, sensor, grid_deg=1.0, roll_step_deg=7.5, keep=30, rounds=4, progress=None):
    """(fewest, worst attitudes) of the true field over the sphere and all rolls.

    A Fibonacci lattice of boresights ``grid_deg`` apart times rolls every
    ``roll_step_deg`` over the field's symmetry, then ``rounds`` of local
    refinement of the ``keep`` worst attitudes on ever finer grids: an upper
    bound on the true minimum that the refinement drives down. ``worst``
    lists distinct places as dicts (ra_deg, dec_deg, roll_deg, stars), fewest
    first. ``progress`` is called with 1 after the grid and after each round.
    """
    index = FieldIndex(catalog.ra_deg, catalog.dec_deg, radius_deg=sensor.circumscribed_radius_deg)
    ra, dec = lattice_for_spacing(grid_deg)
    span = roll_span(sensor)
    rolls = np.arange(0.0, span, roll_step_deg)
    A_ra, A_dec, A_roll = np.repeat(ra, rolls.size), np.repeat(dec, rolls.size), np.tile(rolls, ra.size)
    counts = _true_counts(catalog, sensor, A_ra, A_dec, A_roll, index)
    order = np.argsort(counts, kind="stable")[:keep]
    best = [(int(counts[i]), float(A_ra[i]), float(A_dec[i]), float(A_roll[i])) for i in order]
    if progress:
        progress(1)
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
        cc = _true_counts(catalog, sensor, cra, cdec, croll, index)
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
        if progress:
            progress(1)
    # list distinct places: boresights at least a grid step apart
    worst, places = [], []
    for c, a, d, rl in best:
        v = radec_to_unit(a, d)
        if all(v @ w < math.cos(math.radians(grid_deg)) for w in places):
            places.append(v)
            worst.append({"ra_deg": round(a, 4), "dec_deg": round(d, 4), "roll_deg": round(rl, 3), "stars": c})
    return best[0][0], worst
