"""Step 3: the union of the N_B brightest stars of each sampled field.

For each boresight, the stars inside the sensor's circumscribed circle are
sorted by magnitude and the ``stars_per_fov`` brightest join the catalog
(seed 000, section 2.3). The union over all boresights is the result.
"""

from __future__ import annotations

import numpy as np

from ...sky.fields import FieldIndex
from .result import StepResult

CHUNK = 65536


def brightest_per_fov(catalog, sensor, ra_deg, dec_deg, progress=None):
    """Union of the brightest ``sensor.stars_per_fov`` per circumscribed field.

    ``ra_deg``/``dec_deg`` are the boresights. ``progress`` is an optional
    callable ``progress(done, total, stage)`` told the boresights done in each chunk.
    Returns the step result; the record counts the boresights and how many
    fields held fewer than N_B stars.
    """
    radius = sensor.circumscribed_radius_deg
    n = sensor.stars_per_fov
    index = FieldIndex(catalog.ra_deg, catalog.dec_deg, catalog.vmag, radius_deg=radius)
    chosen = np.zeros(len(catalog), dtype=bool)
    short = below = 0
    fewest = n
    for lo in range(0, len(ra_deg), CHUNK):
        hi = min(lo + CHUNK, len(ra_deg))
        _, counts = index.brightest_union(ra_deg[lo:hi], dec_deg[lo:hi], radius, n, chosen)
        short += int(np.count_nonzero(counts < n))
        below += int(np.count_nonzero(counts < sensor.min_stars))
        fewest = min(fewest, int(counts.min())) if counts.size else fewest
        if progress is not None:
            progress(hi - lo, len(ra_deg), "boresights")
    kept = catalog.take(np.flatnonzero(chosen))
    # A field's N brightest all join the result, so a sampled field holds
    # min(N, its stars here) or more of the result, and exactly its stars
    # here when those are fewer than N: the check needs no second pass.
    return StepResult("brightest_per_fov", kept, {
        "stars_per_fov": n, "radius_deg": radius, "boresights": int(len(ra_deg)),
        "fields_with_fewer_than_n": short, "fewest_in_field_up_to_n": fewest,
        "fields_below_min_stars": below, "input": len(catalog), "kept": len(kept)})
