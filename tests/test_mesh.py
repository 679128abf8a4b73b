import math

import numpy as np
import pytest
from hypothesis import example, given, settings, strategies as st

from starsieve import ParameterError
from starsieve.sky.geometry import angular_separation_deg, in_rectangle, radec_to_unit, sensor_axes
from starsieve.sky import mesh
from starsieve.sky.mesh import CELL_STARS, MAX_LEVEL, Mesh, MeshIndex, auto_level


def test_paper_example():
    # seed 001: level 3, the point (45, 35) has code (0, 2, 3), RA 22.5-67.5, Dec 22.5-45
    m = Mesh(3)
    c = m.locate(45.0, 35.0)
    assert m.code(c) == (0, 2, 3)  # scalars in, scalars out
    assert m.bounds(c) == (22.5, 67.5, 22.5, 45.0)
    assert [int(a[0]) for a in m.code(m.locate([45.0], [35.0]))] == [0, 2, 3]
    # the band Dec 22.5-45 holds five cells with these RA ranges
    ids = m.from_code(np.zeros(5), np.full(5, 2), np.arange(1, 6))
    lo, hi, dlo, dhi = m.bounds(ids)
    assert list(zip(lo, hi)) == [(0, 22.5), (0, 45), (22.5, 67.5), (45, 90), (67.5, 90)]
    assert np.all(dlo == 22.5) and np.all(dhi == 45)


@pytest.mark.parametrize("level", range(1, 9))
def test_cells_bands_and_areas(level):
    m = Mesh(level)
    assert m.n_cells == 8 * 4 ** (level - 1)
    ids = np.arange(m.n_cells)
    o, la, lo = m.code(ids)
    n = 2 ** (level - 1)
    # band j from the pole (lat code n - j) holds 2j + 1 cells in each octant
    counts = np.bincount(la[o == 0], minlength=n + 1)[1:]
    assert counts.tolist() == [2 * (n - code) + 1 for code in range(1, n + 1)]
    assert np.array_equal(m.from_code(o, la, lo), ids)
    area = m.area(ids)
    assert area.sum() == pytest.approx(4 * np.pi, rel=1e-12)
    assert np.all(area > 0)
    # latitude bands of equal height
    _, _, dlo, dhi = m.bounds(ids)
    assert np.allclose(dhi - dlo, 90.0 / n)


def test_area_by_monte_carlo():
    m = Mesh(4)
    rng = np.random.default_rng(0)
    k = 2_000_000
    ra, dec = rng.random(k) * 360, np.degrees(np.arcsin(rng.random(k) * 2 - 1))
    counts = np.bincount(m.locate(ra, dec), minlength=m.n_cells)
    expected = k * m.area(np.arange(m.n_cells)) / (4 * np.pi)
    assert np.all(np.abs(counts - expected) <= 5 * np.sqrt(expected))  # 5 sigma per cell


@settings(max_examples=300, derandomize=True)
@given(st.integers(1, 12), st.floats(0, 359.9999999), st.floats(-90, 90))
@example(5, 0.0, 90.0)
@example(5, 90.0, 0.0)
@example(5, 359.9999999, -90.0)
@example(12, 45.0, 89.99999)
def test_every_direction_in_exactly_its_bounds(level, ra, dec):
    m = Mesh(level)
    c = m.locate(ra, dec)
    ra_min, ra_max, dec_min, dec_max = m.bounds(c) if np.ndim(c) == 0 else (b[0] for b in m.bounds(c))
    assert dec_min - 1e-9 <= dec <= dec_max + 1e-9
    assert ra_min - 1e-9 <= ra <= ra_max + 1e-9 or abs(dec) > 90 - 90 / 2 ** (level - 1)


@settings(max_examples=150, derandomize=True, deadline=None)
@given(st.integers(1, 9), st.floats(0, 359.999), st.floats(-90, 90), st.floats(0.05, 45))
@example(6, 0.0, 90.0, 10.5468)
@example(6, 180.0, -89.5, 10.5468)
@example(6, 359.99, 0.0, 5.66)
@example(3, 45.0, 0.0, 45.0)
def test_cap_cells_complete(level, ra, dec, radius):
    m = Mesh(level)
    cells = m.cap_cells(ra, dec, radius)
    assert np.all(np.diff(cells) > 0)
    rng = np.random.default_rng(int(ra * 1000) % 2**32)
    # points in the cap (uniform in area) must all land in listed cells
    k = 4000
    rho = np.degrees(np.arccos(1 - rng.random(k) * (1 - np.cos(np.radians(radius)))))
    phi = rng.random(k) * 2 * np.pi
    from starsieve.sky.geometry import sensor_axes, unit_to_radec
    b, u, v = sensor_axes(np.array([ra]), np.array([dec]), np.array([0.0]))
    pts = (np.cos(np.radians(rho))[:, None] * b + np.sin(np.radians(rho))[:, None] *
           (np.cos(phi)[:, None] * u + np.sin(phi)[:, None] * v))
    pra, pdec = unit_to_radec(pts)
    assert np.isin(m.locate(pra, pdec), cells).all()


RNG = np.random.default_rng(8)
N = 20000
SRA = RNG.random(N) * 360
SDEC = np.degrees(np.arcsin(RNG.random(N) * 2 - 1))
SRA[:4], SDEC[:4] = [0, 90, 0, 359.9999], [90, -90, 0, 0]
SMAG = np.round(RNG.random(N) * 9, 1)
INDEXES = {L: MeshIndex(SRA, SDEC, SMAG, level=L) for L in (1, 4, 7)}


@settings(max_examples=150, derandomize=True, deadline=None)
@given(st.sampled_from([1, 4, 7]), st.floats(0, 359.999), st.floats(-90, 90), st.floats(0.1, 45))
@example(4, 0.0, 90.0, 10.5468)
@example(4, 0.0, -90.0, 5.66)
@example(7, 359.9, 0.1, 8.0)
@example(7, 0.05, -0.1, 8.0)
def test_index_queries_equal_brute_force(level, ra, dec, radius):
    ix = INDEXES[level]
    sep = angular_separation_deg(SRA, SDEC, ra, dec)
    rim = set(np.flatnonzero(np.abs(sep - radius) < 1e-9))
    got = ix.cone(ra, dec, radius)
    assert np.all(np.diff(got) > 0)  # sorted, no duplicates
    assert set(got) ^ set(np.flatnonzero(sep <= radius)) <= rim
    assert ix.count_batch([ra], [dec], radius)[0] == got.size
    bright = ix.brightest(ra, dec, radius, 15)
    assert bright.tolist() == got[np.lexsort((got, SMAG[got]))][:15].tolist()


@pytest.mark.parametrize("radius", [3.0, 10.55, 30.0])
def test_dense_cells_whole_runs_and_windows_equal_brute_force(radius):
    # ~100 stars a cell: the inner RA windows and the runs of cells wholly inside them (taken without
    # reading their stars) are in play; counts, lists and true-field counts against every star
    rng = np.random.default_rng(12)
    n = 200_000
    ra, dec = rng.random(n) * 360, np.degrees(np.arcsin(rng.random(n) * 2 - 1))
    ix = MeshIndex(ra, dec, level=5)
    m = 150
    qra, qdec = rng.random(m) * 360, np.degrees(np.arcsin(rng.random(m) * 2 - 1))
    qra[:3], qdec[:3] = [0.0, 45.0, 359.99], [89.0, -60.0, 0.0]
    xyz = radec_to_unit(ra, dec)
    dots = radec_to_unit(qra, qdec) @ xyz.T
    cos_r = math.cos(math.radians(radius))
    inside = dots >= cos_r
    rim = (np.abs(dots - cos_r) < 1e-12).any(axis=1)
    counts = ix.count_batch(qra, qdec, radius)
    off, idx = ix.cone_batch(qra, qdec, radius)
    assert np.array_equal(counts[~rim], inside.sum(axis=1)[~rim])
    for k in np.flatnonzero(~rim):
        assert np.array_equal(idx[off[k]:off[k + 1]], np.flatnonzero(inside[k]))
    if radius < 20:
        roll = rng.random(m) * 360
        got = ix.rect_count_batch(qra, qdec, roll, radius * 0.6, radius * 0.5)
        b, u, v = sensor_axes(qra, qdec, roll)
        for k in range(40):
            one = lambda a: np.broadcast_to(a[k], xyz.shape)  # noqa: E731
            assert got[k] == np.count_nonzero(in_rectangle(xyz, one(b), one(u), one(v), radius * 0.6, radius * 0.5))


def test_batch_unsorted_is_the_same_set():
    ix = INDEXES[4]
    ra, dec = RNG.random(200) * 360, RNG.random(200) * 180 - 90
    a_off, a = ix.cone_batch(ra, dec, 12.0)
    b_off, b = ix.cone_batch(ra, dec, 12.0, sort=False)
    assert np.array_equal(a_off, b_off)
    for k in range(200):
        assert sorted(b[b_off[k]:b_off[k + 1]]) == a[a_off[k]:a_off[k + 1]].tolist()


def test_sorted_lists_are_the_brute_force_sets_in_order_whatever_room_the_buffer_leaves():
    # lists of ~40-600 stars, so the core's radix sort (room for the list past it), its heapsort
    # (no room) and the cell caps' merge of two runs all sort; each must give the exact ascending set
    n = 30_000
    ra, dec = RNG.random(n) * 360, np.degrees(np.arcsin(RNG.random(n) * 2 - 1))
    ix = MeshIndex(ra, dec)
    xyz = radec_to_unit(ra, dec)
    qra, qdec = RNG.random(60) * 360, np.degrees(np.arcsin(RNG.random(60) * 2 - 1))
    r = 8.0
    want = [np.flatnonzero(xyz @ c >= math.cos(math.radians(r))) for c in radec_to_unit(qra, qdec)]
    assert min(map(len, want)) >= 40 and max(map(len, want)) <= 1000
    total = sum(map(len, want))
    for out in (None, np.empty(total, np.int64), np.empty(total + 1000, np.int64)):
        off, idx = ix.cone_batch(qra, qdec, r, out=out)
        assert off[-1] == total
        for k in range(qra.size):
            assert np.array_equal(idx[off[k]:off[k + 1]], want[k])
    for k in range(5):  # a single cone: its own buffer, with room to sort
        assert np.array_equal(ix.cone(qra[k], qdec[k], r), want[k])
    caps = MeshIndex(ra, dec)
    assert caps.prepare_caps(r) is not None
    off, idx = caps.cone_batch(qra, qdec, r, out=np.empty(total, np.int64))
    assert all(np.array_equal(idx[off[k]:off[k + 1]], want[k]) for k in range(qra.size))


def test_pair_count_equals_scipys_dual_tree_and_refuses_bad_radii():
    from scipy.spatial import cKDTree

    from starsieve.sky.geometry import chord_for_angle

    n = 20_000  # the single-precision copies are attached from mesh.F32_FROM stars
    ra, dec = RNG.random(n) * 360, np.degrees(np.arcsin(RNG.random(n) * 2 - 1))
    ix = MeshIndex(ra, dec)
    tree = cKDTree(radec_to_unit(ra, dec))
    for r in (0.5, 5.0, 21.2132):
        want = (tree.count_neighbors(tree, chord_for_angle(r)) - n) // 2
        assert ix.pair_count(r) == want > 0
    small = MeshIndex(ra[:3], dec[:3])  # three stars: the pairs by hand
    sep = [angular_separation_deg(ra[i], dec[i], ra[j], dec[j]) for i, j in ((0, 1), (0, 2), (1, 2))]
    assert small.pair_count(89.5) == sum(s <= 89.5 for s in sep)
    for bad in (0.0, -1.0, 91.0, float("nan")):
        with pytest.raises(ParameterError):
            ix.pair_count(bad)


def test_candidates_per_hit_fall_with_the_cells():
    ra, dec = RNG.random(2000) * 360, np.degrees(np.arcsin(RNG.random(2000) * 2 - 1))
    ratio = {}
    for level in (4, 5, 6):
        ix = MeshIndex(SRA, SDEC, SMAG, level=level)
        ix.count_batch(ra, dec, 10.5468)
        cells, candidates, hits = ix.last_stats
        ratio[level] = candidates / hits
    # every star of the cells on the cap's edge is tested (whole cells read in one stream beat a
    # search of each for the part in the cap's RA window), the cells wholly inside it are not:
    # smaller cells prune closer to the cap
    assert ratio[4] > ratio[5] > ratio[6] and ratio[6] <= 2.0 and ratio[4] <= 5.0


def test_bad_arguments():
    with pytest.raises(ParameterError, match="level = 0 is out of range"):
        Mesh(0)
    with pytest.raises(ParameterError, match="level = 17"):
        Mesh(17)
    with pytest.raises(ParameterError, match=r"\(ra_deg, dec_deg\) = \(10.0, 91.0\)"):
        Mesh(3).locate(10.0, 91.0)
    with pytest.raises(ParameterError, match="cell id 128 is out of range"):
        Mesh(3).bounds(128)
    with pytest.raises(ParameterError, match="radius_deg = 0"):
        Mesh(3).cap_cells(0, 0, 0)
    with pytest.raises(ParameterError, match=r"code \(0, 5, 1\)"):
        Mesh(3).from_code(0, 5, 1)


def test_auto_level_is_the_coarsest_with_at_most_cell_stars_a_cell():
    for n in (0, 100, 5_000, 20_000, 50_000, 10**5, 3 * 10**5, 10**6, 10**8):
        level = auto_level(n, 10.0)
        cells = Mesh(level).n_cells
        assert n <= CELL_STARS * cells or level == MAX_LEVEL
        assert level == 3 or n > CELL_STARS * cells // 4  # one level coarser would hold more
        assert all(auto_level(n, r) == level for r in (1.0, 5.66, 21.0, 90.0))
    assert [auto_level(n, 5.66) for n in (5_000, 20_000, 10**5, 3 * 10**5, 10**6)] == [3, 4, 5, 6, 7]
    with pytest.raises(ParameterError, match="radius_deg = 0"):
        auto_level(1000, 0.0)


@pytest.mark.parametrize("m", [1, 50, 3000, 20000])
def test_brightest_union_equals_per_cone_lists(m):
    # grouped by cell (m >= 64) or not, the union and the counts are those of
    # one brightest-N query per boresight, poles and the RA wrap included
    ix = MeshIndex(SRA, SDEC, SMAG, radius_deg=10.5468)
    rng = np.random.default_rng(m)
    ra, dec = rng.random(m) * 360, np.degrees(np.arcsin(rng.random(m) * 2 - 1))
    ra[:3], dec[:3] = [0.0, 10.0, 359.99][:m], [90.0, -90.0, 0.0][:m]
    off, idx = ix.brightest_batch(ra, dec, 10.5468, 15)
    want = np.zeros(ix.n_stars, bool)
    want[idx] = True
    chosen, counts = ix.brightest_union(ra, dec, 10.5468, 15)
    assert np.array_equal(chosen, want)
    assert np.array_equal(counts, np.diff(off))


def test_cone_batch_into_a_callers_buffer():
    ix = MeshIndex(SRA, SDEC, SMAG, radius_deg=8.0)
    ra, dec = RNG.random(300) * 360, np.degrees(np.arcsin(RNG.random(300) * 2 - 1))
    want_off, want = ix.cone_batch(ra, dec, 8.0)
    for size in (10, want.size, want.size + 50):  # too small: grown; big enough: a view of it
        buf = np.full(size, -1, np.int64)
        off, got = ix.cone_batch(ra, dec, 8.0, out=buf)
        assert np.array_equal(off, want_off) and np.array_equal(got, want)
        assert np.shares_memory(got, buf) == (size >= want.size)


@pytest.mark.slow
@pytest.mark.parametrize("radius", [5.66, 10.5468])
def test_no_star_missed_or_repeated_over_1e5_cones(radius):
    # 1e5 random cones plus pole, equator and RA-wrap centres, each against
    # brute force: the listed stars are inside, distinct, and all of them
    from starsieve.sky.geometry import radec_to_unit
    n = 3000
    ix = MeshIndex(SRA[:n], SDEC[:n], radius_deg=radius)
    rng = np.random.default_rng(int(radius * 100))
    m = 100_000
    ra, dec = rng.random(m) * 360, np.degrees(np.arcsin(rng.random(m) * 2 - 1))
    special = [(0, 90), (0, -90), (123, 90 - 1e-9), (0, 0), (359.9999, 0), (0, 1e-12), (359.99, -45), (90, 0)]
    ra[:len(special)], dec[:len(special)] = np.array(special, float).T
    off, idx = ix.cone_batch(ra, dec, radius, sort=False)
    stars, cos_r = radec_to_unit(SRA[:n], SDEC[:n]), np.cos(np.radians(radius))
    for lo in range(0, m, 2500):
        hi = lo + 2500
        dots = radec_to_unit(ra[lo:hi], dec[lo:hi]) @ stars.T
        inside = dots >= cos_r
        rim = (np.abs(dots - cos_r) < 1e-12).any(axis=1)  # a star on the rim: rounding decides
        got = idx[off[lo]:off[hi]]
        cone = np.repeat(np.arange(hi - lo), np.diff(off[lo:hi + 1]))
        flat = cone * n + got
        assert np.unique(flat).size == flat.size, "a star listed twice in one cone"
        ok = inside.ravel()[flat] | rim[cone]
        assert ok.all(), "a star outside its cone"
        counts = np.diff(off[lo:hi + 1])
        assert np.array_equal(counts[~rim], inside.sum(axis=1)[~rim]), "a star missed"


@pytest.mark.parametrize("radius", [5.66, 10.5468])
def test_cell_caps_answer_exactly_what_the_mesh_index_does(radius):
    # the flight path (cell caps) against the mesh path and brute force: 2e4 random centres plus every
    # cell corner of the table's level (where a cell is farthest from its centre), the poles and RA 0/360
    n = 5000
    plain = MeshIndex(SRA[:n], SDEC[:n], radius_deg=radius)
    caps = MeshIndex(SRA[:n], SDEC[:n], radius_deg=radius)
    level = caps.prepare_caps(radius)
    assert level is not None and caps.caps.level == level
    rng = np.random.default_rng(9)
    ra, dec = rng.random(20_000) * 360, np.degrees(np.arcsin(rng.random(20_000) * 2 - 1))
    mesh = Mesh(level)
    c_ra, c_dec = mesh.vertices(np.arange(mesh.n_cells))
    ra = np.concatenate([ra, c_ra.ravel() % 360.0, [0, 0, 359.9999]])
    dec = np.concatenate([dec, c_dec.ravel(), [90, -90, 0]])
    for r in (radius, radius * 0.6):  # at the table's radius (inner stars untested) and below it
        assert np.array_equal(caps.count_batch(ra, dec, r), plain.count_batch(ra, dec, r))
        a_off, a = caps.cone_batch(ra, dec, r)
        b_off, b = plain.cone_batch(ra, dec, r)
        assert np.array_equal(a_off, b_off) and np.array_equal(a, b)  # the same stars, ascending
        u_off, u = caps.cone_batch(ra[:300], dec[:300], r, sort=False)
        assert np.array_equal(u_off, a_off[:301])
        for k in range(300):
            assert sorted(u[u_off[k]:u_off[k + 1]]) == a[a_off[k]:a_off[k + 1]].tolist()
    sep = angular_separation_deg(SRA[:n], SDEC[:n], 10.0, -20.0)
    assert caps.count_batch([10.0], [-20.0], radius)[0] == np.count_nonzero(sep <= radius)


def test_cell_caps_fall_back_when_too_big_and_grow_a_small_buffer():
    ix = MeshIndex(SRA, SDEC, radius_deg=8.0)
    assert ix.prepare_caps(8.0, max_entries=1000) is None and ix.caps is None
    assert ix.prepare_caps(8.0, level=4) == 4
    ra, dec = RNG.random(300) * 360, np.degrees(np.arcsin(RNG.random(300) * 2 - 1))
    want_off, want = MeshIndex(SRA, SDEC, radius_deg=8.0).cone_batch(ra, dec, 8.0)
    off, got = ix.cone_batch(ra, dec, 8.0, out=np.empty(10, np.int64))
    assert np.array_equal(off, want_off) and np.array_equal(got, want)
    # a larger radius than the table's goes the mesh path, with the same answer
    assert np.array_equal(ix.count_batch(ra, dec, 9.0), MeshIndex(SRA, SDEC).count_batch(ra, dec, 9.0))
    for bad in (0.0, 85.0, float("nan")):
        with pytest.raises(ParameterError):
            ix.prepare_caps(bad)
    with pytest.raises(ParameterError):
        ix.count_batch([float("nan")], [0.0], 8.0)


def _lattice_sky():
    # stars on a 2-deg RA/Dec lattice: many of them exactly on cell edges and quadrant lines
    ra, dec = np.meshgrid(np.arange(0.0, 360.0, 2.0), np.arange(-88.0, 89.0, 2.0))
    return ra.ravel(), dec.ravel()


@pytest.mark.parametrize("sky", ["random", "lattice"])
@pytest.mark.parametrize("half", [(7.5, 7.5), (10.0, 4.0)])
def test_cell_caps_count_true_fields_exactly_as_the_mesh_index_and_brute_force(sky, half):
    sra, sdec = (SRA[:5000], SDEC[:5000]) if sky == "random" else _lattice_sky()
    hx, hy = half
    r = math.degrees(math.atan(math.hypot(math.tan(math.radians(hx)), math.tan(math.radians(hy)))))
    plain, caps = MeshIndex(sra, sdec, radius_deg=r), MeshIndex(sra, sdec, radius_deg=r)
    assert caps.prepare_caps(r, level="coarse") is not None
    rng = np.random.default_rng(4)
    m = 3000
    ra, dec = rng.random(m) * 360, np.degrees(np.arcsin(rng.random(m) * 2 - 1))
    ra[:4], dec[:4] = [0.0, 90.0, 180.0, 359.9999], [90.0, -90.0, 0.0, 45.0]
    roll = rng.random(m) * 360
    got = caps.rect_count_batch(ra, dec, roll, hx, hy)
    assert np.array_equal(got, plain.rect_count_batch(ra, dec, roll, hx, hy))
    xyz = radec_to_unit(sra, sdec)
    b, u, v = sensor_axes(ra[:300], dec[:300], roll[:300])
    for k in range(300):  # brute force over every star
        inside = in_rectangle(xyz, np.broadcast_to(b[k], xyz.shape), np.broadcast_to(u[k], xyz.shape),
                              np.broadcast_to(v[k], xyz.shape), hx, hy)
        assert got[k] == np.count_nonzero(inside)
    # a field wider than the table goes the mesh path, with the same answer
    assert np.array_equal(caps.rect_count_batch(ra, dec, roll, hx + 1, hy), plain.rect_count_batch(ra, dec, roll, hx + 1, hy))


def test_brightness_ordered_caps_give_the_same_brightest_union():
    # step 3's union through a brightness-ordered cell-cap table equals the grouped mesh path, n below and
    # above the stars of a cone, and the table's other queries still answer exactly (sorted ascending)
    ra, dec = RNG.random(30_000) * 360, np.degrees(np.arcsin(RNG.random(30_000) * 2 - 1))
    for n in (1, 15, 400):
        plain = MeshIndex(SRA, SDEC, SMAG, radius_deg=10.5468)
        caps = MeshIndex(SRA, SDEC, SMAG, radius_deg=10.5468)
        assert caps.prepare_caps(10.5468, by="brightness") is not None
        a, ca = plain.brightest_union(ra, dec, 10.5468, n)
        b, cb = caps.brightest_union(ra, dec, 10.5468, n)
        assert np.array_equal(a, b) and np.array_equal(ca, cb)
    assert np.array_equal(caps.cone_batch(ra[:500], dec[:500], 9.0)[1], plain.cone_batch(ra[:500], dec[:500], 9.0)[1])
    assert np.array_equal(caps.count_batch(ra, dec, 10.5468), plain.count_batch(ra, dec, 10.5468))
    with pytest.raises(ParameterError, match="by = 'size'"):
        caps.prepare_caps(5.0, by="size")


def test_step_3_takes_the_same_stars_with_and_without_the_table(embedded_j2000, monkeypatch):
    import importlib

    from starsieve.evaluation.compare import base_catalog
    from starsieve.sky.geometry import random_boresights
    from starsieve import Sensor

    step = importlib.import_module("starsieve.screening.steps.brightest_per_fov")
    base = base_catalog(embedded_j2000, Sensor())
    ra, dec = random_boresights(np.random.default_rng(3), 250_000)
    with_table = step.brightest_per_fov(base, Sensor(), ra, dec)
    monkeypatch.setattr(step, "CAPS_FROM", 10**9)
    without = step.brightest_per_fov(base, Sensor(), ra, dec)
    assert np.array_equal(with_table.catalog.id, without.catalog.id) and with_table.record == without.record


def _toward(ra0, dec0, rho, pa):
    """Directions at distance ``rho`` (deg) from (ra0, dec0) at position angles ``pa`` (deg)."""
    d0, r, p = np.radians(dec0), np.radians(rho), np.radians(pa)
    sd = np.sin(d0) * np.cos(r) + np.cos(d0) * np.sin(r) * np.cos(p)
    a = np.arctan2(np.sin(p) * np.sin(r) * np.cos(d0), np.cos(r) - np.sin(d0) * sd)
    return (ra0 + np.degrees(a)) % 360.0, np.degrees(np.arcsin(np.clip(sd, -1, 1)))


def test_single_precision_counts_are_the_double_tests(monkeypatch):
    """count_batch and cone_batch on an index's single-precision copies (F32_FROM stars and up; lists
    on AVX-512 hosts) give the double test's counts and lists, with stars 1e-9 to 1e-6 deg either side
    of the rim, where single precision alone decides wrongly."""
    rng = np.random.default_rng(7)
    r = 5.66
    ra, dec = rng.random(30000) * 360, np.degrees(np.arcsin(rng.random(30000) * 2 - 1))
    cra, cdec = rng.random(60) * 360, np.degrees(np.arcsin(rng.random(60) * 2 - 1))
    rim = [_toward(cra[k], cdec[k], r + s * off, rng.random(40) * 360)
           for k in range(6) for off in (1e-9, 1e-7, 1e-6) for s in (-1, 1)]
    ra = np.concatenate([ra] + [a for a, _ in rim])
    dec = np.concatenate([dec] + [d for _, d in rim])
    monkeypatch.setattr(mesh, "F32_FROM", 0)
    single = MeshIndex(ra, dec, level=4)
    monkeypatch.setattr(mesh, "F32_FROM", 10**12)
    double = MeshIndex(ra, dec, level=4)
    assert len(single._ix) == 7 and len(double._ix) == 6  # the copies are there, or not
    counts = single.count_batch(cra, cdec, r)
    assert np.array_equal(counts, double.count_batch(cra, cdec, r))
    xyz, c = radec_to_unit(ra, dec), radec_to_unit(cra, cdec)
    assert np.array_equal(counts, (c @ xyz.T >= np.cos(np.radians(r))).sum(axis=1))
    wrong = (c.astype(np.float32) @ xyz.T.astype(np.float32) >= np.float32(np.cos(np.radians(r)))).sum(axis=1)
    assert (wrong[:6] != counts[:6]).any()  # the rim stars need the double test
    for sort in (False, True):  # lists, in the index's order too
        a, b = single.cone_batch(cra, cdec, r, sort=sort), double.cone_batch(cra, cdec, r, sort=sort)
        assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1]) and np.array_equal(np.diff(a[0]), counts)
    roll = rng.random(60) * 360  # true fields too (their sides' rim stars: core/tests, t_index_f32_rect)
    fields = single.rect_count_batch(cra, cdec, roll, 7.5, 5.0)
    assert np.array_equal(fields, double.rect_count_batch(cra, cdec, roll, 7.5, 5.0)) and fields.min() > 0
