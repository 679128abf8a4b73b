"""Brightest n per equal-area sky cell (as astrometry.net's uniformize does), on HEALPix.

Cells are HEALPix pixels (healpy, nested) of ``nside``; each keeps its ``n``
brightest stars. The default nside gives cells about half the field across,
and the default n matches seed 000's density: N_B stars per circumscribed field.
"""

from __future__ import annotations

import math

import numpy as np

from ...errors import StarsieveError
from ..steps.result import StepResult

__all__ = ["equal_area_selection", "default_cells"]


def default_cells(sensor):
    """(nside, n per cell) for a sensor: cells near half the narrow field, N_B per field on average."""
    width = min(sensor.fov_x_deg, sensor.fov_y_deg) / 2.0
    nside = 2 ** max(0, round(math.log2(58.6 / width)))  # pixel side ~ 58.6 deg / nside
    pix_area = 41252.96 / (12 * nside * nside)
    field_area = 2 * math.pi * (1 - math.cos(math.radians(sensor.circumscribed_radius_deg))) * (180 / math.pi) ** 2
    return nside, max(1, round(sensor.stars_per_fov * pix_area / field_area))


def equal_area_selection(catalog, sensor, nside=None, per_cell=None):
    """The ``per_cell`` brightest stars of every HEALPix cell."""
    try:
        import healpy
    except ImportError:
        raise StarsieveError("the equal-area method needs healpy: pip install 'starsieve[healpix]'") from None
    d_nside, d_n = default_cells(sensor)
    nside, per_cell = nside or d_nside, per_cell or d_n
    pix = healpy.ang2pix(nside, catalog.ra_deg, catalog.dec_deg, lonlat=True, nest=True)
    order = np.lexsort((np.arange(len(catalog)), catalog.vmag, pix))  # by cell, then brightness
    sp = pix[order]
    first = np.searchsorted(sp, sp, side="left")
    keep = order[np.arange(sp.size) - first < per_cell]
    kept = catalog.take(np.sort(keep))
    return StepResult("equal-area", kept, {"nside": nside, "cells": 12 * nside * nside, "per_cell": per_cell,
                                           "input": len(catalog), "kept": len(kept)})
