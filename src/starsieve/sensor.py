"""The star sensor a navigation catalog is built for."""

from __future__ import annotations

import math
from dataclasses import dataclass

from .errors import ParameterError
from .numbers import parse_float

__all__ = ["Sensor", "circumscribed_radius_deg", "parse_fov"]


def circumscribed_radius_deg(fov_x_deg, fov_y_deg):
    """Radius of the circle circumscribing a gnomonic Fx x Fy field (seed 000, eq. 7-9).

    tan^2(eta) = tan^2(Fx/2) + tan^2(Fy/2); 15 x 15 deg gives 10.5468 deg.
    """
    tx = math.tan(math.radians(fov_x_deg) / 2.0)
    ty = math.tan(math.radians(fov_y_deg) / 2.0)
    return math.degrees(math.atan(math.hypot(tx, ty)))


DETECTION_MARGIN_MAG = 0.4  # the detection limit's default, past the catalog's limit


CIRCLE = "circle:"  # --fov circle:D, a circular field of diameter D: the one spelling of a circle


def parse_fov(text):
    """'15x15' -> (15.0, 15.0, 'rectangle'); '15' -> (15.0, 15.0, 'rectangle'), the square (one number is F
    across in every command: a build's F x F, an image's width); 'circle:20' -> (20.0, 20.0, 'circle')."""
    s = str(text).strip().lower()
    shape = "circle" if s.startswith(CIRCLE) else "rectangle"
    parts = s.removeprefix(CIRCLE).split("x")
    usage = f"fov = {text!r} is not 'FXxFY' (e.g. 15x15), one number F for F x F, or 'circle:D' (a circle's diameter)"
    try:
        vals = [parse_float(p) for p in parts]
    except ValueError:
        raise ParameterError(usage) from None
    if len(vals) not in (1, 2) or (shape == "circle" and len(vals) != 1):
        raise ParameterError(usage)
    for v in vals:
        if not (math.isfinite(v) and 0.0 < v <= 90.0):
            raise ParameterError(f"fov = {text!r}: {v:g} deg is out of range (0, 90]")
    return vals[0], vals[-1], shape


def _check(name, value, lo, hi, lo_open=True, hi_open=False):
    ok_lo = value > lo if lo_open else value >= lo
    ok_hi = value < hi if hi_open else value <= hi
    if not (isinstance(value, (int, float)) and math.isfinite(value) and ok_lo and ok_hi):
        left = "(" if lo_open else "["
        right = ")" if hi_open else "]"
        raise ParameterError(f"{name} = {value!r} is out of range {left}{lo}, {hi}{right}")


@dataclass(frozen=True)
class Sensor:
    """Field of view and screening parameters (defaults: seed 000's case).

    ``fov_x_deg`` x ``fov_y_deg`` is the full field (a gnomonic rectangle), or
    with ``shape='circle'`` the diameter of a circular field. ``mag_limit`` is
    the faintest V kept, ``min_sep_deg`` the close-pair threshold,
    ``stars_per_fov`` the N_B brightest kept per field, ``min_stars`` the fewest
    stars the matcher needs in a field.
    """
    fov_x_deg: float = 15.0
    fov_y_deg: float = 15.0
    shape: str = "rectangle"
    mag_limit: float = 5.6
    min_sep_deg: float = 1.0
    stars_per_fov: int = 15
    min_stars: int = 4

    def __post_init__(self):
        if self.shape not in ("rectangle", "circle"):
            raise ParameterError(f"shape = {self.shape!r} is not 'rectangle' or 'circle'")
        _check("fov_x_deg", self.fov_x_deg, 0.0, 90.0)
        _check("fov_y_deg", self.fov_y_deg, 0.0, 90.0)
        if self.shape == "circle" and self.fov_x_deg != self.fov_y_deg:
            raise ParameterError("a circular field has one diameter: fov_x_deg must equal fov_y_deg")
        _check("mag_limit", self.mag_limit, -2.0, 30.0, lo_open=False)
        _check("min_sep_deg", self.min_sep_deg, 0.0, 10.0, lo_open=False)
        if not isinstance(self.stars_per_fov, int) or not 1 <= self.stars_per_fov <= 10000:
            raise ParameterError(f"stars_per_fov = {self.stars_per_fov!r} is out of range [1, 10000]")
        if not isinstance(self.min_stars, int) or not 1 <= self.min_stars <= self.stars_per_fov:
            raise ParameterError(
                f"min_stars = {self.min_stars!r} is out of range [1, stars_per_fov = {self.stars_per_fov}]"
            )

    @property
    def circumscribed_radius_deg(self):
        """Radius of the smallest circle holding the whole field."""
        if self.shape == "circle":
            return self.fov_x_deg / 2.0
        return circumscribed_radius_deg(self.fov_x_deg, self.fov_y_deg)

    @property
    def inscribed_radius_deg(self):
        """Radius of the largest circle inside the field."""
        return min(self.fov_x_deg, self.fov_y_deg) / 2.0

    @property
    def detect_mag(self):
        """The V at which half the stars are detected, unless a camera says otherwise: the limit plus
        DETECTION_MARGIN_MAG (a sensor sees a little deeper than the catalog it carries)."""
        return round(self.mag_limit + DETECTION_MARGIN_MAG, 6)

    @property
    def diagonal_deg(self):
        """Largest angle between two stars seen at once (the pair-database radius)."""
        return 2.0 * self.circumscribed_radius_deg

    @classmethod
    def from_record(cls, record):
        """The sensor a ``sensor`` record of report.json (or compare.json) describes; KeyError if incomplete."""
        return cls(fov_x_deg=record["fov_x_deg"], fov_y_deg=record["fov_y_deg"], shape=record["shape"],
                   mag_limit=record["mag_limit"], min_sep_deg=record["min_sep_deg"],
                   stars_per_fov=record["stars_per_fov"], min_stars=record["min_stars"])

    def with_mag_limit(self, mag_limit):
        """The same sensor with another limiting magnitude."""
        return Sensor(self.fov_x_deg, self.fov_y_deg, self.shape, float(mag_limit),
                      self.min_sep_deg, self.stars_per_fov, self.min_stars)

    def fov_label(self):
        return f"{CIRCLE}{self.fov_x_deg:g}" if self.shape == "circle" else f"{self.fov_x_deg:g}x{self.fov_y_deg:g}"
