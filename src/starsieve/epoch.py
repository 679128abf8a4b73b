"""Moving catalog positions to another epoch with their proper motions.

Space motion is ERFA's ``pmsafe`` (through pyerfa): it applies proper
motion, parallax and radial velocity rigorously and guards against tiny
parallaxes. Stars without a proper motion keep their position.
"""

from __future__ import annotations

import warnings

import erfa
import numpy as np

from .errors import ParameterError

__all__ = ["propagate", "julian_epoch_to_jd", "check_epoch", "EPOCH_RANGE_YR"]

# Linear space motion from a catalog epoch holds to well under a milliarcsecond per decade for
# the stars of a navigation catalog; beyond two centuries it is no longer a catalog position.
EPOCH_RANGE_YR = (1900.0, 2100.0)

_MAS_TO_RAD = np.pi / (180.0 * 3600.0 * 1000.0)


def julian_epoch_to_jd(epoch_yr):
    """Two-part Julian date (2451545.0, days) of a Julian epoch in years."""
    return 2451545.0, (float(epoch_yr) - 2000.0) * 365.25


def check_epoch(epoch_yr, what="epoch"):
    """``epoch_yr`` as a float in :data:`EPOCH_RANGE_YR`, else :class:`ParameterError` naming ``what``."""
    lo, hi = EPOCH_RANGE_YR
    try:
        e = float(epoch_yr)
    except (TypeError, ValueError):
        raise ParameterError(f"{what} = {epoch_yr!r} is not a number (Julian years)") from None
    if not lo <= e <= hi:  # also NaN
        raise ParameterError(f"{what} = {epoch_yr!r} is out of range [{lo:g}, {hi:g}] (Julian years)")
    return e


def propagate(catalog, epoch_yr):
    """Return ``catalog`` with positions moved to ``epoch_yr`` (Julian years).

    Uses ``erfa.pmsafe``; pm in RA is converted from RA* (times cos Dec) to
    dRA/dt. Missing parallax or radial velocity count as zero. A catalog
    already at ``epoch_yr`` is returned unchanged.
    """
    epoch_yr = check_epoch(epoch_yr, "epoch_yr")
    if epoch_yr == catalog.epoch_yr or len(catalog) == 0:
        return catalog
    pm_ra = catalog.pm_ra_mas_per_yr
    pm_de = catalog.pm_dec_mas_per_yr
    has_pm = np.isfinite(pm_ra) & np.isfinite(pm_de)
    if not has_pm.any():
        return catalog.replace(epoch_yr=epoch_yr, notes=catalog.notes + (
            {"kind": "no_proper_motion", "count": len(catalog),
             "message": f"no proper motions: positions kept from epoch {catalog.epoch_yr} for {epoch_yr}"},))
    ra = np.radians(catalog.ra_deg)
    dec = np.radians(catalog.dec_deg)
    cosd = np.maximum(np.cos(dec), 1e-12)
    pmr = np.where(has_pm, np.nan_to_num(pm_ra) * _MAS_TO_RAD / cosd, 0.0)
    pmd = np.where(has_pm, np.nan_to_num(pm_de) * _MAS_TO_RAD, 0.0)
    px = np.where(np.isfinite(catalog.parallax_mas), catalog.parallax_mas, 0.0) / 1000.0
    ep1a, ep1b = julian_epoch_to_jd(catalog.epoch_yr)
    ep2a, ep2b = julian_epoch_to_jd(epoch_yr)
    with warnings.catch_warnings():
        # pmsafe warns (status 1-4) when it clamps a tiny parallax: intended here.
        warnings.simplefilter("ignore", erfa.ErfaWarning)
        ra2, dec2, pmr2, pmd2, px2, rv2 = erfa.pmsafe(ra, dec, pmr, pmd, px, np.zeros_like(ra),
                                                      ep1a, ep1b, ep2a, ep2b)
    notes = catalog.notes
    if not has_pm.all():
        notes = notes + ({"kind": "no_proper_motion", "count": int(np.count_nonzero(~has_pm)),
                          "message": f"{int(np.count_nonzero(~has_pm))} stars without a proper motion keep their "
                                     f"epoch {catalog.epoch_yr} position at {epoch_yr}"},)
    ra_deg = np.degrees(ra2) % 360.0
    ra_deg = np.where(ra_deg >= 360.0, 0.0, ra_deg)
    dec_deg = np.clip(np.degrees(dec2), -90.0, 90.0)
    # pmsafe returns the pm at the new epoch; RA* again includes cos(Dec).
    new_pm_ra = np.where(has_pm, pmr2 * np.cos(dec2) / _MAS_TO_RAD, np.nan)
    new_pm_de = np.where(has_pm, pmd2 / _MAS_TO_RAD, np.nan)
    return catalog.replace(ra_deg=ra_deg, dec_deg=dec_deg, pm_ra_mas_per_yr=new_pm_ra,
                           pm_dec_mas_per_yr=new_pm_de, epoch_yr=epoch_yr, notes=notes)
