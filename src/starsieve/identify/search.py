"""Which search a field known this well needs: the one decision that solve, calibrate and the flight image take.

A field told as F across and known to a share E of itself spans the fields F (1 +- E); their focal lengths
are one focal length and a tolerance (:func:`starsieve.camera.focal_range`). Up to BAND_TOLERANCE (2%) of
focal length the pyramid search of pairs covers it in one band; past that it is searched by the shape of
four-star patterns, whose keys need no scale (identify/patterns.py), over the whole range at once.
"""

from __future__ import annotations

from ..camera import field_deg, fields_as_share, focal_range
from .options import BAND_TOLERANCE

__all__ = ["Search", "search_for_share", "search_for_fields"]


class Search:
    """A search: the pinhole ``camera`` at the range's middle focal length, its focal ``tolerance``, and whether
    it goes by the shape of patterns (``patterns``)."""

    def __init__(self, camera, tolerance):
        self.camera, self.tolerance = camera, float(tolerance)
        self.patterns = self.tolerance > BAND_TOLERANCE

    @property
    def options(self):
        """The matcher's options of this search (both engines take them): its focal tolerance (at least 0.001,
        the matcher's narrowest) and the search by shape where it applies."""
        return {"focal_tolerance": (max(self.tolerance, 0.001),), **({"patterns": True} if self.patterns else {})}

    @property
    def fields_deg(self):
        """(narrowest, widest): the fields across the detector's width the search covers."""
        f, t, w = self.camera.focal_px, self.tolerance, self.camera.width_px
        return field_deg(f * (1.0 + t), w), field_deg(f * (1.0 - t), w)


def search_for_share(camera, share):
    """The :class:`Search` of ``camera`` (a pinhole of the told field) whose field is known to ``share`` of
    itself (0: known)."""
    if not share:
        return Search(camera, 0.0)
    f0, tol = focal_range(camera.fov_x_deg, share, camera.width_px)
    return Search(camera.replace(focal_px=f0), tol)


def search_for_fields(camera, narrowest_deg, widest_deg):
    """The :class:`Search` that covers every field from ``narrowest_deg`` to ``widest_deg`` across ``camera``'s
    width (``camera``: the detector and its aspect; its focal length is replaced)."""
    mid, share = fields_as_share(narrowest_deg, widest_deg)
    f0, tol = focal_range(mid, share, camera.width_px)
    return Search(camera.replace(focal_px=f0), tol)
