"""The verification tier: the stars a camera sees that the navigation catalog does not hold.

A solution's attitude is confirmed against the catalog and its tier together (the matcher's ``verify``, the C
core's ``ss_tier_attach``), so that a frame whose catalog stars are few is still judged on every star it
shows. The tier is the source to a depth (the detection limit), through the build's own close pairs at that
depth (a star that blends with a brighter one would confirm a centroid pulled off it), less the catalog's
stars, matched by id and place (a source may repeat an id).
"""

from __future__ import annotations

import numpy as np

from ..onboard import MIN_STARS
from .methods.greedy_cover import rows_of
from .steps import DepthSteps

__all__ = ["verification_tier"]


def verification_tier(source, catalog, limit, mag, min_sep_deg, policy):
    """(tier, record): the stars of ``source`` (in the build's magnitudes) to ``limit`` ((magnitude, where it
    comes from), or None: no tier) that pass the close pairs of ``min_sep_deg`` under ``policy`` at that depth
    and that ``catalog`` does not hold; the tier is None, and the record says 0 stars, when fewer than
    MIN_STARS are left (the C core attaches a tier as an image, which holds MIN_STARS at least). ``mag`` names the magnitudes (V, G or band) in the record."""
    if limit is None:
        return None, {"stars": 0, "mag": mag, "mag_limit": None, "source": "--verify-mag none"}
    single = DepthSteps(source, limit[0], min_sep_deg, policy).steps(limit[0])[1].catalog
    tier = single.take(np.flatnonzero(~rows_of(single, catalog)))
    kept = len(tier) >= MIN_STARS
    rec = {"stars": len(tier) if kept else 0, "mag": mag, "mag_limit": round(limit[0], 3), "source": limit[1]}
    return (tier if kept else None), rec
