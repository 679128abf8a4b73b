"""Pixels to attitude in one call of the C core: what flight software runs (ss_solve_pixels), behind a small
Python face.

:class:`PixelSolver` holds, built once, the catalog's flight image, the camera, the finder's and the search's
parameters (the core's structs, set by name) and the work buffer; :meth:`PixelSolver.solve` hands a frame's
pixels (uint8, uint16 or float64) to the core, which finds the stars (ss_find.c), takes them through the
camera's principal point and lens to its pinhole, identifies them (ss_lis.c) and, if asked, fits the frame's
focal length and distortion (ss_refit.c). The Python around the call does no more than unpack the answer.
"""

from __future__ import annotations

import dataclasses
import threading
import time

import numpy as np

from .. import _core
from ..errors import StarsieveError
from ..identify.distortion import DISTORTION_TERMS, fit_record
from ..identify.options import MATCHER_DEFAULTS, MAX_CENTROIDS, lis_params, matcher_options, noise_ladder, radec_roll
from .stars import STAR_RECORD, StarFinder

__all__ = ["PixelSolver", "solve_image", "SECOND_LOOK_STARS", "SECOND_LOOK_SIGMA"]


class PixelSolver:
    """Frames of ``camera`` (a :class:`~starsieve.camera.Camera`) identified against ``catalog`` from their
    pixels by the C core; ``finder`` (a :class:`~starsieve.images.stars.StarFinder`: its settings),
    ``distortion`` (None, or 'k1' / 'k1k2': the frame's focal length and lens fitted about the image centre,
    after the camera's own), ``options`` the matcher's (:data:`~starsieve.identify.matcher.MATCHER_DEFAULTS`).
    ``verify``: the build's verification tier (a :class:`~starsieve.catalog.Catalog`, or None), attached to the
    core's image (ss_tier_attach). One frame at a time per solver (its work buffer is its own; one a thread runs
    them at once)."""

    def __init__(self, catalog, camera, finder=None, distortion=None, patterns=None, verify=None, **options):
        finder = finder or StarFinder()
        if distortion is not None and distortion not in DISTORTION_TERMS:
            raise StarsieveError(f"distortion = {distortion!r} is not one of {', '.join(DISTORTION_TERMS)}")
        try:
            o = matcher_options(options)
        except TypeError as exc:
            raise StarsieveError(f"solver builtin: {exc}; its options are {', '.join(MATCHER_DEFAULTS)}") from None
        pinhole = camera.pinhole()
        pinhole.check_search_range(noise_ladder(o)[-1].tolerance_px)
        if isinstance(catalog, _Flight):  # the flight image's parts, opened in place
            db = catalog
        else:
            from ..identify.solvers import CoreDatabase  # the Python-built database (not a flight image's)

            db = CoreDatabase.of(catalog, pinhole, o, patterns, verify)
        self.camera = camera
        self.flight_search = db.search if isinstance(db, _Flight) else None  # what a flight image holds
        self.image, self.patterns, self.tier, self.handle, self.record_id = \
            db.image, db.patterns, db.tier, db.handle, db.record_id
        self.database_bytes = db.size
        terms = -1 if distortion is None or distortion == "none" else DISTORTION_TERMS[distortion]
        self.params = _core.solve_params(camera=camera.core(), find=finder.core_params(), lis=lis_params(o),
                                         refit_terms=terms, refit_radius_px=max(3.0, 8.0 * float(o["centroid_noise_px"])))
        self.distortion = distortion if terms >= 0 else None
        self.work = np.empty(_core.solve_work_size(self.handle, self.params), np.int64)
        self.stars = np.empty(min(finder.max_stars, MAX_CENTROIDS), STAR_RECORD)
        self.record = np.empty(self.stars.size, np.int64)
        self._busy = threading.Lock()

    def solve(self, pixels):
        """One frame's pixels (height, width: the camera's detector): a dict as :meth:`Solver.solve
        <starsieve.identify.solvers.Solver.solve>` answers (solved, R, ids per star, matches, ra/dec/roll,
        focal_px, fit, seconds: the core call's), and ``stars``: the stars found (x, y raw pixels from the
        centre, flux, saturated), brightest first."""
        h, w = pixels.shape
        if (w, h) != (self.camera.width_px, self.camera.height_px):
            raise StarsieveError(f"a frame of {w} x {h} pixels, the camera's is {self.camera.width_px} x "
                                 f"{self.camera.height_px}")
        with self._busy:
            t0 = time.perf_counter()
            r = _core.solve_pixels(self.handle, self.params, pixels, self.stars, self.record, self.work)
            seconds = time.perf_counter() - t0
            n = r["stars"]
            rec = self.record[:n]
            ids = np.where(rec >= 0, self.record_id[np.maximum(rec, 0)], 0).astype(np.int64)
            st = self.stars[:n].copy()
        out = {"solved": r["solved"], "R": r["R"], "ids": ids, "matches": r["matches"], "seconds": seconds,
               "reason": "", "stars": st, "rejected": r["find"]["rejected"], "background": r["find"]["background"],
               "background_rms": r["find"]["background_rms"]}
        if not r["solved"]:
            out["reason"] = ("fewer than 4 stars found" if n < 4 else "no pyramid matched" if r["lis"]["matches"] == 0
                             else f"best solution's false-match bound {r['false_probability']:.1e} above limit")
            return out
        out["focal_px"] = r["focal_px"]
        out["ra_deg"], out["dec_deg"], out["roll_deg"] = radec_roll(r["R"])
        if self.distortion is not None:
            out["fit"] = fit_record(r["refit"], r["matches"], r["k1"], r["k2"], r["focal_px"])
        out["covariance"], out["noise_px"] = r["covariance"], r["noise_px"]
        return out

    @classmethod
    def of_flight(cls, data, width_px, height_px, finder=None, distortion=None, **options):
        """The solver of a flight image (``data``: its bytes, as ``build --fov-max`` writes flight.img and
        ``export --format flight`` does) for frames of ``width_px`` x ``height_px``: the image opened in place by
        the core (ss_flight_open checks every part), searched over its range of fields as the core's
        ss_flight_search says (the pinhole at the range's middle focal length, the tolerance that spans it), as
        flight software runs it. Nothing is built again: what the build wrote is what is searched."""
        from ..camera import Camera
        from ..identify.search import Search

        fl = _Flight.open(data, width_px)
        camera = Camera(width_px=width_px, height_px=height_px, focal_px=fl.search["focal_px"])
        plan = Search(camera, fl.search["focal_tolerance"])
        return cls(fl, camera, finder, distortion, **{**options, **plan.options})


@dataclasses.dataclass(frozen=True)
class _Flight:
    """A flight image opened in place: the core's handle on it, its records' catalog ids, its search."""
    handle: object
    record_id: np.ndarray
    search: dict
    size: int
    image: bytes | None = None
    patterns: object = None
    tier: bytes | None = None

    @classmethod
    def open(cls, data, width_px):
        try:
            handle = _core.flight_handle(data)
        except _core.CoreError as exc:
            raise StarsieveError(f"the flight image: {exc}") from None
        search = _core.flight_search(handle, int(width_px))
        ids = np.empty(search["stars"] + search["tier_stars"], np.int64)
        _core.handle_ids(handle, ids)
        return cls(handle, ids, search, int(search["size"]))


SECOND_LOOK_STARS, SECOND_LOOK_SIGMA = _core.SECOND_LOOK_STARS, _core.SECOND_LOOK_SIGMA  # ss_solve_pixels's


def _solve_found(solver, found):
    """A solver's answer for the stars found in one image (brightest first), with their pixels (x, y)."""
    r = solver.solve(found.x, found.y, found.mag)
    r["x"], r["y"] = found.x, found.y
    return r


def solve_image(solver, finder, image):
    """An image's answer from any :class:`~starsieve.identify.solvers.Solver` and ``finder``, as
    :meth:`PixelSolver.solve` gives it in one core call: a frame of fewer than SECOND_LOOK_STARS stars that
    solves nothing is looked at once more, its stars found at SECOND_LOOK_SIGMA times the threshold."""
    found = finder.find(image)
    r = _solve_found(solver, found)
    if r["solved"] or len(found.x) >= min(SECOND_LOOK_STARS, finder.max_stars):
        return r
    deeper = dataclasses.replace(finder, threshold_sigma=max(1.0, SECOND_LOOK_SIGMA * finder.threshold_sigma))
    return _solve_found(solver, deeper.find(image))
