"""The plain implementation a user would write instead: scipy's cKDTree.

The same three seed-000 steps and check as starsieve.screening.pipeline.screen, with
every field query a ``cKDTree.query_ball_point``. Used by the benchmarks as
the baseline and as an independent check that both give the same catalog.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from starsieve.sky.geometry import chord_for_angle, radec_to_unit, random_boresights
from starsieve.seeding import rngs_for
from starsieve.screening.steps import close_pairs, magnitude_limit


def brightest_union_kdtree(catalog, sensor, ra, dec, chunk=65536):
    order = np.lexsort((np.arange(len(catalog)), catalog.vmag))  # rank -> row
    tree = cKDTree(radec_to_unit(catalog.ra_deg, catalog.dec_deg)[order])
    chord = chord_for_angle(sensor.circumscribed_radius_deg) * (1 + 1e-12)
    chosen = np.zeros(len(catalog), bool)
    n = sensor.stars_per_fov
    for lo in range(0, len(ra), chunk):
        centres = radec_to_unit(ra[lo:lo + chunk], dec[lo:lo + chunk])
        for ranks in tree.query_ball_point(centres, chord):
            chosen[order[sorted(ranks)[:n]]] = True
    return catalog.take(np.flatnonzero(chosen))


def screen_kdtree(catalog, sensor, samples, seed=0, pair_policy="fainter-of-pair"):
    """Steps 1-3 and the check (one round) with cKDTree; returns the catalogs per step."""
    rng, _, _ = rngs_for(seed)
    ra, dec = random_boresights(rng, samples)
    s1 = magnitude_limit(catalog, sensor.mag_limit).catalog
    s2 = close_pairs(s1, sensor.min_sep_deg, pair_policy).catalog
    s3 = brightest_union_kdtree(s2, sensor, ra, dec)
    tree = cKDTree(radec_to_unit(s3.ra_deg, s3.dec_deg))
    counts = tree.query_ball_point(radec_to_unit(ra, dec), chord_for_angle(sensor.circumscribed_radius_deg),
                                   return_length=True)
    return [s1, s2, s3], int(np.min(counts))
