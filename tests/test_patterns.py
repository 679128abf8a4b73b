"""The scale-free search: four-star patterns keyed by shape (identify/patterns.py, identify/pattern_search.py,
ss_lis.c's pattern pass, ss_patterns.c's check). The table against brute force, the core's check against bad
tables, and both engines on frames of cameras across a field known to 35%."""

import math
from itertools import combinations

import numpy as np
import pytest

import starsieve
from starsieve import _core
from starsieve.camera import Camera, focal_range
from starsieve.identify.patterns import EDGES, EMPTY_KEY, MAX_LOAD, PATTERN_BINS, PatternTable, home_slot


@pytest.fixture(scope="module")
def nav(embedded_j2000):
    return starsieve.screen(embedded_j2000, starsieve.Sensor(fov_x_deg=12.0, fov_y_deg=12.0), samples=20000).catalog


@pytest.fixture(scope="module")
def table_and_image(nav):
    from starsieve.identify.solvers import matcher_image

    cam = Camera.of_field(15.0, width_px=1024, height_px=1024)
    image = matcher_image(nav, cam, {"focal_tolerance": (0.3,)}, True)
    return PatternTable.of_image(image, 10.0, 20.0, 1.0), image


def _key_of(xyz, quad):
    a = sorted(math.acos(min(1.0, float(xyz[quad[p]] @ xyz[quad[q]]))) for p, q in EDGES)
    return sum(min(int(math.floor(a[k] / a[5] * PATTERN_BINS)), PATTERN_BINS - 1) * PATTERN_BINS ** k for k in range(5))


def test_every_pattern_sits_under_its_own_key_and_is_found_by_its_probe(table_and_image):
    from starsieve.io.export.image import decode_image

    pt, image = table_and_image
    xyz = decode_image(image)[1]["xyz"]
    used = np.flatnonzero(pt.keys != EMPTY_KEY)
    # the fewest slots that leave the table at most MAX_LOAD full
    assert used.size == pt.patterns and MAX_LOAD * (1 << pt.bits) / 2 < pt.patterns <= MAX_LOAD * (1 << pt.bits)
    rng = np.random.default_rng(3)
    for slot in rng.choice(used, 300, replace=False):
        quad = [int(s) for s in pt.stars[slot]]
        assert quad == sorted(quad) and len(set(quad)) == 4
        assert int(pt.keys[slot]) == _key_of(xyz, quad)  # the key is the shape, recomputed by hand
        assert slot in pt.lookup(int(pt.keys[slot]))  # its probe from the home slot reaches it
        assert (slot - home_slot(int(pt.keys[slot]), pt.bits)) % (1 << pt.bits) <= pt.longest_run


def test_a_disk_of_six_stars_gives_its_fifteen_patterns(table_and_image):
    """Brute force: the six brightest stars within the narrowest scale's disk of some lattice point are four at a
    time all in the table (the table is the union of such disks)."""
    from starsieve.identify.patterns import DISK_FILL, DISK_STARS
    from starsieve.io.export.image import decode_image

    pt, image = table_and_image
    a = decode_image(image)[1]
    xyz, mag = a["xyz"], a["vmag"]
    have = {tuple(int(s) for s in row) for row in pt.stars[pt.keys != EMPTY_KEY]}
    rho = math.radians(DISK_FILL * 0.5 * 10.0)
    from starsieve.sky.geometry import lattice_for_spacing, radec_to_unit
    from starsieve.identify.patterns import LATTICE_SPACING

    cra, cdec = lattice_for_spacing(LATTICE_SPACING * math.degrees(rho))
    centres = radec_to_unit(cra, cdec)
    for c in centres[:: max(1, len(centres) // 40)]:
        inside = np.flatnonzero(xyz @ c >= math.cos(rho))
        if inside.size < 4:
            continue
        top = inside[np.lexsort((inside, mag[inside]))][:DISK_STARS]
        for q in combinations(sorted(int(s) for s in top), 4):
            assert q in have


def _bad(table, change):
    data, bits, run, n, lo, hi = table.core_table()
    arr = np.frombuffer(data, np.uint32).copy()
    out = change(arr, bits, run, n)
    return (arr.tobytes(), bits, out.get("run", run), out.get("n", n), out.get("lo", lo), hi)


def test_the_core_refuses_a_bad_table(table_and_image):
    pt, image = table_and_image
    _core.image_handle(image, pt.core_table())  # the good one is taken
    slots = 1 << pt.bits
    used = int(np.flatnonzero(pt.keys != EMPTY_KEY)[0])

    def key_too_big(a, bits, run, n):
        a[used] = PATTERN_BINS ** 5
        return {}

    def record_past_the_stars(a, bits, run, n):
        a[slots + 4 * used + 3] = 10 ** 6
        return {}

    def records_not_ascending(a, bits, run, n):
        a[slots + 4 * used], a[slots + 4 * used + 1] = a[slots + 4 * used + 1], a[slots + 4 * used]
        return {}

    def run_understated(a, bits, run, n):
        return {"run": 0} if run > 0 else {"n": n + 1}

    def count_wrong(a, bits, run, n):
        return {"n": n - 1}

    def moved_before_home(a, bits, run, n):  # a pattern moved to an empty slot just before its home
        h = home_slot(int(a[used]), bits)
        free = (h - 1) % slots
        if a[free] != EMPTY_KEY:
            return {"n": n + 1}
        a[free], a[used] = a[used], EMPTY_KEY
        a[slots + 4 * free: slots + 4 * free + 4] = a[slots + 4 * used: slots + 4 * used + 4]
        return {}

    def fields_out_of_range(a, bits, run, n):
        return {"lo": 0.01}

    for change in (key_too_big, record_past_the_stars, records_not_ascending, run_understated, count_wrong,
                   moved_before_home, fields_out_of_range):
        with pytest.raises(_core.CoreError, match="status"):
            _core.image_handle(image, _bad(pt, change))
    with pytest.raises(_core.CoreError):
        _core.image_handle(image, (b"\0" * 20, 4, 0, 1, 10.0, 20.0))  # too short for 2^4 slots


def _frames_and_solvers(nav, embedded_j2000, fov, n, seed):
    from starsieve.identify.frames import Detection
    from starsieve.identify.simulate import simulate_frames
    from starsieve.identify.solvers import Solver

    f0, tol = focal_range(15.0, 0.35, 1024)
    search = Camera.of_field(15.0, width_px=1024, height_px=1024).replace(focal_px=f0)
    cam = Camera.of_field(fov, width_px=1024, height_px=1024)
    frames = simulate_frames(embedded_j2000, cam, Detection(), n, seed=seed)
    return cam, frames, {e: Solver(nav, search, "builtin", engine=e, patterns=True, focal_tolerance=(tol,))
                         for e in ("c", "python")}


@pytest.mark.parametrize("fov", [10.0, 14.0, 20.0])
def test_cameras_across_the_range_are_solved_alike_by_both_engines(nav, embedded_j2000, fov):
    """Frames of 10, 14 and 20 deg cameras, the field given as 15 deg +- 35%: the pattern search solves as many as
    the search told the true field does (100 frames each: 73 / 73, 99 / 99, 100 / 100 when measured), at
    their own scale, none wrong, and the C core and the Python reference match the same stars."""
    from starsieve.identify.score import score
    from starsieve.identify.solvers import Solver

    cam, frames, solvers = _frames_and_solvers(nav, embedded_j2000, fov, 100, seed=int(fov))
    res = {"c": solvers["c"].solve_frames(frames)}
    sc = score(frames, res["c"], nav.id)
    known = score(frames, Solver(nav, cam, engine="c", focal_tolerance=(0.01,)).solve_frames(frames), nav.id)
    assert sc["false"] == 0 and sc["available"] >= known["available"] - 2 and sc["available"] >= 60, (sc, known)
    res["python"] = [solvers["python"].solve(frames.x[lo:hi], frames.y[lo:hi], frames.mag[lo:hi])
                     for lo, hi in zip(frames.offsets[:20], frames.offsets[1:21])]
    for a, b in zip(res["c"], res["python"]):
        assert a["solved"] == b["solved"] and np.array_equal(a["ids"], b["ids"])
        if a["solved"]:
            assert abs(a["focal_px"] / cam.focal_px - 1.0) < 2e-3
            assert abs(a["focal_px"] / b["focal_px"] - 1.0) < 1e-6


def test_random_centroids_are_never_solved_by_the_pattern_search(nav, embedded_j2000):
    _, _, solvers = _frames_and_solvers(nav, embedded_j2000, 14.0, 1, seed=1)
    rng = np.random.default_rng(17)
    for k in range(30):
        n = int(rng.integers(4, 40))
        x, y, mag = rng.uniform(-512, 512, n), rng.uniform(-512, 512, n), np.sort(rng.uniform(2, 6, n))
        for e, s in solvers.items():
            if e == "python" and k >= 3:
                continue
            r = s.solve(x, y, mag)
            assert not r["solved"] and not r["ids"].any()


def test_a_corrupted_table_is_refused_or_searched_safely(nav, table_and_image):
    """Random words of a good table overwritten (keys, records, counts): the core either refuses it or, where what
    is left is still a table, searches with it and returns; never a crash, never a read past its arrays."""
    from starsieve.identify.solvers import Solver

    pt, image = table_and_image
    data, bits, run, n, lo, hi = pt.core_table()
    good = np.frombuffer(data, np.uint32)
    solver = Solver(nav, Camera.of_field(15.0, width_px=1024, height_px=1024), engine="c", patterns=True,
                    focal_tolerance=(0.3,))  # its image is table_and_image's: the same stars, camera and options
    assert solver.backend.m.image == image
    rng = np.random.default_rng(5)
    refused = taken = 0
    for _ in range(40):
        bad = good.copy()
        where = rng.integers(0, bad.size, int(rng.integers(1, 6)))
        bad[where] = rng.choice([0, 1, PATTERN_BINS ** 5 - 1, EMPTY_KEY, int(rng.integers(0, 2 ** 32))], where.size)
        try:
            handle = _core.image_handle(image, (bad.tobytes(), bits, run, n, lo, hi))
        except _core.CoreError:
            refused += 1
            continue
        taken += 1
        solver.backend.m.handle = handle  # the search on what the check let through
        r = solver.solve(rng.uniform(-500, 500, 20), rng.uniform(-500, 500, 20), np.arange(20.0))
        assert not r["solved"]
    assert refused >= 20  # most corruptions break a check
