"""The built-in matcher's options, checked, and what follows from them: the noise ladder's rungs, the focal
passes and their bands, and the C core's ss_lis_params; the constants the core exports beside them.

Light on purpose (numpy and the core alone): what a solve of pixels needs to set up its search, without the
matcher's Python search (:mod:`starsieve.identify.matcher` re-exports every name here)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import _core
from ..errors import ParameterError, StarsieveError
from ..numbers import NotANumber, parse_float

__all__ = ["SOLVER_NAMES", "MATCHER_DEFAULTS", "MIN_MATCH_STARS", "Rung", "noise_ladder", "focal_passes", "focal_bands",
           "matcher_options", "lis_params", "radec_roll", "parse_solver_options"]


#: The solvers a solve can run (identify/solvers.py's SOLVERS, by name): the built-in matcher, and two that
#: teams fly or test.
SOLVER_NAMES = ("builtin", "tetra3rs", "cedar")

#: The built-in matcher's options and their defaults, for both engines (the C core's ss_lis_defaults gives
#: the same numbers: tests/test_identify.py checks it).
MATCHER_DEFAULTS = {"centroid_noise_px": 0.3, "noise_steps": 3, "tolerance_px": None, "focal_tolerance": (0.001, 0.01),
                    "match_radius_px": None, "rms_limit_px": None, "pattern_stars": 10, "deep_pattern_stars": 16,
                    "max_triads": 200, "max_pyramids": 100, "max_false_probability": 1e-7}


MIN_MATCH_STARS = 4  # the stars of a pyramid: a frame of fewer is never solved
PATTERN_COMBOS = 5  # a pattern pass looks at most this many times max_triads combinations of four centroids

#: Each rung of the noise ladder assumes this many times the noise of the one before (SS_LIS_NOISE_STEP).
NOISE_STEP = _core.LIS_NOISE_STEP
MAX_NOISE_STEPS = _core.LIS_MAX_NOISE_STEPS  # SS_LIS_MAX_NOISE_STEPS
MAX_FOCAL_TOLERANCE = _core.LIS_MAX_FOCAL_TOLERANCE  # a field of 90 deg known to 50% (camera.focal_range)
MAX_CENTROIDS = _core.LIS_MAX_CENTROIDS  # SS_LIS_MAX_CENTROIDS: the brightest a frame's search takes


@dataclass(frozen=True)
class Rung:
    """One rung of the noise ladder: the assumed centroid noise and the tolerances that follow from it
    (pixels), those the caller gave kept as given."""
    sigma: float
    tolerance_px: float
    match_radius_px: float
    rms_limit_px: float

    @classmethod
    def of(cls, options, k):
        sigma = float(options["centroid_noise_px"]) * NOISE_STEP ** k
        return cls(sigma, options["tolerance_px"] or max(1.5, 4.0 * sigma),
                   options["match_radius_px"] or max(3.0, 8.0 * sigma), options["rms_limit_px"] or max(1.0, 2.5 * sigma))


def noise_ladder(options):
    """The rungs a frame is searched at, in order (``noise_steps`` of them), checked."""
    steps = options["noise_steps"]
    if not isinstance(steps, (int, np.integer)) or not 1 <= steps <= MAX_NOISE_STEPS:
        raise ParameterError(f"noise_steps = {steps!r} is out of range [1, {MAX_NOISE_STEPS}]")
    return tuple(Rung.of(options, k) for k in range(int(steps)))


def widest_match_radius_px(centroid_noise_px=MATCHER_DEFAULTS["centroid_noise_px"]):
    """How far from its projected star the matcher's noisiest rung takes a centroid, pixels: two catalog stars
    more than twice this apart can never both claim one centroid."""
    return noise_ladder(matcher_options({"centroid_noise_px": float(centroid_noise_px)}))[-1].match_radius_px


def focal_passes(options):
    """The focal tolerances of the passes, checked: one or two, each in [0, MAX_FOCAL_TOLERANCE]."""
    passes = tuple(np.atleast_1d(options["focal_tolerance"]).astype(float).tolist())
    if not 1 <= len(passes) <= 2 or not all(0.0 <= t <= MAX_FOCAL_TOLERANCE for t in passes):
        raise ParameterError(f"focal_tolerance = {options['focal_tolerance']!r}: one or two passes, each in "
                             f"[0, {MAX_FOCAL_TOLERANCE:g}]")
    return passes


BAND_TOLERANCE = _core.LIS_BAND_TOLERANCE  # SS_LIS_BAND_TOLERANCE: a pass wider than this is searched in bands


def focal_bands(focal_px, focal_tolerance):
    """The bands a pass of ``focal_tolerance`` about ``focal_px`` is searched in, in order: (centre focal
    length, tolerance) each, the fewest of one ratio, each at most BAND_TOLERANCE wide, tiling the pass;
    the middle first, then outward, the shorter focal length first of two (ss_lis_band: the same numbers)."""
    t = float(focal_tolerance)
    if t <= BAND_TOLERANCE:
        return [(float(focal_px), t)]
    total = math.log((1.0 + t) / (1.0 - t))
    bands = int(math.ceil(total / math.log((1.0 + BAND_TOLERANCE) / (1.0 - BAND_TOLERANCE)) - 1e-9))
    ratio = math.exp(total / bands)
    tb = (ratio - 1.0) / (ratio + 1.0)
    lo = (bands - 1) // 2
    out = []
    for b in range(bands):
        if bands % 2:
            idx = lo - (b + 1) // 2 if b % 2 else lo + b // 2
        else:
            idx = lo + (b + 1) // 2 if b % 2 else lo - b // 2
        out.append((focal_px * (1.0 - t) * math.pow(ratio, idx) / (1.0 - tb), tb))
    return out


MAX_PATTERN_STARS = _core.LIS_MAX_PATTERN  # SS_LIS_MAX_PATTERN: the most centroids a pass draws its patterns from
MAX_WORK = 1_000_000  # triads or pyramids a pass may spend at most


def matcher_options(options):
    """``options`` over :data:`MATCHER_DEFAULTS`, each checked against the range both engines take (the C core's
    ss_identify_lis refuses the same); a key it does not know raises TypeError (as a keyword would)."""
    unknown = sorted(set(options) - set(MATCHER_DEFAULTS))
    if unknown:
        raise TypeError(f"unexpected option {unknown[0]!r}")
    o = {**MATCHER_DEFAULTS, **options}

    def whole(name, lo, hi):
        v = o[name]
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not lo <= v <= hi:
            raise ParameterError(f"{name} = {v!r} is not a whole number in [{lo}, {hi}]")

    def number(name, lo, hi, lo_open=False, optional=False):
        v = o[name]
        if optional and v is None:
            return
        ok = isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool) and math.isfinite(v) \
            and (v > lo if lo_open else v >= lo) and v <= hi
        if not ok:
            raise ParameterError(f"{name} = {v!r} is out of range {'(' if lo_open else '['}{lo:g}, {hi:g}]")

    whole("pattern_stars", 3, MAX_PATTERN_STARS)
    whole("deep_pattern_stars", 0, MAX_PATTERN_STARS)
    whole("max_triads", 1, MAX_WORK)
    whole("max_pyramids", 1, MAX_WORK)
    number("centroid_noise_px", 0.0, 50.0)
    number("max_false_probability", 0.0, 1.0, lo_open=True)
    for name in ("tolerance_px", "match_radius_px", "rms_limit_px"):
        number(name, 0.0, 1e4, lo_open=True, optional=True)
    return o


def lis_params(options):
    """The C core's ss_lis_params of the matcher's ``options``, by name (the camera it searches is given beside
    it: :meth:`~starsieve.camera.Camera.core` of the pinhole)."""
    o = matcher_options(options)
    return _core.lis_params(centroid_noise_px=float(o["centroid_noise_px"]),
                            noise_steps=int(o["noise_steps"]), tolerance_px=float(o["tolerance_px"] or 0.0),
                            match_radius_px=float(o["match_radius_px"] or 0.0),
                            rms_limit_px=float(o["rms_limit_px"] or 0.0), focal_tolerance=focal_passes(o),
                            pattern_stars=int(o["pattern_stars"]), deep_pattern_stars=int(o["deep_pattern_stars"]),
                            max_triads=int(o["max_triads"]), max_pyramids=int(o["max_pyramids"]),
                            max_false_probability=float(o["max_false_probability"]))


def radec_roll(R):
    """(ra_deg, dec_deg, roll_deg) of one ICRS-to-camera rotation (a 3 x 3 array or 9 numbers), in scalar
    arithmetic: :func:`~starsieve.identify.attitude.boresight_roll`'s formulas, without numpy's per-call
    overhead (the binding's time is the user's)."""
    r = R.ravel().tolist() if hasattr(R, "ravel") else list(R)
    bx, by, bz, yx, yy, yz = r[6], r[7], r[8], r[3], r[4], r[5]
    ra = math.degrees(math.atan2(by, bx)) % 360.0
    dec = math.degrees(math.asin(max(-1.0, min(1.0, bz))))
    a = math.radians(ra)
    ex, ey = -math.sin(a), math.cos(a)  # east, z 0
    nx, ny, nz = by * 0.0 - bz * ey, bz * ex - bx * 0.0, bx * ey - by * ex  # north = b x east
    roll = math.degrees(math.atan2(yx * ex + yy * ey, yx * nx + yy * ny + yz * nz)) % 360.0
    return ra, dec, roll


def parse_solver_options(items, running=None):
    """``['tetra3rs.match_threshold=1e-7', 'builtin.pattern_stars=14']`` -> {solver: {key: number}}; an option
    for a solver the command does not run (``running``: names) is refused, not ignored."""
    out = {}
    for item in items or ():
        key, sep, value = item.partition("=")
        solver, dot, name = key.partition(".")
        if not sep or not dot or not name:
            raise StarsieveError(f"--solver-option {item!r} is not SOLVER.KEY=VALUE (e.g. tetra3rs.match_threshold=1e-7)")
        if solver not in SOLVER_NAMES:
            raise StarsieveError(f"--solver-option {item!r}: {solver!r} is not one of {', '.join(SOLVER_NAMES)}")
        if running is not None and solver not in running:
            raise StarsieveError(f"--solver-option {item!r}: this command runs {', '.join(running)}, not {solver}")
        try:
            number = parse_float(value)
        except NotANumber as exc:
            raise StarsieveError(f"--solver-option {item!r}: {exc}") from None
        out.setdefault(solver, {})[name] = int(number) if number == int(number) and "." not in value and \
            "e" not in value.lower() else number
        if solver == "builtin" and name in MATCHER_DEFAULTS:  # its range checked now, before any work
            try:
                matcher_options({name: out[solver][name]})
            except StarsieveError as exc:
                raise StarsieveError(f"--solver-option {item!r}: {exc}") from None
    return out
