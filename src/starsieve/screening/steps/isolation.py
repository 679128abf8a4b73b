"""Optional step after the close pairs: drop the stars a sensor cannot tell from a detectable neighbour.

The close-pair step looks only at the stars brighter than the limit. A star
whose neighbour within ``radius_arcmin`` is fainter than the limit but still
detectable (V <= ``neighbour_mag``) images next to it, often inside the
matcher's match radius: a solver can take the one for the other, and a wrong
id is a false identification. This step keeps a star only if the full source
catalog holds no such neighbour. At V <= 6.0 with 3' it keeps 3929 of the
3987 stars after the close pairs (the embedded catalog, neighbours to V 7.0),
and on simulated frames it removes the last false identifications (README,
identification).
"""

from __future__ import annotations

import numpy as np

from ...sky.geometry import chord_for_angle
from .result import StepResult

__all__ = ["isolation"]


def isolation(catalog, source, radius_arcmin, neighbour_mag):
    """Stars of ``catalog`` with no other star of ``source`` (V <= neighbour_mag) within ``radius_arcmin``."""
    near = source.take(np.flatnonzero(source.vmag <= neighbour_mag))
    keep = np.ones(len(catalog), bool)
    if len(catalog) and len(near):
        from scipy.spatial import cKDTree  # loaded when the step runs: it is optional

        tree = cKDTree(near.unit_vectors())
        r = chord_for_angle(radius_arcmin / 60.0)
        counts = tree.query_ball_point(catalog.unit_vectors(), r, return_length=True)
        # the star itself is in the source when it came from it; any other is a neighbour
        own = np.isin(catalog.id, near.id)
        keep = counts - own.astype(np.int64) <= 0
    kept = catalog.take(np.flatnonzero(keep))
    return StepResult("isolation", kept, {"radius_arcmin": float(radius_arcmin), "neighbour_mag": float(neighbour_mag),
                                          "input": len(catalog), "kept": len(kept)})
