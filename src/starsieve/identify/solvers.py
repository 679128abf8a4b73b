"""Solvers behind one API: the built-in pyramid matcher and the real solvers teams fly or test.

:data:`SOLVERS` maps a name to a backend: ``builtin`` (:mod:`.matcher`),
``tetra3rs`` (from PyPI: its database is generated from the catalog through
the GDR3 file :func:`~starsieve.io.export.formats.gdr3_bytes` writes) and
``cedar`` (cedar-solve's ``tetra3``, installed ``--no-deps``: its database is
generated from the hip_main.dat layout). Each answers
``Solver(catalog, camera, solver=...).solve(x, y, mag)`` with a dict: solved,
R (ICRS to camera), ra_deg, dec_deg, roll_deg, ids (per centroid, 0 where
unmatched), matches, seconds (wall time of the solve call), reason.
"""

from __future__ import annotations

import contextlib
import importlib.util
import inspect
import logging
import math
import os
import tempfile
import threading
import time
from dataclasses import dataclass

import numpy as np

from .. import _core
from ..camera import model as camera_model
from ..errors import StarsieveError
from ..io.export.image import decode_image, image_bytes, image_size
from ..onboard import MIN_STARS
from ..sensor import Sensor
from ..sky.mesh import auto_level
from .attitude import wahba_svd
from .patterns import PatternTable
from .distortion import DISTORTION_TERMS, fit_record, refine
from .uncertainty import attitude_covariance
from .options import SOLVER_NAMES, lis_params, parse_solver_options, radec_roll as _radec_roll
from .matcher import (MATCHER_DEFAULTS, MAX_CENTROIDS, MatchResult, PyramidMatcher, focal_passes,
                      matcher_options, noise_ladder, widest_radius_deg)

__all__ = ["SOLVERS", "Solver", "parse_solver_options"]


def _option_names(backend):
    """The keyword options a solver backend takes (the matcher's, for the built-in one)."""
    if backend is _Builtin:
        return list(MATCHER_DEFAULTS)
    skip = {"self", "catalog", "camera", "engine", "options"}
    return [p.name for p in inspect.signature(backend.__init__).parameters.values()
            if p.name not in skip and p.kind is not p.VAR_KEYWORD]


def _result(solved, R, ids, seconds, matches=0, reason="", focal_px=None):
    out = {"solved": bool(solved), "R": R, "ids": ids, "matches": int(matches), "seconds": float(seconds),
           "reason": reason}
    if solved and focal_px:
        out["focal_px"] = float(focal_px)
    if solved:
        out["ra_deg"], out["dec_deg"], out["roll_deg"] = _radec_roll(R)
    return out


def _with_uncertainty(out, lens, terms, xyz, x, y):
    """``out`` with the attitude's covariance (rad^2, camera axes; None where its matches fix none) and the noise
    its residuals infer, from its matched stars ``xyz`` and their pinhole centroids (:mod:`.uncertainty`)."""
    out["covariance"], out["noise_px"] = attitude_covariance(lens, out["R"], xyz, x, y, terms)
    return out


class _Builtin:
    """The built-in matcher: the C engine takes a frame's raw centroids through the camera's lens, searches
    and fits it in one core call (ss_solve_centroids); the Python reference searches the pinhole's centroids
    (the Solver takes them through the lens first) and fits in Python."""

    def __init__(self, catalog, camera, engine="python", distortion=None, patterns=None, verify=None, **options):
        if engine == "c":
            self.m = _CMatcher(catalog, camera, distortion, patterns, verify, **options)
            self.database_bytes = self.m.database_bytes
            return
        if engine != "python":
            raise StarsieveError(f"engine = {engine!r} is not 'python' or 'c'")
        pin = camera.pinhole()
        table = pattern_table(matcher_image(catalog, pin, options, True), pin, options) if patterns else None
        self.m = PyramidMatcher(catalog, pin, patterns=table, verify=verify, **options)
        # the flight database the C engine searches, whose pairs this one holds: its size without writing it
        self.database_bytes = image_size(len(catalog), auto_level(len(catalog), pin.radius_deg),
                                         (0.0, 2.0 * (pin.radius_deg if table else self.m.reach_deg)),
                                         self.m.pairs.entries) + \
            (table.core_bytes if table else 0) + \
            (image_size(len(verify), auto_level(len(verify), pin.radius_deg)) if verify is not None else 0)

    def solve(self, x, y, mag):
        r = self.m.solve(x, y, mag)
        out = _result(r.solved, r.R, r.ids, r.seconds, r.matches, r.reason, r.extra.get("focal_px"))
        if "rows" in r.extra:  # the stars by row, not id: a catalog may repeat an id (bigsky does)
            out["rows"] = r.extra["rows"]
        return out


def matcher_image(catalog, camera, options, patterns=False):
    """The built-in matcher's database: the version-2 image of the catalog for the camera (its pair section to
    the diagonal of the widest field the matcher's ``options`` search; with ``patterns``, whose search reads no
    pairs, to the camera's own). The C engine searches it; its size is the database size of both engines."""
    sensor = Sensor(fov_x_deg=camera.fov_x_deg, fov_y_deg=camera.fov_y_deg)
    reach = camera.radius_deg if patterns else widest_radius_deg(camera, max(focal_passes(matcher_options(options))))
    return image_bytes(catalog, sensor, auto_level(len(catalog), camera.radius_deg), pairs=(0.0, 2.0 * reach))


def tier_image(verify, camera):
    """The verification tier as the C core attaches it (ss_tier_attach): a version-1 image of ``verify``."""
    sensor = Sensor(fov_x_deg=camera.fov_x_deg, fov_y_deg=camera.fov_y_deg)
    return image_bytes(verify, sensor, auto_level(len(verify), camera.radius_deg))


def pattern_table(image, camera, options):
    """The pattern table of ``image``'s records for every field the options' widest pass searches on ``camera``
    (a pinhole): the scale-free search's database, the same for both engines."""
    t = max(focal_passes(matcher_options(options)))
    widest = camera_model.field_deg(camera.focal_px * (1.0 - t), camera.width_px)
    narrowest = camera_model.field_deg(camera.focal_px * (1.0 + t), camera.width_px)
    return PatternTable.of_image(image, narrowest, widest, camera.height_px / camera.width_px)


@dataclass(frozen=True)
class CoreDatabase:
    """What the C core searches, made once: the catalog's image (:func:`matcher_image`), its pattern table
    (or None), its verification tier's image (or None), the core's handle on them (the table and the tier
    attached) and the catalog id of each record (the tier's after the image's, as ss_image_star numbers them)."""
    image: bytes
    patterns: PatternTable | None
    tier: bytes | None
    handle: object
    record_id: np.ndarray

    @classmethod
    def of(cls, catalog, camera, options, patterns=False, verify=None):
        """The database of ``catalog`` on ``camera`` (a pinhole) for the matcher's ``options``; ``verify``: the
        tier's catalog (fewer than an image's MIN_STARS: none)."""
        image = matcher_image(catalog, camera, options, bool(patterns))
        table = pattern_table(image, camera, options) if patterns else None
        tier = tier_image(verify, camera) if verify is not None and len(verify) >= MIN_STARS else None
        ids = decode_image(image)[1]["id"]
        if tier is not None:
            ids = np.concatenate([ids, decode_image(tier)[1]["id"]])
        handle = _core.image_handle(image, None if table is None else table.core_table(),
                                    *(() if tier is None else (tier,)))
        return cls(image, table, tier, handle, ids)

    @property
    def size(self):
        """Its bytes: the image, the table as the core holds it, the tier."""
        return len(self.image) + (self.patterns.core_bytes if self.patterns else 0) + len(self.tier or b"")


class _CMatcher:
    """The C core on a version-2 image of the catalog (its pair section up to the camera's diagonal): a frame's
    raw centroids through the camera's lens, the search of :class:`~starsieve.identify.matcher.PyramidMatcher`
    and, with ``distortion``, the per-frame fit, in one call (ss_solve_centroids); tracking by
    ss_identify_track on the pinhole's centroids."""

    def __init__(self, catalog, camera, distortion=None, patterns=None, verify=None, **options):
        o = matcher_options(options)
        pin = camera.pinhole()
        pin.check_search_range(noise_ladder(o)[-1].tolerance_px)
        self.camera = camera
        db = CoreDatabase.of(catalog, pin, o, patterns, verify)
        self.image, self.patterns, self.tier, self.handle, self.record_id = \
            db.image, db.patterns, db.tier, db.handle, db.record_id
        self.database_bytes = db.size
        self.params = lis_params(o)
        self.pinhole = pin.core()  # the camera tracking searches: the centroids come through the lens first
        terms = -1 if distortion is None else DISTORTION_TERMS[distortion]
        self.solve_params = _core.solve_params(camera=camera.core(), find=_core.find_params(), lis=self.params,
                                               refit_terms=terms,
                                               refit_radius_px=max(3.0, 8.0 * float(o["centroid_noise_px"])))
        self.fits = distortion is not None
        self.work = np.empty(max(_core.lis_work_size(self.handle, self.pinhole, self.params),
                                 _core.solve_work_size(self.handle, self.solve_params)), np.int64)
        self.rec = np.empty(MAX_CENTROIDS, np.int64)  # the core's bound on centroids: the brightest MAX_CENTROIDS
        self._core = _core
        # the core keeps its state in self.work and releases the GIL: one frame at a time per matcher
        # (a matcher for each thread runs them at once)
        self._busy = threading.Lock()

    def _frame(self, x, y, mag):
        """(x, y, order, n): the centroids brightest first as the core takes them (``order`` None if they
        were already), and how many the core takes (the brightest MAX_CENTROIDS)."""
        order = None
        if mag is not None and x.size > 1:
            if not (mag[1:] >= mag[:-1]).all():
                order = np.argsort(mag, kind="stable")
                x, y = x[order], y[order]
        n = min(x.size, MAX_CENTROIDS)
        if n < x.size or not (x.flags.c_contiguous and y.flags.c_contiguous):
            x, y = np.ascontiguousarray(x[:n]), np.ascontiguousarray(y[:n])
        return x, y, order, n

    def _ids(self, rec, size, order):
        """Catalog ids by centroid in the caller's order, 0 where the core matched nothing."""
        ids = np.zeros(size, np.int64)
        hit = np.flatnonzero(rec >= 0)
        ids[hit] = self.record_id[rec[hit]]
        if order is None:
            return ids
        back = np.empty_like(ids)
        back[order] = ids
        return back

    def solve(self, x, y, mag=None):
        """One frame's raw centroids (any order, ``mag`` None: brightest first) to the Solver's answer, all but
        the dict in one binding call (the frame's checks, its order, the ids, the angles); ``seconds`` is the
        core's time alone (as tetra3rs's solve_time_ms is its own)."""
        try:
            with self._busy:
                frame = self._core.solve_frame(self.handle, self.solve_params, x, y, mag, self.work)
        except ValueError as e:
            raise StarsieveError(str(e)) from None
        r, ids = frame["result"], frame["ids"]
        if r is None:
            return {"solved": False, "R": None, "ids": ids, "matches": 0, "seconds": 0.0,
                    "reason": "fewer than 3 centroids"}
        if not r["solved"]:
            reason = "no pyramid matched" if r["lis"]["matches"] == 0 else \
                f"best solution's false-match bound {r['false_probability']:.1e} above limit"
            return {"solved": False, "R": None, "ids": ids, "matches": r["lis"]["matches"],
                    "seconds": frame["seconds"], "reason": reason}
        out = {"solved": True, "R": r["R"], "ids": ids, "matches": r["matches"], "seconds": frame["seconds"],
               "reason": "", "focal_px": r["focal_px"], "ra_deg": frame["ra_deg"], "dec_deg": frame["dec_deg"],
               "roll_deg": frame["roll_deg"]}
        if self.fits:
            out["fit"] = fit_record(r["refit"], r["matches"], r["k1"], r["k2"], r["focal_px"])
        out["covariance"], out["noise_px"] = r["covariance"], r["noise_px"]
        return out

    def track(self, x, y, mag, R_prior, sigma_deg):
        """Tracking (see :meth:`Solver.track`) of pinhole centroids; ``seconds`` is taken in the binding around
        the C call: tracking has no rival whose binding it should share."""
        prior = tuple(float(v) for v in np.asarray(R_prior, float).ravel())
        if len(prior) != 9 or not all(math.isfinite(v) for v in prior):
            raise StarsieveError("R_prior must be a finite 3 x 3 rotation")
        size = x.size
        x, y, order, n = self._frame(x, y, mag)
        with self._busy:
            rec = self.rec[:n]
            r = self._core.identify_track(self.handle, self.pinhole, self.params, prior, float(sigma_deg), x, y, rec,
                                          self.work)
            ids = self._ids(rec, size, order)
        return MatchResult(r["solved"], r["R"], ids, r["matches"], r["false_probability"], r["triads"], r["seconds"],
                           "" if r["solved"] else "tracking and lost-in-space found no solution",
                           {"lost_in_space": r["lost_in_space"]})


class _Tetra3rs:
    """tetra3rs: a database generated from the catalog's GDR3 file, solved from centroids (``fov_max_error_deg``:
    how far from the camera's field it may look, tetra3rs's own margin; None: its default)."""

    def __init__(self, catalog, camera, max_patterns_checked=100_000, match_radius=0.01, match_threshold=1e-5,
                 fov_max_error_deg=None, **options):
        import tetra3rs

        self.camera = camera
        self.fov_max_error_deg = fov_max_error_deg
        self.max_patterns = max_patterns_checked
        self.match_radius = match_radius
        self.match_threshold = match_threshold
        from ..io.export.formats import gdr3_bytes  # written for this solver alone

        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "catalog.bin")
            with open(path, "wb") as f:
                f.write(gdr3_bytes(catalog))
            self.db = tetra3rs.SolverDatabase.generate_from_gaia(
                catalog_path=path, max_fov_deg=camera.fov_x_deg, epoch_proper_motion_year=None,
                star_max_magnitude=float(np.max(catalog.sensor_mag)) + 0.01, **options)
            self.db.save_to_file(os.path.join(tmp, "db.bin"))
            self.database_bytes = os.path.getsize(os.path.join(tmp, "db.bin"))

    def solve(self, x, y, mag):
        ids = np.zeros(len(x), np.int64)
        cen = np.column_stack([x, y, 10.0 ** (-0.4 * np.asarray(mag, float))])
        t = time.perf_counter()
        r = self.db.solve_from_centroids(cen, fov_estimate_deg=self.camera.fov_x_deg,
                                         image_width=self.camera.width_px, image_height=self.camera.height_px,
                                         solve_timeout_ms=None, max_patterns_checked=self.max_patterns,
                                         match_radius=self.match_radius, match_threshold=self.match_threshold,
                                         fov_max_error_deg=self.fov_max_error_deg)
        seconds = time.perf_counter() - t
        if not r:
            return _result(False, None, ids, seconds, reason=str(getattr(r, "status", "no match")))
        ids[np.asarray(r.matched_centroids, np.int64)] = np.asarray(r.matched_catalog_ids, np.int64)
        focal = camera_model.focal_px(float(r.fov_deg), self.camera.width_px)
        return _result(True, np.asarray(r.rotation_matrix_icrs_to_camera, float), ids, seconds, r.num_matches,
                       focal_px=focal)


@contextlib.contextmanager
def _numpy_math():
    """cedar-solve 0.5.1 calls ``np.math.factorial``; numpy 2 removed ``np.math``. Lend numpy the math
    module for the duration of one call, and take it back."""
    if hasattr(np, "math"):
        yield
        return
    np.math = math
    try:
        yield
    finally:
        del np.math


class _Cedar:
    """cedar-solve (tetra3): a database generated from the catalog in hip_main.dat layout.

    cedar-solve reports RA, Dec and its own roll; the attitude here is fitted
    (SVD) to the matches it returns, in this package's camera model."""

    def __init__(self, catalog, camera, **options):
        import tetra3

        self.camera = camera
        self.xyz = {int(i): v for i, v in zip(catalog.id, catalog.unit_vectors())}
        from ..io.export.formats import hip_main_bytes  # written for this solver alone

        with tempfile.TemporaryDirectory() as tmp:
            path = os.path.join(tmp, "hip_main.dat")
            with open(path, "wb") as f:
                f.write(hip_main_bytes(catalog))
            self.t3 = tetra3.Tetra3(load_database=None)
            for h in [self.t3._logger, *self.t3._logger.handlers]:  # its progress lines are not ours to print
                h.setLevel(logging.ERROR)
            self.t3.generate_database(max_fov=camera.fov_x_deg, star_catalog=path, epoch_proper_motion=None,
                                      save_as=os.path.join(tmp, "db"), **options)
            self.t3.load_database(os.path.join(tmp, "db.npz"))
            self.database_bytes = os.path.getsize(os.path.join(tmp, "db.npz"))

    def solve(self, x, y, mag):
        ids = np.zeros(len(x), np.int64)
        x, y = np.asarray(x, float), np.asarray(y, float)
        # cedar takes (y, x) from the top-left corner, brightest first
        order = np.argsort(np.asarray(mag, float), kind="stable")
        yx = np.column_stack([y[order] + self.camera.height_px / 2.0, x[order] + self.camera.width_px / 2.0])
        with _numpy_math():
            t = time.perf_counter()
            r = self.t3.solve_from_centroids(yx, (self.camera.height_px, self.camera.width_px),
                                             fov_estimate=self.camera.fov_x_deg, return_matches=True)
            seconds = time.perf_counter() - t
        if r.get("RA") is None:
            return _result(False, None, ids, seconds, reason=str(r.get("status", "no match")))
        got = np.asarray(r["matched_centroids"], float).reshape(-1, 2)
        rows = []
        for (yy, xx), cid in zip(got, r["matched_catID"]):
            k = int(np.argmin((yx[:, 0] - yy) ** 2 + (yx[:, 1] - xx) ** 2))
            rows.append(int(order[k]))
            ids[order[k]] = int(cid)
        body = self.camera.directions(x[rows], y[rows])
        ref = np.array([self.xyz[int(i)] for i in ids[rows]])
        return _result(True, wahba_svd(body, ref), ids, seconds, len(rows))


def _centroids(x_px, y_px, mag):
    """A frame's centroids as float arrays (``mag`` None: brightest first, in the given order), checked."""
    x = np.asarray(x_px, dtype=np.float64)
    y = np.asarray(y_px, dtype=np.float64)
    m = np.arange(x.size, dtype=np.float64) if mag is None else np.asarray(mag, dtype=np.float64)
    if not (x.shape == y.shape == m.shape) or x.ndim != 1:
        raise StarsieveError("x, y and mag must be 1-D arrays of one length")
    if not (np.isfinite(x).all() and np.isfinite(y).all() and np.isfinite(m).all()):
        raise StarsieveError("centroids must be finite numbers")
    return x, y, m


@dataclass(frozen=True)
class SolverKind:
    name: str
    backend: object
    module: str | None  # the optional library it needs
    install: str


SOLVERS = {s.name: s for s in (
    SolverKind("builtin", _Builtin, None, ""),
    SolverKind("tetra3rs", _Tetra3rs, "tetra3rs", "pip install tetra3rs"),
    SolverKind("cedar", _Cedar, "tetra3", "pip install --no-deps cedar-solve (it pins Pillow<9, which Python 3.11 "
                                          "has no wheel for)"),
)}
assert tuple(SOLVERS) == SOLVER_NAMES


class Solver:
    """Lost-in-space identification of centroids against a navigation catalog.

    ``catalog``: the navigation :class:`~starsieve.catalog.Catalog` at the
    frames' epoch; ``camera``: the :class:`~starsieve.camera.Camera` the
    centroids are measured with (every solver is given them through its lens,
    :meth:`~starsieve.camera.Camera.to_pinhole`, and searches its pinhole);
    ``solver``: a name of :data:`SOLVERS`; ``engine``: the built-in
    matcher's ``'python'`` (the reference) or ``'c'`` (the C core's
    ``ss_identify_lis`` on a version-2 image, the same search); ``options``
    go to the backend. ``distortion`` (``'k1'`` or ``'k1k2'``): each solved
    frame's focal length, radial distortion and attitude are then fitted to
    every centroid they match (:func:`~starsieve.identify.distortion.refine`),
    the same for every solver. ``verify``: the build's verification tier (a
    :class:`~starsieve.catalog.Catalog` of the stars the camera sees that
    ``catalog`` lacks; the built-in matcher's alone, fewer than 4 stars are
    none), against which every attitude is confirmed and fitted. Raises
    :class:`StarsieveError` for an unknown solver or one not installed.
    """

    def __init__(self, catalog, camera, solver="builtin", engine="python", distortion=None, verify=None,
                 **options):
        kind = SOLVERS.get(solver)
        if kind is None:
            raise StarsieveError(f"solver = {solver!r} is not one of {', '.join(SOLVERS)}")
        if engine not in ("python", "c"):
            raise StarsieveError(f"engine = {engine!r} is not 'python' or 'c'")
        if engine != "python" and solver != "builtin":
            raise StarsieveError(f"engine = {engine!r}: only the built-in matcher has a C engine, not {solver}")
        if verify is not None and len(verify) < MIN_STARS:
            verify = None  # fewer than an image holds: no tier, in both engines
        if verify is not None and solver != "builtin":
            raise StarsieveError(f"solver {solver} confirms against its own database: a verification tier is "
                                 "the built-in matcher's")
        if solver == "builtin":
            options["engine"] = engine
            options["verify"] = verify
            if engine == "c":
                options["distortion"] = distortion
        if kind.module and importlib.util.find_spec(kind.module) is None:
            raise StarsieveError(f"solver {solver} is not installed: {kind.install}")
        if len(catalog) < 4:
            raise StarsieveError(f"the navigation catalog has {len(catalog)} stars; solver {solver} needs at least 4")
        if distortion is not None and distortion not in DISTORTION_TERMS:
            raise StarsieveError(f"distortion = {distortion!r} is not one of {', '.join(DISTORTION_TERMS)}")
        self.name, self.camera, self.distortion = solver, camera, distortion
        pinhole = camera.pinhole()
        self._in_core = solver == "builtin" and engine == "c"  # the lens, the fit and the uncertainty in the core
        if not self._in_core:
            # the stars a solution is matched to (the tier's too, as the core's): the fit's and the uncertainty's
            self._xyz = catalog.unit_vectors() if verify is None else \
                np.concatenate([catalog.unit_vectors(), verify.unit_vectors()])
            self._ids = np.asarray(catalog.id if verify is None else np.concatenate([catalog.id, verify.id]),
                                   np.int64)
            self._row = {int(i): k for k, i in enumerate(self._ids.tolist())}
            self._match_px = max(3.0, 8.0 * float(options.get("centroid_noise_px",
                                                              MATCHER_DEFAULTS["centroid_noise_px"])))
            # whether a solution's focal length is its own (a field not told exactly, or a solver that fits it)
            self._focal_fitted = solver != "builtin" or max(focal_passes(matcher_options(
                {k: v for k, v in options.items() if k in MATCHER_DEFAULTS}))) > 0.0
        t = time.perf_counter()
        try:
            self.backend = kind.backend(catalog, camera if solver == "builtin" else pinhole, **options)
        except TypeError:  # an option the backend does not take
            known = _option_names(kind.backend)
            bad = sorted(set(options) - set(known) - {"engine", "distortion", "verify"})
            raise StarsieveError(f"solver {solver}: no option {', '.join(bad) or '?'}; its options are "
                                 f"{', '.join(known)}") from None
        self.build_seconds = time.perf_counter() - t
        self.database_bytes = int(self.backend.database_bytes)

    def solve(self, x_px, y_px, mag=None):
        """One frame: pixel centroids (origin at the centre, x right, y down), ``mag`` (brightest first
        if None)."""
        if self._in_core:  # one core call: the checks, the lens, the search and the fit
            return self.backend.m.solve(x_px, y_px, mag)
        x, y, m = _centroids(x_px, y_px, mag)
        if x.size < 3:
            return _result(False, None, np.zeros(x.size, np.int64), 0.0, reason="fewer than 3 centroids")
        if not self.camera.is_pinhole:
            x, y = self.camera.to_pinhole(x, y)
        out = self.backend.solve(x, y, m)
        rows = out.pop("rows", None)
        if not out["solved"]:
            return out
        f0 = out.get("focal_px") or self.camera.focal_px
        hit = np.flatnonzero(out["ids"] > 0)
        star = rows[hit] if rows is not None else \
            np.array([self._row.get(int(i), -1) for i in out["ids"][hit]], np.int64)
        hit, star = hit[star >= 0], star[star >= 0]  # an outside solver's id the catalog lacks: no star to weigh
        pin = self.camera.pinhole()
        if self.distortion is None:
            terms = 0 if self._focal_fitted and "focal_px" in out else -1
            return _with_uncertainty(out, pin.replace(focal_px=f0), terms, self._xyz[star], x[hit], y[hit])
        fit = refine(x, y, self._xyz, out["R"], f0, hit, star, pin, self.distortion, self._match_px)
        ids = np.zeros(x.size, np.int64)
        ids[fit.centroid] = self._ids[fit.star]
        refined = _result(True, fit.R, ids, out["seconds"], fit.centroid.size, focal_px=fit.focal_px)
        refined["fit"] = fit.record()
        lens = pin.replace(focal_px=fit.focal_px, k1=fit.k1, k2=fit.k2)
        return _with_uncertainty(refined, lens, fit.order, self._xyz[fit.star], x[fit.centroid], y[fit.centroid])

    def track(self, x_px, y_px, mag, R_prior, sigma_deg=1.0):
        """One frame from a prior attitude ``R_prior`` (ICRS to camera) good to ``sigma_deg``: the C engine's
        ``ss_identify_track`` (the predicted field's stars, matched nearest first), falling back to
        lost-in-space when it finds too few. Needs ``engine='c'``."""
        if self.name != "builtin" or not isinstance(self.backend.m, _CMatcher):
            raise StarsieveError("tracking needs the built-in matcher's C engine: Solver(..., engine='c')")
        x, y, m = _centroids(x_px, y_px, mag)
        if not self.camera.is_pinhole:
            x, y = self.camera.to_pinhole(x, y)
        if not (isinstance(sigma_deg, (int, float)) and 0.0 <= sigma_deg <= 10.0):
            raise StarsieveError(f"sigma_deg = {sigma_deg!r} is out of range [0, 10]")
        r = self.backend.m.track(x, y, m, R_prior, sigma_deg)
        out = _result(r.solved, r.R, r.ids, r.seconds, r.matches, r.reason)
        out["lost_in_space"] = r.extra["lost_in_space"]
        return out

    def solve_frames(self, frames, progress=None):
        """Every frame of a :class:`~starsieve.identify.simulate.Frames` (or any object with offsets, x, y, mag)."""
        out = []
        n = len(frames.offsets) - 1
        for k in range(n):
            sl = slice(int(frames.offsets[k]), int(frames.offsets[k + 1]))
            out.append(self.solve(frames.x[sl], frames.y[sl], frames.mag[sl]))
            if progress and (k % 256 == 255 or k == n - 1):
                progress(k % 256 + 1, n, f"{self.name}: frames")
        return out
