"""Step 3: the union of the N_B brightest stars of each sampled field.

For each boresight, the stars inside the sensor's circumscribed circle are
sorted by magnitude and the ``stars_per_fov`` brightest join the catalog
(seed 000, section 2.3). The union over all boresights is the result.
"""

from __future__ import annotations

import numpy as np

from ...sky.fields import FieldIndex
from ..ranking import selection_rank
from .result import StepResult

CHUNK = 65536
CAPS_FROM = 200_000  # boresights from which a brightness-ordered cell-cap table pays (bench_build.py)


def pool_fill(catalog, sensor, chosen, pool, ra_deg, dec_deg):
    """Mark (in ``chosen``) the pool stars that bring each field's inscribed circle up to ``min_stars``.

    Within the circle of each boresight the chosen stars come first, then the
    pool brightest first; the first ``min_stars`` of them are kept.
    """
    cand = np.flatnonzero(chosen | pool)
    sub = catalog.take(cand)
    rank = selection_rank(sub, pool[cand]).astype(float)
    r = sensor.inscribed_radius_deg
    index = FieldIndex(sub.ra_deg, sub.dec_deg, rank, radius_deg=r)
    mark = np.zeros(cand.size, dtype=bool)
    for lo in range(0, len(ra_deg), CHUNK):
        index.brightest_union(ra_deg[lo:lo + CHUNK], dec_deg[lo:lo + CHUNK], r, min(sensor.min_stars, sensor.stars_per_fov),
                              mark)
    chosen[cand[mark]] = True
    return chosen


def brightest_per_fov(catalog, sensor, ra_deg, dec_deg, progress=None, pool=None):
    """Union of the brightest ``sensor.stars_per_fov`` per circumscribed field.

    ``ra_deg``/``dec_deg`` are the boresights. ``progress`` is an optional
    callable ``progress(done, total, stage)`` told the boresights done in each chunk.
    ``pool`` (bool per star, optional) marks a deeper pool: its stars are not
    among a field's N_B, but a field whose inscribed circle holds fewer than
    ``sensor.min_stars`` chosen stars takes its brightest pool stars there up
    to that many (:func:`pool_fill`).
    Returns the step result; the record counts the boresights and how many
    fields held fewer than N_B stars.
    """
    radius = sensor.circumscribed_radius_deg
    n = sensor.stars_per_fov
    pool = np.zeros(len(catalog), bool) if pool is None else np.asarray(pool, bool)
    main = np.flatnonzero(~pool)
    index = FieldIndex(catalog.ra_deg[main], catalog.dec_deg[main], catalog.vmag[main], radius_deg=radius)
    if len(ra_deg) >= CAPS_FROM:  # enough boresights to repay the table (the same stars either way)
        index.prepare_brightest(radius)
    chosen_main = np.zeros(main.size, dtype=bool)
    short = below = 0
    fewest = n
    for lo in range(0, len(ra_deg), CHUNK):
        hi = min(lo + CHUNK, len(ra_deg))
        _, counts = index.brightest_union(ra_deg[lo:hi], dec_deg[lo:hi], radius, n, chosen_main)
        short += int(np.count_nonzero(counts < n))
        below += int(np.count_nonzero(counts < sensor.min_stars))
        fewest = min(fewest, int(counts.min())) if counts.size else fewest
        if progress is not None:
            progress(hi - lo, len(ra_deg), "boresights")
    chosen = np.zeros(len(catalog), dtype=bool)
    chosen[main[chosen_main]] = True
    record = {"stars_per_fov": n, "radius_deg": radius, "boresights": int(len(ra_deg))}
    if pool.any():
        # every roll's true field holds the inscribed circle: where that circle has fewer than
        # min_stars chosen stars, its brightest pool stars fill it up to min_stars
        pool_fill(catalog, sensor, chosen, pool, ra_deg, dec_deg)
        record.update(pool_radius_deg=sensor.inscribed_radius_deg, pool_stars=int(np.count_nonzero(chosen & pool)))
    else:
        record.update(fields_with_fewer_than_n=short, fewest_in_field_up_to_n=fewest, fields_below_min_stars=below)
    kept = catalog.take(np.flatnonzero(chosen))
    # A field's N brightest all join the result, so a sampled field holds
    # min(N, its stars here) or more of the result, and exactly its stars
    # here when those are fewer than N: the check needs no second pass
    # (with a pool, the record leaves that out and the check counts).
    return StepResult("brightest_per_fov", kept, {**record, "input": len(catalog), "kept": len(kept)})
