"""Ways to choose the navigation stars from the screened base catalog (steps 1-2), in one table.

``mc`` is seed 000's step 3; the others are its alternatives, compared side
by side by :mod:`starsieve.evaluation.compare`. :data:`METHODS` maps each
name to its function and the options it takes (name, type, default, help);
the CLI's ``--method-option KEY=VALUE`` and :func:`select` both read it, so a
new method is one module and one row.

``magnitude``     the base catalog itself (limit and close pairs only)
``mc``            N_B brightest per circumscribed field over M random boresights
``exact``         the limit of ``mc`` as M grows, computed without sampling
``lattice``       N_B brightest per field over a fixed lattice of centres
``equal-area``    the n brightest per HEALPix cell
``greedy-cover``  brightest-first greedy multicover of the true field (LP bound)
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...errors import ParameterError
from ...numbers import parse_float, parse_int
from ...sensor import DETECTION_MARGIN_MAG
from ..steps.brightest_per_fov import brightest_per_fov
from ..steps.result import StepResult
from .equal_area import equal_area_selection
from .exact import exact_selection
from .greedy_cover import greedy_cover_selection
from .lattice import lattice_selection

__all__ = ["METHODS", "Method", "Option", "select", "parse_method_options"]


@dataclass(frozen=True)
class Option:
    """One option of a method: its type (float, int or a tuple of choices), default, help and bounds."""

    name: str
    kind: object
    default: object
    help: str
    lo: float | None = None
    hi: float | None = None

    def parse(self, text, method):
        where = f"--method-option {self.name}={text}"
        if isinstance(self.kind, tuple):
            if text not in self.kind:
                raise ParameterError(f"{where}: {self.name} of {method} is one of {', '.join(self.kind)}")
            return text
        try:
            value = parse_int(text) if self.kind is int else parse_float(text) if self.kind is float else self.kind(text)
        except ValueError:
            raise ParameterError(f"{where}: {self.name} of {method} must be a {self.kind.__name__}") from None
        return self.check(value, where, method)

    def check(self, value, where, method):
        if isinstance(self.kind, tuple):
            if value not in self.kind:
                raise ParameterError(f"{where}: {self.name} of {method} is one of {', '.join(self.kind)}")
            return value
        if not isinstance(value, (int, float)) or isinstance(value, bool) or not math.isfinite(value) or \
                (self.lo is not None and value < self.lo) or (self.hi is not None and value > self.hi):
            raise ParameterError(f"{where}: {self.name} of {method} = {value!r} is out of range "
                                 f"[{self.lo}, {self.hi}]")
        return self.kind(value)


@dataclass(frozen=True)
class Method:
    name: str
    run: object  # callable(base, sensor, ra_deg, dec_deg, progress, **options) -> StepResult
    options: tuple
    summary: str
    takes_pool: bool = False  # can draw on a deeper pool (--pool-mag) where a field falls short
    takes_source: bool = False  # reads the full source catalog (the stars a sensor detects)
    takes_memo: bool = False  # shares a search's work between its tries (screening.memo.ScreenMemo)


def _mc(base, sensor, ra, dec, progress, pool=None):
    return brightest_per_fov(base, sensor, ra, dec, progress=progress, pool=pool)


def _magnitude(base, sensor, ra, dec, progress):
    return StepResult("magnitude", base, {"input": len(base), "kept": len(base)})


def _exact(base, sensor, ra, dec, progress, pool=None):
    return exact_selection(base, sensor, progress=progress, pool=pool)


def _lattice(base, sensor, ra, dec, progress, **opts):
    return lattice_selection(base, sensor, **opts)


def _equal_area(base, sensor, ra, dec, progress, **opts):
    return equal_area_selection(base, sensor, **opts)


def _greedy_cover(base, sensor, ra, dec, progress, pool=None, source=None, memo=None, **opts):
    return greedy_cover_selection(base, sensor, progress=progress, pool=pool, source=source, memo=memo, **opts)


METHODS = {m.name: m for m in (
    Method("magnitude", _magnitude, (), "the base catalog (limit and close pairs only)"),
    Method("mc", _mc, (), "N_B brightest per circumscribed field over --samples random boresights (the paper's)",
           takes_pool=True),
    Method("exact", _exact, (), "the limit of mc as the samples grow, without sampling", takes_pool=True),
    Method("lattice", _lattice, (
        Option("spacing_deg", float, None, "spacing of the lattice of field centres, deg (default: field / 4)",
               0.05, 30.0),), "N_B brightest per field on a Fibonacci lattice of centres"),
    Method("equal-area", _equal_area, (
        Option("nside", int, None, "HEALPix nside (default: cells about half the field across)", 1, 1024),
        Option("per_cell", int, None, "stars kept per cell (default: N_B per field on average)", 1, 10000)),
        "the n brightest per HEALPix cell (needs healpy)"),
    Method("greedy-cover", _greedy_cover, (
        Option("min_stars", int, None, "stars every covered field needs (default: --min-stars)", 1, 1000),
        Option("shape", ("rectangle", "inscribed"), "rectangle", "fields to cover: the true field at the grid's "
               "rolls, or the inscribed circle"),
        Option("tolerance_deg", float, 2.0, "spacing of the boresight grid, deg", 0.1, 30.0),
        Option("roll_step_deg", float, 15.0, "roll step of the grid, deg", 0.5, 90.0),
        Option("objective", ("field", "detections"), "field", "what a field needs: min_stars catalog stars "
               "anywhere in it, or among its `detections` brightest detectable stars of the source catalog"),
        Option("detections", int, 10, "brightest detections a matcher looks at (objective=detections)", 1, 1000),
        Option("detect_mag", float, None, f"faintest V detected (objective=detections; default: mag limit + {DETECTION_MARGIN_MAG:g})",
               -2.0, 30.0),
        Option("certified_min", int, None, "then add stars until the certificate proves this many in the "
               "true field at every attitude", 1, 1000),
        Option("lower_bound", ("lp", "none"), "lp", "the lower bound on the cover's size in the record: the LP's "
               "(its dual past 4,000 fields), or none")),
        "brightest-first greedy multicover of a grid of fields, with its LP lower bound",
        takes_pool=True, takes_source=True, takes_memo=True),
)}


def parse_method_options(method, items):
    """``['min_stars=5', 'shape=inscribed']`` -> {'min_stars': 5, 'shape': 'inscribed'} for ``method``."""
    m = _method(method)
    known = {o.name: o for o in m.options}
    out = {}
    for item in items or ():
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise ParameterError(f"--method-option {item!r} is not KEY=VALUE")
        if key not in known:
            names = ", ".join(known) or "none"
            raise ParameterError(f"--method-option {item!r}: {method} has no option {key!r} (its options: {names})")
        out[key] = known[key].parse(value, method)
    return out


def _method(name):
    try:
        return METHODS[name]
    except (KeyError, TypeError):
        raise ParameterError(f"method = {name!r} is not one of {', '.join(METHODS)}") from None


def select(method, base, sensor, ra_deg=None, dec_deg=None, progress=None, pool=None, source=None, memo=None,
           **options):
    """Step 3 by ``method`` on the base catalog; ``ra_deg``/``dec_deg`` are mc's boresights.

    ``options`` are the method's (:data:`METHODS`); unknown or out-of-range
    ones raise :class:`ParameterError`. ``pool`` (bool per star of ``base``)
    marks a deeper pool the method draws on only where a field falls short
    (mc, exact and greedy-cover); ``source`` is the full catalog a sensor
    sees, for greedy-cover's detections objective; ``memo`` a search's shared work (methods that take it).
    """
    m = _method(method)
    extra = {}
    if pool is not None and np.any(pool):
        if not m.takes_pool:
            takers = ", ".join(k for k, v in METHODS.items() if v.takes_pool)
            raise ParameterError(f"method {method} cannot draw on a deeper pool (--pool-mag): use one of {takers}")
        extra["pool"] = np.asarray(pool, bool)
    if m.takes_source:
        extra["source"] = source
    if m.takes_memo and memo is not None:
        extra["memo"] = memo
    known = {o.name: o for o in m.options}
    for key, value in options.items():
        if key not in known:
            raise ParameterError(f"method {method} has no option {key!r} (its options: {', '.join(known) or 'none'})")
        if value is not None:
            known[key].check(value, f"option {key}", method)
    return m.run(base, sensor, ra_deg, dec_deg, progress, **extra, **options)
