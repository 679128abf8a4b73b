"""Step 3: the union of the N_B brightest stars of each sampled field.

For each boresight, the stars inside the sensor's circumscribed circle are
sorted by magnitude and the ``stars_per_fov`` brightest join the catalog
(seed 000, section 2.3). The union over all boresights is the result.
"""

from __future__ import annotations

import numpy as np

from ..fields import FieldIndex
from .result import StepResult

CHUNK = 65536


def brightest_per_fov(catalog, sensor, ra_deg, dec_deg, progress=None):
    """Union of the brightest ``sensor.stars_per_fov`` per circumscribed field.

    ``ra_deg``/``dec_deg`` are the boresights. ``progress`` is an optional
    callable receiving the number of boresights done in each chunk.
    Returns the step result; the record counts the boresights and how many
    fields held fewer than N_B stars.
    """
    radius = sensor.circumscribed_radius_deg
    index = FieldIndex(catalog.ra_deg, catalog.dec_deg, catalog.vmag, radius_deg=radius)
    chosen = np.zeros(len(catalog), dtype=bool)
    short = 0
    for lo in range(0, len(ra_deg), CHUNK):
        hi = min(lo + CHUNK, len(ra_deg))
        offsets, idx = index.brightest_batch(ra_deg[lo:hi], dec_deg[lo:hi], radius, sensor.stars_per_fov)
        chosen[idx] = True
        short += int(np.count_nonzero(np.diff(offsets) < sensor.stars_per_fov))
        if progress is not None:
            progress(hi - lo)
    kept = catalog.take(np.flatnonzero(chosen))
    return StepResult("brightest_per_fov", kept, {
        "stars_per_fov": sensor.stars_per_fov, "radius_deg": radius, "boresights": int(len(ra_deg)),
        "fields_with_fewer_than_n": short, "input": len(catalog), "kept": len(kept)})
