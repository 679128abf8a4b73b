"""A catalog seen in a camera's band.

A catalog knows its photometric system (:func:`photometric_system`: Hipparcos, BSC5, Tycho files are V and
B-V; Gaia's are G and BP-RP). :func:`in_band` screens it in a camera's band: the band magnitude
V + c (B-V) takes ``vmag``'s place for every step that sorts and cuts, and the V it had goes to
``band_mag``, swapped back by :func:`out_of_band` before the catalog is written. A camera meets only a
catalog of the system it was calibrated in: a band magnitude never silently takes V's place.
"""

from __future__ import annotations

import numpy as np

from ..errors import StarsieveError
from .model import SYSTEMS

__all__ = ["photometric_system", "in_band", "out_of_band", "band_of"]


def photometric_system(catalog):
    """The photometric system of a catalog's ``vmag`` and ``bv`` columns: 'V, B-V' or 'G, BP-RP'."""
    from ..io.readers.gaia import GAIA_SOURCE

    return SYSTEMS[1] if catalog.source.startswith(GAIA_SOURCE) else SYSTEMS[0]


def _check_system(catalog, camera):
    system = photometric_system(catalog)
    if system != camera.system:
        raise StarsieveError(f"the camera was calibrated in {camera.system}, the catalog {catalog.source[:60]!r} is "
                             f"in {system}: calibrate the camera against this catalog")
    if system == SYSTEMS[1] and camera.color_term != 0.0:
        bad = np.flatnonzero(~np.isfinite(catalog.bv))
        if bad.size:
            raise StarsieveError(f"{catalog.source[:80]}: star {int(catalog.id[bad[0]])} has no bp_rp, which the "
                                 f"camera's band (colour term {camera.color_term:+.3f}) needs ({bad.size} such stars)")


def in_band(catalog, camera):
    """``catalog`` screened in ``camera``'s band (module doc): its vmag the band magnitude, its band_mag the V
    it had. A Gaia star without BP-RP, where the band needs a colour, is an error (a Hipparcos star without
    B-V takes the camera's mean colour)."""
    _check_system(catalog, camera)
    return catalog.replace(vmag=camera.band_mag(catalog.vmag, catalog.bv), band_mag=catalog.vmag)


def out_of_band(catalog):
    """The inverse of :func:`in_band`: V back in ``vmag``, the band magnitude in ``band_mag``."""
    return catalog.replace(vmag=catalog.band_mag, band_mag=catalog.vmag)


def band_of(sky, camera):
    """The band magnitudes ``camera`` sees of the stars of ``sky`` (what simulated frames and images draw):
    the catalog's own magnitude where the camera has no colour term, else its band, the systems checked."""
    if camera.color_term == 0.0:
        return np.asarray(sky.vmag, float)
    _check_system(sky, camera)
    return camera.band_mag(sky.vmag, sky.bv)
