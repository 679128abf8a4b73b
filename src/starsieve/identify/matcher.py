"""The built-in lost-in-space matcher: k-vector pair catalog, pyramid, verification, false-match bound.

Database (:class:`PairCatalog`): every pair of navigation stars closer than
the field's diagonal, sorted by angle, with a k-vector (Mortari & Neta 2000)
that finds the pairs of an angle window in O(1) plus the window's size.

Search (Mortari et al. 2004, "The Pyramid Star Identification Technique"):
triads of the brightest centroids in the pyramid order; for each, the
catalog triangles whose three sides fall within the tolerance, of the same
handedness; each confirmed by a fourth centroid whose three angles to the
triangle also match (the pyramid). A pyramid gives an attitude (SVD), the
catalog stars of that field are projected, and every centroid takes the
nearest unused one within the match radius; the attitude is refit to all
matches and matched again.

Scale check: every triangle and pyramid's catalog angles must be one multiple
of its measured angles, whatever the focal length (|c_b m_a - c_a m_b| <= tol
(m_a + m_b) against the pair i-j), so a pass may search a focal range as wide
as 50% (``focal_tolerance``) without false triangles flooding it.

False-match bound: the expected number of catalog pyramids that a random
pattern of the same shape would match by chance (a uniform sky of the
catalog's density; each annulus the narrower of its window and the scale
check), times the pyramids tried so far, times the binomial probability that
chance puts at least the extra matches found on the other centroids. A
solution is accepted only when that bound is below ``max_false_probability``;
the work is bounded by ``max_triads``, so the outcome never depends on the
machine. Before it is judged, a match past 4 median residuals is dropped (a
neighbour taken for the star), and so is a star that two centroids could be.

Focal bands: a pass wider than ``BAND_TOLERANCE`` (2%) is searched band by band (:func:`focal_bands`, the
middle first), each band with the pass's budget. Patterns: given a table (``patterns``, from
:mod:`~starsieve.identify.patterns`), the passes are the scale-free search of
:mod:`~starsieve.identify.pattern_search` over the widest pass's whole focal range instead.

Noise ladder: a frame that no pass solves is searched again with the noise
assumed ``NOISE_STEP`` times larger, ``noise_steps`` rungs in all (the
defaults: 0.3, 0.75, 1.875 px), so a camera whose centroid noise nobody
measured is still solved, at the cost of the wider search only where the
narrow one failed.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..camera.match import match, one_to_one
from ..errors import ParameterError
from ..onboard import KEY_SCALE, VECTOR_SCALE, PairTable
from ..sky.mesh import MeshIndex
from .attitude import wahba_svd
from .pattern_search import search_patterns
from .options import (BAND_TOLERANCE, MATCHER_DEFAULTS, MAX_CENTROIDS, MAX_FOCAL_TOLERANCE, MAX_NOISE_STEPS,
                      MAX_PATTERN_STARS, MAX_WORK, MIN_MATCH_STARS, NOISE_STEP, PATTERN_COMBOS, Rung, focal_bands,
                      focal_passes, matcher_options, noise_ladder, widest_match_radius_px)

# the options' names (identify/options.py), re-exported: where they were first defined
__all__ = ["PairCatalog", "PyramidMatcher", "MatchResult", "pyramid_order", "BAND_TOLERANCE", "MATCHER_DEFAULTS",
           "MAX_CENTROIDS", "MAX_FOCAL_TOLERANCE", "MAX_NOISE_STEPS", "MAX_PATTERN_STARS", "MAX_WORK",
           "MIN_MATCH_STARS", "NOISE_STEP", "PATTERN_COMBOS", "Rung", "focal_bands", "focal_passes",
           "matcher_options", "noise_ladder", "widest_match_radius_px"]


class _Window:
    """The catalog pairs of one angle window, with the lookups the search makes of them."""

    __slots__ = ("a", "b", "n", "_by_first", "_keys")

    def __init__(self, a, b, n):
        self.a, self.b, self.n = a, b, n
        self._by_first = self._keys = None

    @property
    def empty(self):
        return self.a.size == 0

    def oriented(self):
        """Both orientations of every pair: (first, second)."""
        return np.concatenate([self.a, self.b]), np.concatenate([self.b, self.a])

    def partners_of(self, stars):
        """Every (row, partner): row indexes ``stars``, partner is paired with stars[row] in this window."""
        if self._by_first is None:
            first, second = self.oriented()
            o = np.argsort(first, kind="stable")
            self._by_first = (first[o], second[o])
        first, second = self._by_first
        lo = np.searchsorted(first, stars, "left")
        cnt = np.searchsorted(first, stars, "right") - lo
        total = int(cnt.sum())
        if total == 0:
            return np.zeros(0, np.int64), np.zeros(0, np.int64)
        row = np.repeat(np.arange(stars.size), cnt)
        pos = np.arange(total) - np.repeat(np.cumsum(cnt) - cnt, cnt) + np.repeat(lo, cnt)
        return row, second[pos]

    def has(self, keys):
        """Whether each key first * n + second is a pair of this window (either orientation)."""
        if self._keys is None:
            first, second = self.oriented()
            self._keys = np.sort(first * self.n + second)
        if self._keys.size == 0:
            return np.zeros(keys.shape, bool)
        p = np.minimum(np.searchsorted(self._keys, keys), self._keys.size - 1)
        return self._keys[p] == keys


class PairCatalog:
    """Star pairs closer than ``max_angle_deg``, sorted by angle, with the k-vector over them: the image's own
    pair table (:class:`~starsieve.io.export.image.PairTable`, on the stars' stored 2^30-scaled vectors), so
    that this reference searches the very database the C engine does."""

    def __init__(self, xyz, max_angle_deg):
        self.xyz = np.ascontiguousarray(xyz, dtype=np.float64)
        self.n = len(self.xyz)
        if self.n < 4:
            raise ParameterError(f"a pair catalog needs at least 4 stars, not {self.n}")
        self.table = PairTable.of(np.rint(self.xyz * VECTOR_SCALE).astype(np.int64), 0.0, min(max_angle_deg, 180.0))
        if self.table.i.size == 0:
            raise ParameterError(f"no two of the {self.n} stars lie within {max_angle_deg:g} deg of each other")
        self.a, self.b = self.table.i.astype(np.int64), self.table.j.astype(np.int64)
        self.cos = self.table.key / float(KEY_SCALE)  # descending: the angles ascend
        self.angle = np.arccos(np.clip(self.cos, -1.0, 1.0))

    @property
    def entries(self):
        return int(self.angle.size)

    def window(self, lo_rad, hi_rad):
        """Index range [start, stop) of the pairs with angle in [lo_rad, hi_rad]: the k-vector's superset,
        trimmed in cosines as the C core trims it."""
        lo, hi = max(lo_rad, 0.0), min(hi_rad, math.pi)
        if lo > hi:
            return 0, 0
        start, stop = self.table.window(math.degrees(lo), math.degrees(hi))
        c_lo, c_hi = (math.cos(lo) if lo > 0.0 else 2.0), math.cos(hi)
        while start < stop and self.cos[start] > c_lo:
            start += 1
        while stop > start and self.cos[stop - 1] < c_hi:
            stop -= 1
        return start, stop


def pyramid_order(n):
    """Triads (i, j, k) of n stars in the pyramid's order: the triads of the brightest stars early,
    and no star kept long in triads that keep failing (Mortari et al. 2004)."""
    out = []
    for dj in range(1, n - 1):
        for dk in range(1, n - dj):
            for i in range(0, n - dj - dk):
                out.append((i, i + dj, i + dj + dk))
    return out


@dataclass
class MatchResult:
    """The outcome of one frame: ``ids`` per centroid (0 where unmatched)."""
    solved: bool
    R: np.ndarray | None
    ids: np.ndarray
    matches: int = 0
    false_probability: float = 1.0
    triads: int = 0
    seconds: float = 0.0
    reason: str = ""
    extra: dict = field(default_factory=dict)


def check_pattern_range(patterns, camera, focal_tolerance):
    """Refused unless the pattern table serves every field a pass of ``focal_tolerance`` on ``camera`` searches."""
    from ..camera import field_deg

    widest = field_deg(camera.focal_px * (1.0 - focal_tolerance), camera.width_px)
    narrowest = field_deg(camera.focal_px * (1.0 + focal_tolerance), camera.width_px)
    if narrowest < patterns.fov_min_deg * 0.999 or widest > patterns.fov_max_deg * 1.001:
        raise ParameterError(f"the search covers fields {narrowest:.2f} .. {widest:.2f} deg across; the pattern "
                             f"table serves {patterns.fov_min_deg:g} .. {patterns.fov_max_deg:g}")


def widest_radius_deg(camera, focal_tolerance):
    """The half-diagonal (deg) of ``camera``'s field at its focal length short by ``focal_tolerance``: the
    widest field a pass of that tolerance searches, to which the pair catalog reaches."""
    return camera.replace(focal_px=camera.focal_px * (1.0 - focal_tolerance)).radius_deg


class PyramidMatcher:
    """Lost-in-space identification of centroids against a navigation catalog.

    ``catalog`` is a :class:`~starsieve.catalog.Catalog` at the epoch of the
    frames, ``camera`` the :class:`~starsieve.camera.Camera`, a pinhole (the
    centroids come through a camera's lens first: :meth:`~starsieve.camera.Camera.to_pinhole`).
    ``focal_tolerance`` is the relative focal-length error the search allows
    (pair angles may differ by that share too, and verification fits the
    focal length within it): a tuple of passes, the next tried only when the
    one before finds nothing, so that a sensor at its nominal focal length
    pays for the narrow windows only. The work is bounded by ``max_triads``
    triads and ``max_pyramids`` pyramids verified in the last focal pass, a
    fifth of that in each pass before it; a frame none of them solves gets a
    last pass over its ``deep_pattern_stars`` brightest centroids. ``patterns``: a
    :class:`~starsieve.identify.patterns.PatternTable` of the catalog's stars (with their ids) for every
    field the widest pass searches: the search by shape instead of by pairs. ``verify``: a
    :class:`~starsieve.catalog.Catalog` of the stars the camera detects that ``catalog`` lacks (the build's
    verification tier): the search finds patterns in ``catalog`` alone, but every attitude is confirmed, and its
    false-match bound computed, over the stars of both (the C core's ss_tier_attach).
    ``centroid_noise_px`` is the sensor's expected centroid error (per axis);
    from it come, unless given, ``tolerance_px`` (how far a pair's angle may
    differ from its catalog angle, in pixels at the focal length: max(1.5, 4
    sigma), about 3 sigma of a pair's angle; plus ``focal_tolerance`` times
    the angle), ``match_radius_px`` (how far a centroid may lie from its
    projected star: max(3, 8 sigma)) and
    ``rms_limit_px`` (the largest RMS residual of an accepted solution: max(1,
    2.5 sigma), which refuses an attitude pulled off by one wrong match).
    """

    def __init__(self, catalog, camera, patterns=None, verify=None, **options):
        o = matcher_options(options)
        pattern_stars, deep_pattern_stars = o["pattern_stars"], o["deep_pattern_stars"]
        max_triads, max_pyramids, max_false_probability = o["max_triads"], o["max_pyramids"], o["max_false_probability"]
        if len(catalog) < 4:
            raise ParameterError(f"the navigation catalog has {len(catalog)} stars; a matcher needs at least 4")
        if not camera.is_pinhole:
            raise ParameterError("the pyramid matcher searches a pinhole: give camera.pinhole(), the centroids "
                                 "through camera.to_pinhole()")
        self.rungs = noise_ladder(o)
        camera.check_search_range(self.rungs[-1].tolerance_px)
        self.catalog, self.camera = catalog, camera
        self.ids = np.asarray(catalog.id, dtype=np.int64)
        self.xyz = catalog.unit_vectors()
        self.fov_radius = camera.radius_deg
        self.passes = focal_passes(o)
        # the pairs reach the diagonal of the widest field a pass allows (the focal length short by its tolerance);
        # the pattern search reads none, and keeps those of the camera's own field
        self.reach_deg = widest_radius_deg(camera, max(self.passes))
        self.pairs = PairCatalog(self.xyz, 2.0 * (camera.radius_deg if patterns is not None else self.reach_deg))
        self.index = MeshIndex(catalog.ra_deg, catalog.dec_deg, catalog.vmag, level="auto",
                               radius_deg=self.reach_deg)
        # the stars an attitude is confirmed against: the catalog's, then the verification tier's (rows n ..)
        self.vxyz, self.vids, self.vindex = self.xyz, self.ids, self.index
        if verify is not None and len(verify):
            self.vxyz = np.concatenate([self.xyz, verify.unit_vectors()])
            self.vids = np.concatenate([self.ids, np.asarray(verify.id, dtype=np.int64)])
            self.vindex = MeshIndex(*(np.concatenate([getattr(catalog, c), getattr(verify, c)])
                                      for c in ("ra_deg", "dec_deg", "vmag")), level="auto", radius_deg=self.reach_deg)
        self.pattern_stars = pattern_stars
        self.deep_pattern_stars = deep_pattern_stars
        self.max_triads = max_triads
        self.max_pyramids = max_pyramids
        self.max_false = max_false_probability
        self.density = len(catalog) / (4.0 * math.pi)  # stars per steradian
        self.order = {n: pyramid_order(n) for n in range(3, max(pattern_stars, deep_pattern_stars) + 1)}
        self.patterns = patterns
        if patterns is not None:  # its records' catalog rows
            check_pattern_range(patterns, camera, max(self.passes))
            row = {int(i): k for k, i in enumerate(self.ids.tolist())}
            self.pattern_rows = np.array([row[int(i)] for i in patterns.ids], np.int64)

    # --- the search -------------------------------------------------------------------------------
    def _window(self, cache, ang, i, j, tol, t_rad):
        """The catalog pairs whose angle matches that of centroids i and j (cached per pass)."""
        key = (i, j) if i < j else (j, i)
        hit = cache.get(key)
        if hit is None:
            a = float(ang[i, j])
            eps = t_rad + tol * a
            s, e = self.pairs.window(a - eps, a + eps)
            hit = _Window(self.pairs.a[s:e], self.pairs.b[s:e], self.pairs.n)
            cache[key] = hit
        return hit

    @staticmethod
    def _tol(rung, f0):
        """A pair angle's tolerance at ``rung`` and focal length ``f0``, radians."""
        return rung.tolerance_px / f0

    def _angles(self, s, t):
        """Angles (radians) of catalog star pairs (s, t)."""
        return np.arccos(np.clip(np.einsum("ij,ij->i", self.xyz[s], self.xyz[t]), -1.0, 1.0))

    @staticmethod
    def _same_scale(cat_a, m_a, cat_b, m_b, tol):
        """The scale check (ss_lis.c's same_scale): catalog angles cat = s m + e, |e| <= tol, of two centroid
        pairs share one scale s whatever the focal length, so |cat_b m_a - cat_a m_b| <= tol (m_a + m_b)."""
        return np.abs(cat_b * m_a - cat_a * m_b) <= tol * (m_a + m_b)

    def _triangles(self, cij, cik, cjk):
        """Catalog (I, J, K) with I-J in cij, I-K in cik, J-K in cjk."""
        if cij.empty or cik.empty or cjk.empty:
            return None
        # every I-K pair in both orientations, joined on K with every J-K pair, kept where I-J is in cij
        I2, K2 = cik.oriented()
        row, J = cjk.partners_of(K2)
        if row.size == 0:
            return None
        I, K = I2[row], K2[row]
        ok = (I != J) & cij.has(I * self.pairs.n + J)
        if not ok.any():
            return None
        return I[ok], J[ok], K[ok]

    def _fourth(self, I, J, K, cir, cjr, ckr):
        """(triangle, R): the fourth stars R with I-R in cir, J-R in cjr and K-R in ckr."""
        t, R = cir.partners_of(I)
        if t.size == 0:
            return t, R
        n = self.pairs.n
        ok = cjr.has(J[t] * n + R) & ckr.has(K[t] * n + R) & (R != J[t]) & (R != K[t])
        return t[ok], R[ok]

    def _sin_crossing(self, d, apex, u, v):
        """Sine of the angle at ``apex`` between the arcs to u and v (how sharply two annuli cross there)."""
        p = d[apex]
        tu = d[u] - (d[u] @ p) * p
        tv = d[v] - (d[v] @ p) * p
        nu, nv = np.linalg.norm(tu), np.linalg.norm(tv)
        if nu == 0 or nv == 0:
            return 0.0
        return float(np.linalg.norm(np.cross(tu, tv)) / (nu * nv))

    def _chance_pyramids(self, d, ang, i, j, k, r, tol, t):
        """Expected catalog pyramids a random pattern of this shape matches by chance (see module doc): the
        annulus of i-j, then for k and for r the crossing of two annuli, each the narrower of its window and
        the scale check against i-j (``t``: a pair angle's tolerance, radians)."""
        eps = t + tol * ang[i, j]
        rho, n = self.density, self.pairs.n

        def annulus(a, b):
            return min(t + tol * ang[a, b], t * (1.0 + ang[a, b] / ang[i, j]))

        sin_ij = math.sqrt(max(0.0, 1.0 - float(d[i] @ d[j]) ** 2))
        s_k = max(self._sin_crossing(d, k, i, j), 0.1)
        s_r = max(self._sin_crossing(d, r, i, j), 0.1)
        return n * (rho * 4.0 * math.pi * sin_ij * eps) * (rho * 4.0 * annulus(i, k) * annulus(j, k) / s_k) * \
            (rho * 4.0 * annulus(i, r) * annulus(j, r) / s_r)

    # --- verification -----------------------------------------------------------------------------
    def _match(self, R, x, y, focal_px, match_radius, gated=False):
        """One-to-one nearest matches of centroids to the catalog stars projected with R: (centroid, star,
        residual, stars projected); ``gated``: the final match, the one gate too
        (:func:`starsieve.camera.match.match`), over the catalog and its tier (the refinements before it, of
        the pyramid's attitude and focal length, match the catalog's stars alone, as ss_lis.c's)."""
        b = R[2]
        ra = math.degrees(math.atan2(b[1], b[0])) % 360.0
        dec = math.degrees(math.asin(max(-1.0, min(1.0, b[2]))))
        # the field's half-diagonal at the focal length being fitted: a short focal length sees a wider field
        index, xyz = (self.vindex, self.vxyz) if gated else (self.index, self.xyz)
        near = index.cone(ra, dec, min(self._at(focal_px).radius_deg * 1.02 + 0.1, 90.0))
        none = np.zeros(0, np.int64)
        if near.size == 0:
            return none, none, np.zeros(0), 0
        px, py, on = self._at(focal_px).project(xyz[near] @ R.T)
        near, px, py = near[on], px[on], py[on]
        if near.size == 0 or x.size == 0:
            return none, none, np.zeros(0), int(near.size)
        if gated:
            mc, ms, resid = match(x, y, px, py, match_radius, ambiguous=True)
        else:
            d2 = (x[:, None] - px[None, :]) ** 2 + (y[:, None] - py[None, :]) ** 2
            mc, ms = one_to_one(d2, match_radius)
            resid = np.sqrt(d2[mc, ms])
        return mc, near[ms], resid, int(near.size)

    def _at(self, focal_px):
        """The camera at focal length ``focal_px`` (a pass fits it)."""
        return self.camera if focal_px == self.camera.focal_px else self.camera.replace(focal_px=focal_px)

    def _verify(self, d, x, y, quad, stars, tried, chance, tol, rung, f0):
        f = f0
        fit_focal = tol > 0.002  # a pass that allows a real focal-length error fits it
        if fit_focal:  # the pyramid's own six angles give the scale, before any projection
            q, c = list(quad), list(stars)
            pairs = [(a, b) for a in range(4) for b in range(a + 1, 4)]
            meas = sum(math.acos(min(1.0, float(d[q[a]] @ d[q[b]]))) for a, b in pairs)
            cat = sum(math.acos(min(1.0, float(self.xyz[c[a]] @ self.xyz[c[b]]))) for a, b in pairs)
            if cat > 0:
                f = min(max(f0 * meas / cat, f0 * (1 - tol)), f0 * (1 + tol))
                d = self._at(f).directions(x, y)
        R = wahba_svd(d[list(quad)], self.xyz[list(stars)])
        for _ in range(3 if fit_focal else 1):  # match, refit to every match (and the focal length), again
            mc, ms, _, n_proj = self._match(R, x, y, f, rung.match_radius_px)
            if mc.size < 4:
                return None
            if fit_focal and mc.size >= 5:
                cam = self.vxyz[ms] @ R.T
                u = cam[:, :2] / cam[:, 2:3]
                p = np.stack([x[mc], y[mc]], axis=1)
                f = min(max(float(np.sum(p * u) / np.sum(u * u)), f0 * (1 - tol)), f0 * (1 + tol))
                d = self._at(f).directions(x, y)
            R = wahba_svd(d[mc], self.vxyz[ms])
        # matched again through the one gate (a neighbour taken for the star, or a star two centroids could be,
        # dropped): the pyramid's four stars must be among the matches, as the pyramid said
        mc, ms, resid, n_proj = self._match(R, x, y, f, rung.match_radius_px, gated=True)
        got = dict(zip(mc.tolist(), ms.tolist()))
        if any(got.get(c) != s for c, s in zip(quad, stars)):
            return None
        if math.sqrt(float(np.mean(resid ** 2))) > rung.rms_limit_px:  # the radial RMS limit, as ss_lis.c's
            return None
        p_hit = min(1.0, n_proj * math.pi * rung.match_radius_px ** 2 / (self.camera.width_px * self.camera.height_px))
        others, extra = x.size - 4, mc.size - 4
        p_extra = 1.0 if extra <= 0 else _binomial_tail(extra, others, p_hit)
        p_false = min(1.0, tried * chance) * p_extra
        return wahba_svd(d[mc], self.vxyz[ms]), mc, ms, p_false, f  # the attitude of the matches it reports

    def solve(self, x_px, y_px, mag=None):
        """Identify one frame: centroids in pixels (camera convention), brightest first (or ordered by ``mag``)."""
        t0 = time.perf_counter()
        x = np.asarray(x_px, dtype=np.float64)
        y = np.asarray(y_px, dtype=np.float64)
        if mag is not None:
            o = np.argsort(np.asarray(mag, float), kind="stable")
            inv = np.empty_like(o)
            inv[o] = np.arange(o.size)
            res = self.solve(x[o], y[o])
            res.ids = res.ids[inv]
            if "rows" in res.extra:
                res.extra["rows"] = res.extra["rows"][inv]
            res.seconds = time.perf_counter() - t0
            return res
        ids = np.zeros(x.size, np.int64)
        if x.size < 4:
            return MatchResult(False, None, ids, reason="fewer than 4 centroids", seconds=time.perf_counter() - t0)
        # the focal-tolerance passes over the brightest pattern_stars (every pass but the last focal one a
        # quick look: a fifth of the work), then, where more centroids are there, a deeper pool at the
        # narrow tolerance
        plan = [(tol, self.pattern_stars, k < len(self.passes) - 1) for k, tol in enumerate(self.passes)]
        if self.deep_pattern_stars > self.pattern_stars and x.size > self.pattern_stars:
            plan.append((self.passes[0], self.deep_pattern_stars, False))
        result = self._ladder(x, y, ids, t0, plan)
        skip = self.pattern_stars
        if result.solved or x.size - skip < 4:
            return result
        # the fainter pass: a frame whose brightest detections are not stars (a foreground, hot spots) has its
        # stars further down; the centroids turned so that those past the brightest pattern_stars come first,
        # the deep pass's pool of them searched as the first passes were (every centroid still verifies): as
        # ss_lis.c does
        turn = (np.arange(x.size) + skip) % x.size
        fainter = self._ladder(x[turn], y[turn], np.zeros(x.size, np.int64), t0,
                               [(self.passes[0], max(self.pattern_stars, self.deep_pattern_stars), False)])
        if not fainter.solved:  # the first passes' best stays the frame's
            return result
        back = np.empty_like(turn)
        back[turn] = np.arange(turn.size)
        fainter.ids = fainter.ids[back]
        if "rows" in fainter.extra:
            fainter.extra["rows"] = fainter.extra["rows"][back]
        fainter.extra["fainter_pass"] = True
        return fainter

    def _ladder(self, x, y, ids, t0, plan):
        """The passes of ``plan`` ((focal tolerance, pool, quick) each) over centroids ``x``, ``y``: with a
        pattern table, the pattern passes over the widest pass's range (the plan's pools), rung by rung; else
        the noise ladder: every pass at the first rung's tolerances, then, while unsolved, at the next; a pass
        wider than BAND_TOLERANCE band by band (focal_bands), each with the pass's budget, the false-match
        bound counting the pyramids of the bands before."""
        result = None
        if self.patterns is not None:
            f0, t = self.camera.focal_px, max(self.passes)
            sizes = [n for k, (_, n, _) in enumerate(plan) if k == 0 or n != plan[k - 1][1]]
            for rung in self.rungs:
                for n in sizes:
                    result = search_patterns(self, self.patterns, x, y, ids, t0, rung, f0 * (1.0 - t),
                                             f0 * (1.0 + t), n, PATTERN_COMBOS * self.max_triads, self.max_pyramids)
                    if result.solved:
                        return result
            return result
        for rung in self.rungs:
            for tol, n, quick in plan:
                tried = 0
                for f_band, t_band in focal_bands(self.camera.focal_px, tol):
                    result = self._search(self._at(f_band).directions(x, y), x, y, ids, t0,
                                          max(1, self.max_triads // 5) if quick else self.max_triads,
                                          max(1, self.max_pyramids // 5) if quick else self.max_pyramids, n, t_band,
                                          rung, f_band, tried)
                    if result.solved:
                        return result
                    tried += result.extra["pyramids"]
        return result

    def _search(self, d, x, y, ids, t0, max_triads, max_pyramids, pattern_stars, tol, rung, f0, tried_before):
        """One pass (or band of one): the pyramid search over the brightest ``pattern_stars`` at focal length
        ``f0`` (``d``: the centroids' directions there), focal tolerance ``tol`` and the tolerances of ``rung``;
        ``tried_before`` pyramids were verified by the pass's bands before."""
        n = min(x.size, pattern_stars)
        ang = np.arccos(np.clip(d[:n] @ d[:n].T, -1.0, 1.0))
        np.fill_diagonal(ang, 0.0)
        t_rad = self._tol(rung, f0)
        cache = {}
        tried = 0
        best = None
        for t, (i, j, k) in enumerate(self.order[n]):
            if t >= max_triads or tried >= max_pyramids:
                break
            tri = self._triangles(self._window(cache, ang, i, j, tol, t_rad),
                                  self._window(cache, ang, i, k, tol, t_rad), self._window(cache, ang, j, k, tol, t_rad))
            if tri is None:
                continue
            I, J, K = tri
            hand = np.sign(d[i] @ np.cross(d[j], d[k]))
            cat_hand = np.sign(np.einsum("ij,ij->i", self.xyz[I], np.cross(self.xyz[J], self.xyz[K])))
            keep = cat_hand == hand
            I, J, K = I[keep], J[keep], K[keep]
            if I.size == 0:
                continue
            a_IJ = self._angles(I, J)
            keep = self._same_scale(a_IJ, ang[i, j], self._angles(I, K), ang[i, k], t_rad) & \
                self._same_scale(a_IJ, ang[i, j], self._angles(J, K), ang[j, k], t_rad)
            I, J, K, a_IJ = I[keep], J[keep], K[keep], a_IJ[keep]
            if I.size == 0:
                continue
            for r in range(n):
                if r in (i, j, k):
                    continue
                t_idx, R4 = self._fourth(I, J, K, self._window(cache, ang, i, r, tol, t_rad),
                                         self._window(cache, ang, j, r, tol, t_rad),
                                         self._window(cache, ang, k, r, tol, t_rad))
                if t_idx.size:
                    a = a_IJ[t_idx]
                    keep = self._same_scale(a, ang[i, j], self._angles(I[t_idx], R4), ang[i, r], t_rad) & \
                        self._same_scale(a, ang[i, j], self._angles(J[t_idx], R4), ang[j, r], t_rad) & \
                        self._same_scale(a, ang[i, j], self._angles(K[t_idx], R4), ang[k, r], t_rad)
                    t_idx, R4 = t_idx[keep], R4[keep]
                for tt, s in zip(t_idx.tolist(), R4.tolist()):
                    if tried >= max_pyramids:
                        break
                    tried += 1
                    out = self._verify(d, x, y, (i, j, k, r), (int(I[tt]), int(J[tt]), int(K[tt]), s),
                                       tried_before + tried, self._chance_pyramids(d, ang, i, j, k, r, tol, t_rad),
                                       tol, rung, f0)
                    if out is None:
                        continue
                    if best is None or out[3] < best[3]:
                        best = out
                    if out[3] <= self.max_false:
                        return self._solved(out, ids, t + 1, t0, rung, tried)
        return self._unsolved(best, "pyramid", ids, min(len(self.order[n]), max_triads), t0, tried)

    def _solved(self, out, ids, triads, t0, rung, tried):
        """The MatchResult of an accepted verification ``out`` (R, centroids, stars, bound, focal length)."""
        R, mc, ms, p_false, f = out
        ids[mc] = self.vids[ms]
        rows = np.full(ids.size, -1, np.int64)  # each centroid's star: a row of the catalog, then of the tier
        rows[mc] = ms
        return MatchResult(True, R, ids, int(mc.size), p_false, triads, time.perf_counter() - t0,
                           extra={"focal_px": f, "centroid_noise_px": rung.sigma, "pyramids": tried, "rows": rows})

    def _unsolved(self, best, what, ids, triads, t0, tried):
        """The MatchResult of a search that accepted nothing (``best``: its best verification, or None)."""
        reason = f"no {what} matched" if best is None else \
            f"best solution's false-match bound {best[3]:.1e} above {self.max_false:g}"
        return MatchResult(False, None, ids, 0 if best is None else int(best[1].size),
                           1.0 if best is None else best[3], triads, time.perf_counter() - t0, reason,
                           extra={"pyramids": tried})


def _binomial_tail(k, n, p):
    """P(X >= k), X ~ Binomial(n, p): scipy's bdtrc (imported on the first use: a C engine's solve never
    reaches it)."""
    from scipy.special import bdtrc

    return float(bdtrc(k - 1, n, p))
