"""The skies and command-line lists the benchmark scripts share."""

from __future__ import annotations

import numpy as np


def uniform(n, rng):
    """``n`` directions uniform on the sphere: (ra_deg, dec_deg)."""
    return rng.random(n) * 360.0, np.degrees(np.arcsin(rng.random(n) * 2.0 - 1.0))


def sizes_and_radii(ap, sizes, radii, min_stars, max_radius_deg):
    """``--sizes`` and ``--radii`` (comma-separated) as lists of star counts and radii in degrees; a bad
    list ends the script through ``ap.error`` (one line, exit 2)."""
    try:
        n = [int(float(s)) for s in sizes.split(",")]
        r = [float(x) for x in radii.split(",")]
    except (ValueError, OverflowError) as e:
        ap.error(f"--sizes/--radii: {e}")
    if any(k < min_stars for k in n) or not all(0.0 < x <= max_radius_deg for x in r):
        ap.error(f"--sizes must be at least {min_stars} stars and --radii in (0, {max_radius_deg:g}] deg")
    return n, r
