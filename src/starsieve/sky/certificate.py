"""A certified lower bound on the stars of the true field over every attitude.

Sampled fields only say that the fields tried hold enough stars. The
certificate proves it for every boresight and every roll
(docs/certificate.md):

1. The boresights are cut into RA/Dec cells; every direction of a cell lies
   within ``rho`` of its centre g (along its meridian to the centre's Dec,
   then along that parallel: rho = h_dec / 2 + (dRA / 2) cos(dec_g)).
2. An attitude A with boresight b and the attitude G = A R^T, where R is the
   smallest rotation taking b to g, differ by a rotation of angle
   |b g| <= rho; G looks at g. Every star moves by at most 2 sin(rho / 2) in
   the camera frame between the two.
3. The true field is the intersection of four half-spaces n_i . p <= 0 (its
   four edges' great circles). A star with n_i . p <= -2 sin(rho / 2) for all
   four in G's frame is therefore inside A's field: the field of G shrunk by
   that margin lies inside the field of A.
4. At a fixed boresight g the shrunk field's stars as a function of roll are
   piecewise constant, and each star's set of rolls is one or two intervals
   found in closed form. Their minimum over the roll, taken over open
   intervals (never more than the true count), is exact up to endpoints.

So the smallest of these minima over all cells is a lower bound on the stars
of the true field at every attitude. Cells whose bound falls short are cut in
four (smaller rho, smaller margin, tighter bound) down to a finest size. The attitudes that reach it
are real attitudes whose shrunk field holds that few stars; the true field
there holds at least as many.

A camera's detector, through its lens and about its principal point, sees no gnomonic rectangle: the proof
runs over the convex polygon of directions it sees whole (:meth:`starsieve.camera.Camera.detector_edges`, 32
edges within a fraction of a milliarcsecond of the detector's own, its lens's curve inside every one), over a
whole turn of roll (the detector is not symmetric about its principal axis), and a witness is counted on the
detector itself (every star projected through the lens). A witness's attitude is rounded to WITNESS_DIGITS decimals of a degree, and counted at
the rounded attitude: what is printed is a witness as it is printed.
"""

from __future__ import annotations

import math

import numpy as np

import dataclasses

from .. import _core
from .fields import FieldIndex
from .geometry import in_rectangle, radec_to_unit, sensor_axes

__all__ = ["Cells", "certificate_grid", "cell_radius_deg", "fewest_over_roll", "certify", "in_shrunk_field", "shortfall",
           "ProofField", "DEFAULT_CELL_DEG"]

DEFAULT_CELL_DEG = 1.0
FLOOR_DEG = 1e-7  # a cell's radius below which refinement stops, undecided: its margin 1.7e-9, 1e6 times rounding
MAX_REFINED_CELLS = 400_000  # the most cells one cut may make; past that the short cells are undecided
_CHUNK = 20_000
WITNESS_DIGITS = 9  # decimals of a degree a witness's attitude is given to (3.6 micro-arcseconds)


def certificate_grid(cell_deg=DEFAULT_CELL_DEG):
    """RA/Dec cells at most ``cell_deg`` across: (ra_lo, ra_hi, dec_lo, dec_hi), each an array in degrees.

    Rows of equal height h <= cell_deg; row j has ceil(360 cos(dec_j) / cell_deg) cells,
    dec_j its centre's Dec.
    """
    n_rows = int(math.ceil(180.0 / cell_deg))
    h = 180.0 / n_rows
    dec_lo = -90.0 + h * np.arange(n_rows)
    cos_rows = np.cos(np.radians(dec_lo + h / 2))
    n_ra = np.maximum(1, np.ceil(360.0 * cos_rows / cell_deg - 1e-9)).astype(np.int64)
    ra_lo = np.concatenate([np.arange(n) * (360.0 / n) for n in n_ra])
    ra_hi = np.concatenate([(np.arange(n) + 1) * (360.0 / n) for n in n_ra])
    dec_lo = np.repeat(dec_lo, n_ra)
    return ra_lo, ra_hi, dec_lo, dec_lo + h


def cell_radius_deg(ra_lo, ra_hi, dec_lo, dec_hi):
    """(centre ra, centre dec, rho): every direction of a cell is within rho of its centre.

    A direction reaches the centre along its meridian to the centre's Dec
    (<= half the cell's height) and then along that parallel (an arc of
    half the cell's width times cos(dec_centre), longer than the great circle).
    """
    ra_c, dec_c = 0.5 * (ra_lo + ra_hi), 0.5 * (dec_lo + dec_hi)
    rho = 0.5 * (dec_hi - dec_lo) + 0.5 * (ra_hi - ra_lo) * np.cos(np.radians(dec_c))
    return ra_c, dec_c, rho


def _split(ra_lo, ra_hi, dec_lo, dec_hi):
    """Each cell cut in four (2 x 2)."""
    ra_m, dec_m = 0.5 * (ra_lo + ra_hi), 0.5 * (dec_lo + dec_hi)
    return (np.concatenate([ra_lo, ra_m, ra_lo, ra_m]), np.concatenate([ra_m, ra_hi, ra_m, ra_hi]),
            np.concatenate([dec_lo, dec_lo, dec_m, dec_m]), np.concatenate([dec_m, dec_m, dec_hi, dec_hi]))


CONE_ENTRIES = 4_000_000  # the star indices one chunk of cones may hold: what bounds certify's memory


WITNESS_ENTRIES = 1_000_000  # ... and one chunk of witnesses (each star tested with its attitude's axes: ~150 bytes)


def _chunk(n_stars, radius_deg, entries=CONE_ENTRIES):
    """Boresights a chunk takes: at most _CHUNK, and few enough that its cones hold about ``entries`` stars
    (a slit's 30-degree cones, a dense catalog's: the same memory)."""
    per_cone = n_stars * (1.0 - math.cos(math.radians(radius_deg))) / 2.0
    return int(min(_CHUNK, max(16, entries // max(per_cone, 1.0))))


@dataclasses.dataclass(frozen=True)
class ProofField:
    """The field a certificate is proved over: a gnomonic rectangle (``sensor``'s; ``edges`` None) or, for a
    camera, the convex polygon its detector sees whole through the lens (``edges``: inward unit normals,
    :meth:`~starsieve.camera.Camera.detector_edges`); ``radius_deg`` the cone about the boresight that holds it."""
    sensor: object
    edges: np.ndarray | None = None
    radius_deg: float | None = None

    @classmethod
    def of(cls, sensor, camera=None):
        if camera is None:
            return cls(sensor, None, sensor.circumscribed_radius_deg)
        return cls(sensor, camera.detector_edges(), min(camera.radius_deg + 0.01, 89.0))

    @property
    def period_deg(self):
        """The roll after which the field looks the same: a polygon's, a whole turn."""
        s = self.sensor
        return 360.0 if self.edges is not None else (90.0 if s.fov_x_deg == s.fov_y_deg else 180.0)


def fewest_over_roll(catalog, sensor, ra_deg, dec_deg, margin_rad=0.0, index=None, field=None, xyz=None):
    """(fewest, roll_deg): the fewest stars of the field shrunk by ``margin_rad`` at each boresight over every roll.

    ``margin_rad`` is one number or one per boresight; ``field`` (:class:`ProofField`) the field, by default
    ``sensor``'s rectangle.

    The count is over open roll intervals, so it never exceeds the true count
    at the roll returned. ``margin_rad`` is the chord 2 sin(rho / 2) of step 3
    of the module doc; 0 gives the true field's own minimum over roll.
    """
    field = field or ProofField.of(sensor)
    ra_deg, dec_deg = np.asarray(ra_deg, float), np.asarray(dec_deg, float)
    margin_rad = np.broadcast_to(np.asarray(margin_rad, float), ra_deg.shape)
    index = index or FieldIndex(catalog.ra_deg, catalog.dec_deg, radius_deg=field.radius_deg)
    xyz = catalog.unit_vectors() if xyz is None else xyz
    half_x, half_y = math.radians(sensor.fov_x_deg / 2), math.radians(sensor.fov_y_deg / 2)
    fewest = np.empty(ra_deg.size, np.int64)
    roll = np.empty(ra_deg.size)
    g = radec_to_unit(ra_deg, dec_deg)
    step = _chunk(len(catalog), field.radius_deg)
    for lo in range(0, ra_deg.size, step):
        sl = slice(lo, lo + step)
        offsets, stars = index.cone_batch(ra_deg[sl], dec_deg[sl], field.radius_deg)
        args = (np.ascontiguousarray(g[sl]), np.ascontiguousarray(margin_rad[sl]), offsets, stars, xyz)
        if field.edges is None:
            _core.fewest_over_roll(*args, half_x, half_y, fewest[sl], roll[sl])
        else:
            _core.fewest_over_roll_polygon(*args, np.ascontiguousarray(field.edges, float), fewest[sl], roll[sl])
    return fewest, np.degrees(roll)


def _witnesses(catalog, field, ra, dec, index, xyz, k, camera=None):
    """At each cell centre, the true field's own fewest stars over roll and a roll reaching it, the attitude
    rounded to WITNESS_DIGITS, then counted directly at that rounded attitude in the true field (on the
    ``camera``'s detector, if given), a chunk of cones at a time: (ra, dec, roll, true count, {cell: the stars
    inside, for each cell of fewer than ``k``})."""
    sensor = field.sensor
    _, roll = fewest_over_roll(catalog, sensor, ra, dec, 0.0, index, field, xyz)
    ra, dec, roll = (np.round(a, WITNESS_DIGITS) for a in (ra, dec, roll))
    count = np.empty(ra.size, np.int64)
    inside_of = {}
    step = _chunk(len(catalog), field.radius_deg, WITNESS_ENTRIES)
    for lo in range(0, ra.size, step):
        sl = slice(lo, lo + step)
        offsets, stars = index.cone_batch(ra[sl], dec[sl], field.radius_deg)
        owner = np.repeat(np.arange(offsets.size - 1), np.diff(offsets))
        if camera is None:
            b, u, v = sensor_axes(ra[sl], dec[sl], roll[sl])
            inside = in_rectangle(xyz[stars], b[owner], u[owner], v[owner], sensor.fov_x_deg / 2,
                                  sensor.fov_y_deg / 2)
        else:
            inside = on_detector(xyz[stars], camera, ra[sl][owner], dec[sl][owner], roll[sl][owner])
        count[sl] = np.bincount(owner[inside], minlength=offsets.size - 1)
        for q in np.flatnonzero(count[sl] < k):
            inside_of[lo + int(q)] = stars[offsets[q]:offsets[q + 1]][inside[offsets[q]:offsets[q + 1]]]
    return ra, dec, roll, count, inside_of


def on_detector(xyz, camera, ra_deg, dec_deg, roll_deg):
    """Whether each star (n, 3) lands on ``camera``'s detector at its attitude (each an array of n, or one): its
    camera-frame direction (x, y, z) = (u, v, b) . p of the attitude's axes (sky.geometry.sensor_axes, the rows of
    identify.attitude.attitude_matrix)."""
    b, u, v = sensor_axes(ra_deg, dec_deg, roll_deg)
    xyz = np.atleast_2d(xyz)
    d = np.stack([np.sum(u * xyz, axis=-1), np.sum(v * xyz, axis=-1), np.sum(b * xyz, axis=-1)], axis=-1)
    return camera.project(np.atleast_2d(d))[2]


@dataclasses.dataclass
class Cells:
    """A certificate's final cells (its leaves), each with its box, its nominal size, the bound proved over it,
    the roll reaching it and whether a witness refuted it: what :func:`certify` of a catalog grown from the one
    certified starts from (``grown_from``)."""
    ra_lo: np.ndarray
    ra_hi: np.ndarray
    dec_lo: np.ndarray
    dec_hi: np.ndarray
    size: np.ndarray
    bound: np.ndarray
    roll: np.ndarray
    refuted: np.ndarray
    min_stars: int
    n_stars: int

    def take(self, mask):
        return Cells(*(a[mask] for a in (self.ra_lo, self.ra_hi, self.dec_lo, self.dec_hi, self.size, self.bound,
                                          self.roll, self.refuted)), self.min_stars, self.n_stars)

    @staticmethod
    def join(a, b):
        return Cells(*(np.concatenate([x, y]) for x, y in zip(a._arrays(), b._arrays())), a.min_stars, b.n_stars)

    def _arrays(self):
        return (self.ra_lo, self.ra_hi, self.dec_lo, self.dec_hi, self.size, self.bound, self.roll, self.refuted)


def _refine(catalog, sensor, field_, boxes, sizes, k, finest, floor_deg, max_cells, camera, progress):
    """The certificate's loop (:func:`certify`'s doc) from cells ``boxes`` of nominal ``sizes``: (leaves as
    :class:`Cells`, witnesses, undecided, levels)."""
    index = FieldIndex(catalog.ra_deg, catalog.dec_deg, radius_deg=field_.radius_deg)
    xyz = catalog.unit_vectors()
    cells, size = boxes, np.asarray(sizes, float)
    levels, leaves, witnesses, undecided = [], [], [], []
    while cells[0].size:
        ra, dec, rho = cell_radius_deg(*cells)
        margin = 2.0 * np.sin(np.radians(rho) / 2.0)
        bound, roll = fewest_over_roll(catalog, sensor, ra, dec, margin, index, field_, xyz)
        short = bound < k
        # a short cell is tested at its centre before it is cut past the finest size, at the floor, when the
        # cut would pass its budget, and once any witness is known
        last = (size / 2.0 < finest) | (rho < floor_deg) | (4 * np.count_nonzero(short) > max_cells) | bool(witnesses)
        tested = np.flatnonzero(short & last)
        refuted = np.zeros(ra.size, bool)
        if tested.size:
            w_ra, w_dec, w_roll, count, inside = _witnesses(catalog, field_, ra[tested], dec[tested], index, xyz, k,
                                                            camera)
            hit = np.flatnonzero(count < k)
            refuted[tested[hit]] = True
            roll[tested[hit]] = w_roll[hit]
            witnesses.extend((int(count[j]), float(w_ra[j]), float(w_dec[j]), float(w_roll[j]),
                              float(rho[tested[j]]), inside[int(j)]) for j in hit)
        cut = short & ~refuted
        if witnesses:  # decided: refuted. The short cells left are not cut further (repairs act on witnesses)
            unresolved = cut
            cut = np.zeros(ra.size, bool)
        else:
            unresolved = np.zeros(ra.size, bool)
        floor = cut & (rho < floor_deg)
        if 4 * np.count_nonzero(cut & ~floor) > max_cells:
            floor = cut
        for q in np.flatnonzero(floor):
            undecided.append({"ra_deg": round(float(ra[q]), 9), "dec_deg": round(float(dec[q]), 9),
                              "roll_deg": round(float(roll[q]), 4), "bound": int(bound[q]),
                              "rho_deg": float(rho[q])})
        final = ~cut | floor | unresolved
        leaves.append(Cells(*(c[final] for c in cells), size[final], bound[final], roll[final], refuted[final], k,
                            len(catalog)))
        levels.append({"cell_deg": round(float(size.max()), 9), "cells": int(ra.size),
                       "rho_max_deg": round(float(rho.max()), 9),
                       "below_min_stars": int(np.count_nonzero(short)), "refuted": int(np.count_nonzero(refuted))})
        if progress is not None:
            progress(1, 1, f"certificate: {ra.size} cells of {float(size.max()):g} deg")
        grow = cut & ~floor
        cells = _split(*(c[grow] for c in cells))
        size = np.tile(size[grow] / 2.0, 4)
    out = leaves[0]
    for leaf in leaves[1:]:
        out = Cells.join(out, leaf)
    return out, witnesses, undecided, levels


def certify(catalog, sensor, min_stars=None, cell_deg=DEFAULT_CELL_DEG, finest_deg=None, worst=10, progress=None,
            floor_deg=FLOOR_DEG, max_cells=MAX_REFINED_CELLS, camera=None, grown_from=None, cells_out=None):
    """The certificate as a JSON-ready dict: a decision on ``min_stars`` (default the sensor's), with its cells.

    Cells of ``cell_deg`` are bounded (module doc); a cell short of ``min_stars`` is first tested at its
    centre: the true field's own minimum over roll there, counted directly, below ``min_stars`` is a
    *witness* (a real attitude holding that few: the cell is refuted and cut no further). Otherwise the cell
    is cut in four (a smaller margin, a tighter bound), past ``finest_deg`` (default ``cell_deg`` / 16) if it
    must, until it proves ``min_stars`` or yields a witness; one that reaches ``floor_deg`` (its radius,
    far above rounding) without either, or past ``max_cells`` cells in one cut, is *undecided*. Its memory is
    bounded whatever the catalog: cones are taken a chunk at a time (CONE_ENTRIES stars).

    ``outcome`` is 'proved' (every cell proves ``min_stars``), 'refuted' (a witness: ``witnesses``, the
    fewest first, each with its attitude and the stars inside) or 'undecided' (``undecided``, the cells, with
    no witness found); ``passes`` is outcome == 'proved'. ``certified_min`` is the smallest bound over the
    final cells, a lower bound on the stars of the true field at every attitude. ``worst`` lists the
    attitudes (cell centre and roll) of the smallest bounds, ``hole_cells`` the refuted cells (centre, the
    witness's roll, its count, rho).

    With ``camera`` (a :class:`~starsieve.camera.Camera`), the field is its detector as calibrated: the
    proof over the polygon it sees whole through its lens (every roll of a whole turn: the detector about its
    principal point has no symmetry), the witnesses counted on the detector itself (module doc); ``field``
    records it.

    ``grown_from``: the final :class:`Cells` of a certificate of the same ``min_stars`` for a catalog this
    one holds whole (stars only added, as a repair adds them). A field's stars can only grow, so every cell
    that proved ``min_stars`` there proves it here with at least its bound: only the cells short of it are
    bounded again, from their own size, and the proved ones keep their bound (a lower bound still).
    ``cells_out`` (a list): the final cells are appended to it, for the next ``grown_from``.
    """
    k = min_stars or sensor.min_stars
    field_ = ProofField.of(sensor, camera)
    finest = finest_deg or cell_deg / 16.0
    if grown_from is not None:
        if grown_from.min_stars != k or grown_from.n_stars > len(catalog):
            raise ValueError("grown_from: a certificate of another min_stars, or of a catalog this one cannot hold")
        again = grown_from.bound < k
        kept = grown_from.take(~again)
        boxes = (grown_from.ra_lo[again], grown_from.ra_hi[again], grown_from.dec_lo[again], grown_from.dec_hi[again])
        sizes = grown_from.size[again]
    else:
        kept = None
        boxes = certificate_grid(cell_deg)
        sizes = np.full(boxes[0].size, float(cell_deg))
    leaves, witnesses, undecided, levels = _refine(catalog, sensor, field_, boxes, sizes, k, finest, floor_deg,
                                                   max_cells, camera, progress)
    if kept is not None:
        leaves = Cells.join(kept, leaves)
    if cells_out is not None:
        cells_out.append(leaves)
    ra, dec, rho = cell_radius_deg(leaves.ra_lo, leaves.ra_hi, leaves.dec_lo, leaves.dec_hi)
    roll, bound, refuted = leaves.roll, leaves.bound, leaves.refuted
    order = np.lexsort((np.arange(ra.size), bound))
    holes = np.flatnonzero(refuted)
    holes = holes[np.lexsort((holes, bound[holes]))]
    witnesses.sort(key=lambda w: w[:3])  # the fewest stars first; each kept with the stars inside
    outcome = "refuted" if witnesses else ("undecided" if undecided else "proved")
    n_witnesses = len(witnesses)
    witnesses = [{"ra_deg": w_ra, "dec_deg": w_dec, "roll_deg": w_roll, "stars": n,
                  "ids": sorted(int(i) for i in catalog.id[inside]), "rho_deg": round(w_rho, 9)}
                 for n, w_ra, w_dec, w_roll, w_rho, inside in witnesses[:max(worst, 20)]]
    field = {"shape": "rectangle" if sensor.shape != "circle" else "circle", "fov_x_deg": sensor.fov_x_deg,
             "fov_y_deg": sensor.fov_y_deg}
    if camera is not None:
        field = {"shape": "detector", "fov_x_deg": round(camera.fov_x_deg, 9), "fov_y_deg": round(camera.fov_y_deg, 9),
                 "edges": int(len(field_.edges)),
                 "detector": "the camera's, as calibrated: proved over the polygon it sees whole through its lens, "
                             "witnesses counted on it",
                 "camera": {k_: v for k_, v in camera.record().items() if k_ != "band"}}
    return {"min_stars": int(k), "field": field, "cell_deg": float(cell_deg), "finest_deg": float(finest), "floor_deg": float(floor_deg),
            "levels": levels, "cells": int(ra.size), "certified_min": int(bound.min()), "outcome": outcome,
            "passes": outcome == "proved", "holes": n_witnesses,
            "witnesses": witnesses, "undecided": undecided[:1000], "n_undecided": len(undecided),
            "worst": [{"ra_deg": round(float(ra[i]), 5), "dec_deg": round(float(dec[i]), 5),
                       "roll_deg": round(float(roll[i]), 4), "bound": int(bound[i]), "rho_deg": round(float(rho[i]), 6)}
                      for i in order[:worst]],
            "hole_cells": [[round(float(ra[i]), 6), round(float(dec[i]), 6), round(float(roll[i]), 4), int(bound[i]),
                            round(float(rho[i]), 9)] for i in holes[:5000]]}


def in_shrunk_field(xyz, sensor, ra_deg, dec_deg, roll_deg, rho_deg):
    """Whether each star (n, 3) lies in the field at one attitude shrunk by the margin of ``rho_deg``
    (every edge's half-space n . p <= -2 sin(rho / 2); rho = 0 is the true field)."""
    b, u, v = (a[0] for a in sensor_axes(np.array([ra_deg]), np.array([dec_deg]), np.array([roll_deg])))
    margin = 2.0 * math.sin(math.radians(rho_deg) / 2.0)
    return in_rectangle(xyz, b, u, v, sensor.fov_x_deg / 2, sensor.fov_y_deg / 2, margin)


def shortfall(cert, catalog, sky, sensor, sky_mag_limit):
    """Where a certificate falls short of its ``min_stars``: its worst attitude with the stars the catalog and
    the source ``sky`` (to ``sky_mag_limit``, at the catalog's epoch) hold there, counted in the true field.
    None when it proves ``min_stars``. JSON-ready."""
    if cert["passes"] or not cert["worst"]:
        return None
    w = (cert.get("witnesses") or cert["worst"])[0]  # a witness is a real attitude holding fewer than asked
    deep = sky.take(np.flatnonzero(np.asarray(sky.vmag) <= sky_mag_limit))

    def count(cat):
        xyz = radec_to_unit(cat.ra_deg, cat.dec_deg)
        return int(np.count_nonzero(in_shrunk_field(xyz, sensor, w["ra_deg"], w["dec_deg"], w["roll_deg"], 0.0)))

    return {"outcome": cert.get("outcome", "refuted"), "proved": int(cert["certified_min"]),
            "asked": int(cert["min_stars"]), "ra_deg": w["ra_deg"],
            "dec_deg": w["dec_deg"], "roll_deg": w["roll_deg"], "catalog_stars": count(catalog),
            "sky_stars": count(deep), "sky_mag_limit": float(sky_mag_limit)}

