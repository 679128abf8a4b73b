"""Brightest N per field on a fixed lattice of field centres (as tetra3 and cedar-solve do).

Instead of random boresights, the N_B brightest stars of the circumscribed
field are kept for every centre of a Fibonacci lattice whose points lie
``spacing_deg`` apart: deterministic, and every direction is within about
spacing / sqrt(3) of a centre.
"""

from __future__ import annotations

import numpy as np

from ...sky.fields import FieldIndex
from ...sky.geometry import lattice_for_spacing
from ..steps.result import StepResult

__all__ = ["lattice_selection"]


def lattice_selection(catalog, sensor, spacing_deg=None):
    """Union of the brightest N_B per circumscribed field over a lattice of centres."""
    spacing = spacing_deg or min(sensor.fov_x_deg, sensor.fov_y_deg) / 4.0
    ra, dec = lattice_for_spacing(spacing)
    r = sensor.circumscribed_radius_deg
    index = FieldIndex(catalog.ra_deg, catalog.dec_deg, catalog.vmag, radius_deg=r)
    chosen, _ = index.brightest_union(ra, dec, r, sensor.stars_per_fov)
    kept = catalog.take(np.flatnonzero(chosen))
    return StepResult("lattice", kept, {"spacing_deg": spacing, "centres": int(ra.size),
                                        "stars_per_fov": sensor.stars_per_fov, "input": len(catalog),
                                        "kept": len(kept)})
