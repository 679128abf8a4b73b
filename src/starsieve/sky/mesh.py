"""The octahedral latitude/longitude mesh of seed 001 and the catalog index on it.

Python side of the C core (``core/``): arguments are validated and output
arrays allocated here; ``starsieve._core`` fills them. Angles in degrees.
"""

from __future__ import annotations

import functools
import math
from typing import NamedTuple

import numpy as np

from .. import _core
from ..errors import ParameterError
from .geometry import MAX_ABS_RA_DEG

__all__ = ["caps_level", "Mesh", "MeshIndex", "MAX_LEVEL", "auto_level"]

MAX_LEVEL = _core.MAX_LEVEL


class CellCaps(NamedTuple):
    """A cell-cap table (:meth:`MeshIndex.prepare_caps`): for every cell of ``level`` the stars a cone of up to
    ``radius_deg`` centred in it can hold, ``star[start[k]:start[k+1]]`` (the first ``inner[k]`` inside every
    such cone; in brightness order, with no inner part, when ``by_brightness``), and the stars' vectors."""

    level: int
    radius_deg: float
    by_brightness: bool
    start: np.ndarray
    inner: np.ndarray
    star: np.ndarray
    xyz: np.ndarray


def n_cells(level):
    """Cells of the seed-001 mesh at ``level``: 8 octants of 4^(level-1) (the core's ss_mesh_n_cells)."""
    return 8 * 4 ** (level - 1)


def _level(level):
    if isinstance(level, bool) or not isinstance(level, (int, np.integer)) or not 1 <= level <= MAX_LEVEL:
        raise ParameterError(f"level = {level!r} is out of range [1, {MAX_LEVEL}]")
    return int(level)


def _radius(radius_deg):
    r = float(radius_deg)
    if not 0.0 < r <= 90.0:
        raise ParameterError(f"radius_deg = {radius_deg!r} is out of range (0, 90]")
    return r


def _as_radec(ra_deg, dec_deg):
    ra = np.ascontiguousarray(np.atleast_1d(ra_deg), dtype=np.float64).ravel()
    dec = np.ascontiguousarray(np.atleast_1d(dec_deg), dtype=np.float64).ravel()
    if ra.shape != dec.shape:
        raise ParameterError(f"ra_deg and dec_deg differ in length ({ra.size} and {dec.size})")
    return ra, dec


def _bad_position(ra, dec, i):
    return ParameterError(f"position {i}: (ra_deg, dec_deg) = ({float(ra[i])!r}, {float(dec[i])!r}) is not an RA within "
                          f"+-{MAX_ABS_RA_DEG:g} deg (past it, modulo 360 keeps no digit of it) with Dec in [-90, 90]")


def _radec(ra_deg, dec_deg):
    ra, dec = _as_radec(ra_deg, dec_deg)
    bad = ~(np.abs(ra) <= MAX_ABS_RA_DEG) | ~(np.abs(dec) <= 90.0)
    if bad.any():
        raise _bad_position(ra, dec, int(np.flatnonzero(bad)[0]))
    return ra, dec


class Mesh:
    """The seed-001 mesh at one level: 8 * 4**(level-1) cells.

    Octants 0-3 are north (RA quadrant 0-3), 4-7 south. Codes follow the
    paper: latitude code counted from the equator starting at 1, longitude
    code counted from the octant's RA start starting at 1.
    """

    def __init__(self, level):
        self.level = _level(level)
        self.n_cells = n_cells(self.level)

    def __repr__(self):
        return f"Mesh(level={self.level})"

    def locate(self, ra_deg, dec_deg):
        """Cell ids (int64 array) of directions; an int for one direction given as two scalars."""
        ra, dec = _as_radec(ra_deg, dec_deg)
        out = np.empty(ra.size, dtype=np.int64)
        bad = _core.locate(self.level, ra, dec, out)  # the core checks each direction
        if bad >= 0:
            raise _bad_position(ra, dec, bad)
        return int(out[0]) if np.ndim(ra_deg) == 0 and np.ndim(dec_deg) == 0 else out

    def _cells(self, ids):
        ids = np.ascontiguousarray(np.atleast_1d(ids), dtype=np.int64).ravel()
        bad = (ids < 0) | (ids >= self.n_cells)
        if bad.any():
            raise ParameterError(f"cell id {int(ids[bad][0])} is out of range [0, {self.n_cells - 1}] "
                                 f"at level {self.level}")
        return ids

    def _info(self, ids):
        ids = self._cells(ids)
        n = ids.size
        code, bounds = np.empty((n, 3), np.int64), np.empty((n, 4), np.float64)
        verts, area = np.empty((n, 2, 3), np.float64), np.empty(n, np.float64)
        _core.cell_info(self.level, ids, code, bounds, verts, area)
        return code, bounds, verts, area

    def code(self, ids):
        """(octant, lat_code, lon_code): int64 arrays, or ints for one cell id given as a scalar."""
        code = self._info(ids)[0]
        if np.ndim(ids) == 0:
            return tuple(int(c) for c in code[0])
        return code[:, 0], code[:, 1], code[:, 2]

    def from_code(self, octant, lat_code, lon_code):
        """Cell ids from the paper's codes (inverse of :meth:`code`)."""
        o, la, lo = (np.atleast_1d(np.asarray(a, dtype=np.int64)) for a in (octant, lat_code, lon_code))
        n = 2 ** (self.level - 1)
        band = n - la
        bad = (o < 0) | (o > 7) | (la < 1) | (la > n) | (lo < 1) | (lo > 2 * band + 1)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise ParameterError(f"code ({o[i]}, {la[i]}, {lo[i]}) is not a cell at level {self.level}")
        return o * 4 ** (self.level - 1) + band * band + lo - 1

    def bounds(self, ids):
        """(ra_min, ra_max, dec_min, dec_max) of each cell, degrees (floats for a scalar id)."""
        b = self._info(ids)[1]
        if np.ndim(ids) == 0:
            return tuple(float(x) for x in b[0])
        return b[:, 0], b[:, 1], b[:, 2], b[:, 3]

    def vertices(self, ids):
        """(ra_deg, dec_deg), each (n, 3): corners in the RA/Dec plane, edges straight there."""
        v = self._info(ids)[2]
        return v[:, 0, :], v[:, 1, :]

    def area(self, ids):
        """Exact spherical area of each cell, steradians."""
        return self._info(ids)[3]

    def cap_cells(self, ra_deg, dec_deg, radius_deg):
        """Ascending ids of every cell a cap may touch (complete; a few extra)."""
        r = _radius(radius_deg)
        ra, dec = _radec(ra_deg, dec_deg)
        if ra.size != 1:
            raise ParameterError("cap_cells takes one centre")
        out = np.empty(64, dtype=np.int64)
        count = _core.cap_cells(self.level, float(ra[0]), float(dec[0]), r, out)
        if count > out.size:
            out = np.empty(count, dtype=np.int64)
            _core.cap_cells(self.level, float(ra[0]), float(dec[0]), r, out)
        return out[:count].copy()


def _groups(ra, dec, per_group=64):
    """Centres grouped by mesh cell, about ``per_group`` a cell: (order, group_start)."""
    m = ra.size
    level = int(min(max(1, 1 + math.floor(math.log(max(m, 1) / per_group, 4))), 10)) if m >= per_group else 0
    if level == 0:
        return np.arange(m, dtype=np.int64), np.array([0, m], dtype=np.int64)
    cells = Mesh(level).locate(ra, dec)
    order = np.argsort(cells, kind="stable").astype(np.int64)
    sc = cells[order]
    starts = np.flatnonzero(np.diff(sc)) + 1
    return order, np.concatenate(([0], starts, [m])).astype(np.int64)


# The most stars a cell of an automatic index holds on average (auto_level).
CELL_STARS = 64


def auto_level(n_stars, radius_deg):
    """Mesh level for an index of ``n_stars`` queried at ``radius_deg``: the coarsest whose cells hold
    at most CELL_STARS stars on average, and at least level 3.

    A query pays for each band it crosses (the cap's RA windows, the run of cells) and for each
    star of the cells on the cap's edge (tested). Taller bands mean fewer of the first and more of
    the second, and both grow with the radius alike, so the best band height is set by the
    density, not the radius. Measured on uniform skies of 5e3 to 1e6 stars at radii 2.5 to 21 deg,
    every level, counts and lists (benchmarks/bench_levels.py): the fastest lists are at 25-50
    stars a cell (5e3: level 3 or 4, 2e4: 4, 5e4 to 1e5: 5, 3e5: 6, 1e6: 7), counts at the same
    level or one coarser, within 10% of their best at 3e5 and 1e6 stars and 35% at 5e4.
    ``radius_deg`` is checked; over 2.5 to 21 deg it does not move the best level.
    """
    _radius(radius_deg)
    n = max(int(n_stars), 0)
    level = 1
    while level < MAX_LEVEL and n > CELL_STARS * n_cells(level):
        level += 1
    return max(level, 3)


# From this many stars an index keeps single-precision copies of its unit vectors (12 bytes a star)
# for count_batch and rect_count_batch, and for cone_batch on AVX-512 hosts, whose answers stay the
# double test's (ss_index_attach_f32): faster from about this size on, counts and lists alike
# (benchmarks/bench_cone.py against --double measures it).
F32_FROM = 10_000

CAPS_MAX_ENTRIES = 4_000_000  # 16 MB of cell-cap lists


def _cell_rho(level):
    """A cell's radius at ``level``, about (0.9 of its band's height), for estimates."""
    return 0.9 * 90.0 / 2 ** (level - 1)


def caps_level(radius_deg, coarse=False):
    """The mesh level of a cell-cap table for cones up to ``radius_deg``: the coarsest whose cells'
    radius is within a quarter of it (``coarse``: half; see :meth:`MeshIndex.prepare_caps`)."""
    share = 2.0 if coarse else 4.0
    top = min(9, MAX_LEVEL)
    return next((k for k in range(3, top + 1) if _cell_rho(k) <= radius_deg / share), top)


@functools.lru_cache(maxsize=4)
def _cell_geometry(level):
    """Every cell's centre and radius at ``level`` (``ss_cellcap_geometry``), once a process: most of a
    cell-cap table's build at a few thousand stars."""
    out = np.empty(_core.CELLCAP_GEOMETRY * n_cells(level), np.float64)
    _core.cellcap_geometry(level, out)
    out.flags.writeable = False
    return out


class MeshIndex:
    """Stars indexed on the mesh for cone and brightest-N queries.

    Indices returned refer to the input arrays. ``vmag`` orders
    :meth:`brightest` (ties by input index). ``level='auto'`` picks the level
    from the number of stars (:func:`auto_level`); ``radius_deg``, the radius
    queries will use, is checked.
    """

    def __init__(self, ra_deg, dec_deg, vmag=None, level="auto", radius_deg=10.5468):
        ra, dec = _radec(ra_deg, dec_deg)
        mag = np.zeros(ra.size) if vmag is None else np.ascontiguousarray(vmag, dtype=np.float64).ravel()
        if mag.shape != ra.shape:
            raise ParameterError(f"vmag has {mag.size} values for {ra.size} stars")
        self.level = auto_level(ra.size, radius_deg) if level == "auto" else _level(level)
        self.mesh = Mesh(self.level)
        self.n_stars = ra.size
        n = ra.size
        arrays = (np.empty(self.mesh.n_cells + 1, np.int64), np.empty(n, np.int64), np.empty(n, np.float64),
                  np.empty((n, 3), np.float64), np.empty(n, np.float64))
        self._ix = (self.level,) + arrays
        _core.index_build(self._ix, ra, dec, mag)
        if n >= F32_FROM:  # half the bytes for the counts to read
            xyz32 = np.empty(3 * n, np.float32)
            _core.index_attach_f32(self._ix, xyz32)
            arrays = arrays + (xyz32,)
            self._ix = self._ix + (xyz32,)
        for a in arrays:
            a.flags.writeable = False
        self.cell_start, self.star_id = arrays[0], arrays[1]
        self.last_stats = (0, 0, 0)
        self.caps = None
        self._vmag = mag

    def __repr__(self):
        return f"MeshIndex(n_stars={self.n_stars}, level={self.level})"

    def prepare_caps(self, radius_deg, level="auto", max_entries=CAPS_MAX_ENTRIES, by="index"):
        """Store, for every cell of a mesh level, the stars of the cap around it (the flight query path).

        Cones of radius <= ``radius_deg`` are then answered by one locate and
        one scan of the cell's list (:meth:`count_batch`, :meth:`cone_batch`
        use it from then on; the same stars as the mesh path, tested).
        ``by='brightness'`` keeps each list brightest first (ties by index),
        for :meth:`brightest_union`.
        ``level='auto'`` takes the coarsest level whose cells' radius is within
        a quarter of ``radius_deg`` (the stars to test, in the shell of the cell's
        radius about the cap's edge, then about equal the hits; finer levels
        cost more in cache than they save: benchmarks/bench_cone.py), or a
        coarser one where the lists would exceed ``max_entries`` (4 bytes
        each). ``level='coarse'`` allows half ``radius_deg``: a table a quarter
        the size, built in a third of the time, for batches of about 1e5
        queries. Returns the level, or None (and no table) when even level 3
        would not fit.
        """
        r = _radius(radius_deg)
        if r > 80.0:
            raise ParameterError(f"radius_deg = {radius_deg!r}: cell caps answer cones up to 80 deg")

        if level in ("auto", "coarse"):
            lv = caps_level(r, coarse=level == "coarse")
        else:
            lv = _level(level)
        while True:
            per = self.n_stars * (1.0 - math.cos(math.radians(min(r + _cell_rho(lv), 180.0)))) / 2.0
            if level not in ("auto", "coarse") or n_cells(lv) * per <= max_entries:
                break
            if lv == 3:
                self.caps = None
                return None
            lv -= 1
        cells = n_cells(lv)
        start, inner = np.empty(cells + 1, np.int64), np.empty(cells, np.int64)
        scratch, xyz = np.empty(self.n_stars, np.int64), np.empty((self.n_stars, 3), np.float64)
        star = np.empty(int(cells * per * 1.2) + 1024, np.int32)
        if by not in ("index", "brightness"):
            raise ParameterError(f"by = {by!r} is not 'index' or 'brightness'")
        rank = order = None
        if by == "brightness":
            order = np.lexsort((np.arange(self.n_stars), self._vmag)).astype(np.int64)
            rank = np.empty(self.n_stars, np.int64)
            rank[order] = np.arange(self.n_stars)
        geometry = _cell_geometry(lv)
        need = _core.cellcap_build(self._ix, lv, geometry, r, rank, order, scratch, start, inner, star, xyz)
        if need > star.size:
            star = np.empty(need, np.int32)
            need = _core.cellcap_build(self._ix, lv, geometry, r, rank, order, scratch, start, inner, star, xyz)
        star = star[:need].copy()
        for a in (start, inner, star, xyz):
            a.flags.writeable = False
        self.caps = CellCaps(lv, r, by == "brightness", start, inner, star, xyz)
        return lv

    def _caps_for(self, r):
        caps = self.caps
        return caps if caps is not None and r <= caps.radius_deg else None

    def cone_batch(self, ra_deg, dec_deg, radius_deg, sort=True, out=None):
        """Stars within ``radius_deg`` of each centre: (offsets, indices).

        Each cone's indices are ascending, or with ``sort=False`` in index
        order (cheaper for cones of thousands of stars). ``out``, an int64
        array, is used as the result buffer when it is big enough (callers
        running many batches avoid fresh pages); the indices returned are
        then a view of it, and the rest of it is overwritten (the sort's
        working space: room for the last cone's list again makes it a radix
        sort).

        ``last_stats`` then holds (cells visited, candidates examined, hits).
        """
        r = _radius(radius_deg)
        ra, dec = _radec(ra_deg, dec_deg)
        m = ra.size
        offsets = np.empty(m + 1, np.int64)
        caps = self._caps_for(r)
        own = out is None or out.dtype != np.int64 or out.ndim != 1 or not out.flags.c_contiguous \
            or not out.flags.writeable
        if own:
            # a guess a little above the mean; fresh pages cost more than the
            # queries for big cones, so neither over-allocate nor copy at the end.
            # Sorted, one cone more: the core sorts each list through the buffer's
            # unused end (a radix sort when it holds the list, else a heapsort)
            hits = self._expected_hits(r)
            out = np.empty(1024 + m * hits * 5 // 4 + (hits * 5 // 4 if sort else 0), np.int64)
        done, total = 0, [0, 0, 0]
        while True:
            base = int(offsets[done]) if done else 0
            if caps is not None:
                k = _core.cellcap_cone(caps, ra[done:], dec[done:], r, bool(sort), offsets[done:], out[base:])
                stats = (0, 0, 0)
            else:
                k, stats = _core.cone_batch(self._ix, ra[done:], dec[done:], r, bool(sort), offsets[done:],
                                            out[base:])
            offsets[done:done + k + 1] += base
            total = [a + b for a, b in zip(total, stats)]
            done += k
            if done == m:
                break
            used = int(offsets[done]) if done else 0  # the cones done so far, this call's included
            grown = np.empty(2 * out.size + 1024, np.int64)
            grown[:used] = out[:used]
            out, own = grown, True
        self.last_stats = tuple(total)
        if not own:
            return offsets, out[:offsets[m]]
        out.resize(int(offsets[m]), refcheck=False)  # shrinks in place; out is ours alone
        return offsets, out

    def _expected_hits(self, radius_deg):
        return int(self.n_stars * (1.0 - math.cos(math.radians(radius_deg))) / 2.0) + 1

    def cone(self, ra_deg, dec_deg, radius_deg):
        """Sorted int64 indices of the stars within ``radius_deg`` of one centre."""
        return self.cone_batch(ra_deg, dec_deg, radius_deg)[1]

    def count_batch(self, ra_deg, dec_deg, radius_deg):
        """Number of stars within ``radius_deg`` of each centre."""
        r = _radius(radius_deg)
        ra, dec = _radec(ra_deg, dec_deg)
        out = np.empty(ra.size, np.int64)
        caps = self._caps_for(r)
        if caps is not None:
            _core.cellcap_count(caps, ra, dec, r, out)
            self.last_stats = (0, 0, 0)
        else:
            self.last_stats = _core.count_batch(self._ix, ra, dec, r, out)
        return out

    def pair_count(self, radius_deg):
        """Pairs of the index's stars at most ``radius_deg`` apart, each pair once (a star is not its own
        pair): the cone test of :meth:`count_batch` about each star, counting the stars after it in the
        index's order (half the cone, mostly in memory the cone before it read)."""
        pairs, self.last_stats = _core.index_pair_count(self._ix, _radius(radius_deg))
        return int(pairs)

    def rect_count_batch(self, ra_deg, dec_deg, roll_deg, half_x_deg, half_y_deg):
        """Stars in the gnomonic half_x_deg x half_y_deg rectangle about each boresight at its roll (see
        :func:`starsieve.sky.geometry.sensor_axes` for the axes)."""
        ra, dec = _radec(ra_deg, dec_deg)
        roll = np.ascontiguousarray(np.broadcast_to(np.asarray(roll_deg, np.float64), ra.shape))
        for name, h in (("half_x_deg", half_x_deg), ("half_y_deg", half_y_deg)):
            if not (isinstance(h, (int, float)) and 0.0 < h < 90.0):
                raise ParameterError(f"{name} = {h!r} is out of range (0, 90)")
        if not np.isfinite(roll).all():
            raise ParameterError("roll_deg must be finite")
        out = np.empty(ra.size, np.int64)
        hx, hy = float(half_x_deg), float(half_y_deg)
        # the circumscribed radius as the core forms it; the lists hold a hair more than the table's radius
        r = math.degrees(math.atan(math.hypot(math.tan(math.radians(hx)), math.tan(math.radians(hy)))))
        caps = self.caps
        if caps is not None and r <= caps.radius_deg + 2e-10:
            _core.cellcap_rect_count(caps, ra, dec, roll, hx, hy, out)
            self.last_stats = (0, 0, 0)
        else:
            self.last_stats = _core.rect_count_batch(self._ix, ra, dec, roll, hx, hy, out)
        return out

    def brightest_batch(self, ra_deg, dec_deg, radius_deg, n):
        """The ``n`` brightest stars of each cone, brightest first: (offsets, indices)."""
        r = _radius(radius_deg)
        if not isinstance(n, (int, np.integer)) or n < 1:
            raise ParameterError(f"n = {n!r} must be a positive integer")
        ra, dec = _radec(ra_deg, dec_deg)
        m = ra.size
        out = np.empty((m, int(n)), np.int64)
        counts = np.empty(m, np.int64)
        self.last_stats = _core.brightest_batch(self._ix, ra, dec, r, int(n), out, counts)
        offsets = np.zeros(m + 1, np.int64)
        np.cumsum(counts, out=offsets[1:])
        keep = np.arange(int(n))[None, :] < counts[:, None]
        return offsets, out[keep]

    def brightest_union(self, ra_deg, dec_deg, radius_deg, n, chosen=None):
        """Mark the ``n`` brightest stars of every cone: (chosen, counts).

        ``chosen`` (bool, one per star; a new all-False array if None) gets
        True for each star among the ``n`` brightest of some cone; ``counts``
        holds min(n, stars in cone k). Seed 000's step 3 without writing out
        every cone's list: centres are grouped by mesh cell, each group
        queries one slightly larger cap and its members scan that list
        brightest first (the same stars as one query each).
        """
        r = _radius(radius_deg)
        if not isinstance(n, (int, np.integer)) or n < 1:
            raise ParameterError(f"n = {n!r} must be a positive integer")
        ra, dec = _radec(ra_deg, dec_deg)
        if chosen is None:
            chosen = np.zeros(self.n_stars, dtype=bool)
        counts = np.empty(ra.size, np.int64)
        caps = self._caps_for(r)
        if caps is not None and caps.by_brightness:  # lists brightest first: each centre scans its cell's
            _core.cellcap_brightest_union(caps, ra, dec, r, int(n), chosen, counts)
            self.last_stats = (0, 0, 0)
            return chosen, counts
        order, group_start = _groups(ra, dec)
        self.last_stats = _core.brightest_union(self._ix, ra, dec, r, int(n), chosen, counts, order, group_start)
        return chosen, counts

    def exact_union_part(self, xyz, rank, radius_deg, n_best, first, count, chosen, only=None, work=None):
        """Decide stars ``first`` .. ``first + count - 1`` of the exact union (C core ``ss_exact_union``;
        :func:`starsieve.screening.methods.exact.exact_union` calls it slice by slice).

        ``xyz`` (n, 3) and ``rank`` (int64) are by the index's stars; ``chosen`` (bool) gets True for
        each star decided in; ``only`` (bool) limits the stars decided; ``work`` (int64, >= 3 n) may
        be passed to reuse it.
        """
        work = np.empty(3 * self.n_stars, np.int64) if work is None else work
        _core.exact_union(self._ix, np.ascontiguousarray(xyz, np.float64), np.ascontiguousarray(rank, np.int64),
                          float(radius_deg), int(n_best), only, int(first), int(count), work, chosen)
        return chosen

    def brightest(self, ra_deg, dec_deg, radius_deg, n):
        """Indices of the ``n`` brightest stars within ``radius_deg`` of one centre, brightest first."""
        return self.brightest_batch(ra_deg, dec_deg, radius_deg, n)[1]
