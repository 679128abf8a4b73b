"""The observation: when an image was taken and how its observer moved, and the sky it saw then.

A camera sees each star where it was at the image's date (proper motion, :func:`~starsieve.epoch.propagate`),
displaced by the observer's own motion: stellar aberration, up to ``v / c`` radians towards the direction of
motion, 20.5" for the Earth's orbit (30 km/s), a few arcseconds more for a spacecraft's orbit. :func:`observed`
gives the catalog as that observer sees it (ERFA's ``ab``: the proper direction of each star's natural one,
through pyerfa), so an attitude matched against it is the camera's attitude in ICRS. The Earth's barycentric
velocity is ERFA's ``epv00`` at the time (a ground camera's annual aberration; the diurnal part, under 0.32",
is left out).
"""

from __future__ import annotations

import math
import re
import warnings

import numpy as np

from .errors import ParameterError
from .sky.geometry import unit_to_radec

__all__ = ["Observation", "parse_time", "parse_velocity", "earth_velocity_km_s", "aberrate", "observed",
           "LIGHT_KM_S", "MAX_SPEED_KM_S"]

LIGHT_KM_S = 299792.458
AU_KM = 149597870.7
MAX_SPEED_KM_S = 1000.0  # past any solar-system observer's speed: a bigger one is a unit mistake
_ISO = re.compile(r"^(\d{4})-(\d{2})-(\d{2})(?:[T ](\d{2}):(\d{2})(?::(\d{2}(?:\.\d+)?))?)?(Z|[+-]00:?00)?$")


class Observation:
    """When (``jd1 + jd2``, TT, and the Julian epoch ``epoch_yr``) and the observer's barycentric velocity
    (km/s, ICRS axes); ``source`` says where each came from."""

    def __init__(self, jd_tt=None, velocity_km_s=None, time_source=None, velocity_source=None):
        self.jd_tt = jd_tt
        self.velocity_km_s = None if velocity_km_s is None else np.asarray(velocity_km_s, float)
        self.time_source, self.velocity_source = time_source, velocity_source

    @property
    def epoch_yr(self):
        return None if self.jd_tt is None else 2000.0 + (sum(self.jd_tt) - 2451545.0) / 365.25

    def record(self):
        rec = {}
        if self.jd_tt is not None:
            rec.update(epoch_yr=round(self.epoch_yr, 8), time_source=self.time_source)
        if self.velocity_km_s is not None:
            rec.update(velocity_km_s=[round(float(v), 6) for v in self.velocity_km_s],
                       velocity_source=self.velocity_source)
        return rec


def parse_time(text, what="--time"):
    """(jd1, jd2) TT of an ISO-8601 UTC time (``2019-07-29T20:47:26``, ``Z`` or ``+00:00`` allowed; a date
    alone is its midnight), else :class:`ParameterError` naming ``what`` and the value."""
    import erfa

    m = _ISO.match(str(text).strip())
    if not m:
        raise ParameterError(f"{what} = {text!r} is not an ISO-8601 UTC time (e.g. 2019-07-29T20:47:26)")
    y, mo, d = (int(g) for g in m.groups()[:3])
    h, mi = int(m.group(4) or 0), int(m.group(5) or 0)
    s = float(m.group(6) or 0.0)
    if not 1900 <= y <= 2100:
        raise ParameterError(f"{what} = {text!r}: the year is out of range [1900, 2100]")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", erfa.ErfaWarning)  # "dubious year" for dates past the leap-second table
        try:
            u1, u2 = erfa.dtf2d("UTC", y, mo, d, h, mi, s)
            t1, t2 = erfa.utctai(u1, u2)
            return tuple(float(v) for v in erfa.taitt(t1, t2))
        except erfa.ErfaError:
            raise ParameterError(f"{what} = {text!r} is not a calendar time (month, day, hour or second out of "
                                 "range)") from None


def parse_velocity(text, what="--velocity"):
    """The barycentric velocity VX,VY,VZ (km/s, ICRS axes) as an array, else :class:`ParameterError`."""
    parts = str(text).split(",")
    try:
        v = np.array([float(p) for p in parts], float)
    except ValueError:
        v = np.array([])
    if v.size != 3 or not np.isfinite(v).all():
        raise ParameterError(f"{what} = {text!r} is not three finite numbers VX,VY,VZ (km/s)")
    if float(np.linalg.norm(v)) > MAX_SPEED_KM_S:
        raise ParameterError(f"{what} = {text!r}: {np.linalg.norm(v):.6g} km/s is faster than any observer in the "
                             f"solar system ({MAX_SPEED_KM_S:g} km/s); the unit is km/s")
    return v


def earth_velocity_km_s(jd_tt):
    """The Earth's barycentric velocity (km/s, ICRS axes) at TT ``jd_tt`` (two parts): ERFA's epv00."""
    import erfa

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", erfa.ErfaWarning)  # outside 1900-2100 it is less exact; refused above
        _, pvb = erfa.epv00(*jd_tt)
    return np.asarray(pvb["v"] if pvb.dtype.names else pvb[1], float) * AU_KM / 86400.0


def aberrate(catalog, velocity_km_s):
    """``catalog`` as an observer moving at ``velocity_km_s`` (barycentric, km/s) sees it: each natural
    direction to its proper one (erfa.ab, the observer 1 au from the Sun)."""
    import erfa

    v = np.asarray(velocity_km_s, float) / LIGHT_KM_S
    if len(catalog) == 0 or not v.any():
        return catalog
    bm1 = math.sqrt(1.0 - float(v @ v))
    ra, dec = unit_to_radec(erfa.ab(catalog.unit_vectors(), v, 1.0, bm1))
    speed = float(np.linalg.norm(velocity_km_s))
    return catalog.replace(ra_deg=ra, dec_deg=dec, notes=catalog.notes + (
        {"kind": "aberration", "count": len(catalog),
         "message": f"positions as an observer at {speed:.3f} km/s sees them (aberration)"},))


def observed(catalog, observation):
    """``catalog`` at the observation's epoch, as its observer sees it: propagated, then aberrated."""
    from .epoch import propagate

    if catalog is None:
        return None
    if observation.jd_tt is not None:
        catalog = propagate(catalog, observation.epoch_yr)
    if observation.velocity_km_s is not None:
        catalog = aberrate(catalog, observation.velocity_km_s)
    return catalog
