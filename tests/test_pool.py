"""The deeper pool (--pool-mag) and greedy-cover's identification objective and certificate repair."""

import numpy as np
import pytest

from starsieve import Sensor
from starsieve.evaluation.compare import base_catalog
from starsieve.screening.methods import select
from starsieve.screening.methods.greedy_cover import covering_fields, detection_fields, greedy_cover_selection
from starsieve.screening.pipeline import screen
from starsieve.screening.steps.brightest_per_fov import pool_fill
from starsieve.sky.certificate import certify
from starsieve.sky.fields import FieldIndex
from starsieve.sky.geometry import random_boresights
from starsieve.errors import ParameterError, StarsieveError
from conftest import HIP, need

SENSOR = Sensor()


@pytest.fixture(scope="module")
def deep(embedded_j2000):
    """Steps 1-2 down to V 6.0; the pool is what lies below the 5.6 limit."""
    base = base_catalog(embedded_j2000, SENSOR.with_mag_limit(6.0))
    return base, np.asarray(base.vmag) > SENSOR.mag_limit


@pytest.fixture(scope="module")
def boresights():
    return random_boresights(np.random.default_rng(11), 50_000)


def _counts(cat, ra, dec, r):
    return FieldIndex(cat.ra_deg, cat.dec_deg, radius_deg=r).count_batch(ra, dec, r)


def test_mc_takes_pool_stars_only_for_fields_short_of_min_stars(deep, boresights):
    base, pool = deep
    ra, dec = boresights
    with_pool = select("mc", base, SENSOR, ra, dec, pool=pool)
    without = select("mc", base.take(np.flatnonzero(~pool)), SENSOR, ra, dec)
    ids = set(with_pool.catalog.id.tolist())
    assert set(without.catalog.id.tolist()) <= ids  # the pool never displaces a star of the limit
    added = ids - set(without.catalog.id.tolist())
    assert added and added <= set(base.id[pool].tolist())
    assert with_pool.record["pool_stars"] == len(added)
    # short: a sampled field whose inscribed circle (inside the true field at every roll) holds
    # fewer than min_stars of the catalog without the pool
    r = SENSOR.inscribed_radius_deg
    short = _counts(without.catalog, ra, dec, r) < SENSOR.min_stars
    assert 0 < short.sum() < 0.1 * ra.size
    # every pool star taken lies in a short field, and each short field is filled as far as the pool allows
    added_cat = base.take(np.flatnonzero(np.isin(base.id, list(added))))
    assert np.all(_counts(added_cat.__class__.from_columns(ra_deg=ra[short], dec_deg=dec[short],
                                                          vmag=np.zeros(short.sum()), epoch_yr=2000.0),
                          added_cat.ra_deg, added_cat.dec_deg, r) > 0)
    have = _counts(with_pool.catalog, ra[short], dec[short], r)
    could = np.minimum(SENSOR.min_stars, _counts(without.catalog, ra[short], dec[short], r) +
                       _counts(base.take(np.flatnonzero(pool)), ra[short], dec[short], r))
    assert np.all(have >= could)


def test_exact_with_a_pool_is_the_limit_of_sampled_filling(deep):
    base, pool = deep
    exact = select("exact", base, SENSOR, pool=pool)
    ids = np.isin(base.id, exact.catalog.id)
    no_pool = np.isin(base.id, select("exact", base.take(np.flatnonzero(~pool)), SENSOR).catalog.id)
    assert np.array_equal(ids & ~pool, no_pool)  # the stars of the limit are the exact set without a pool
    exact_pool = ids & pool
    assert exact.record["pool_stars"] == exact_pool.sum() > 0
    # the same fill rule at sampled boresights, from the same chosen stars, approaches it from below
    sizes = []
    for m in (10_000, 1_000_000):
        ra, dec = random_boresights(np.random.default_rng(m), m)
        sampled = pool_fill(base, SENSOR, no_pool.copy(), pool, ra, dec) & pool
        assert not np.any(sampled & ~exact_pool)
        sizes.append(int(sampled.sum()))
    assert sizes[0] <= sizes[1] and exact_pool.sum() - sizes[1] <= 0.1 * exact_pool.sum()  # 67 of 72 at 1e6


def test_greedy_cover_takes_a_pool_star_only_where_the_limit_falls_short(deep):
    base, pool = deep
    res = greedy_cover_selection(base, SENSOR, tolerance_deg=3.0, roll_step_deg=30.0, pool=pool, lower_bound=False)
    kept = np.isin(base.id, res.catalog.id)
    owner, star, nf = covering_fields(base, SENSOR, 3.0, 30.0)
    main_have = np.bincount(owner[~pool[star]], minlength=nf)
    short = main_have < SENSOR.min_stars
    for s in np.flatnonzero(kept & pool):
        assert short[owner[star == s]].any()
    assert res.record["pool_stars"] == int(np.count_nonzero(kept & pool)) > 0


def test_methods_without_a_pool_refuse_one(deep):
    base, pool = deep
    with pytest.raises(ParameterError, match="cannot draw on a deeper pool"):
        select("lattice", base, SENSOR, pool=pool)


def test_pipeline_pool_closes_the_bright_sky_hole_without_raising_the_limit(embedded_j2000):
    res = screen(embedded_j2000, SENSOR, samples=20_000, pool_mag=6.0)
    assert len(res.rounds) == 1 and res.sensor.mag_limit == SENSOR.mag_limit
    plain = screen(embedded_j2000, SENSOR, samples=20_000)
    assert set(plain.catalog.id.tolist()) <= set(res.catalog.id.tolist())
    assert 0 < len(res.catalog) - len(plain.catalog) < 300
    with pytest.raises(StarsieveError, match="pool_mag"):
        screen(embedded_j2000, SENSOR, samples=100, pool_mag=5.0)


def test_detection_objective_puts_min_stars_among_each_fields_brightest(embedded_j2000, deep):
    base, pool = deep
    d, k = 8, 5
    res = greedy_cover_selection(base, SENSOR, min_stars=k, tolerance_deg=3.0, roll_step_deg=30.0,
                                 objective="detections", detections=d, source=embedded_j2000, pool=pool,
                                 lower_bound=False)
    owner, star, nf = detection_fields(embedded_j2000, base, SENSOR, d, 6.0, 3.0, 30.0)
    assert np.bincount(owner, minlength=nf).max() <= d
    kept = np.isin(base.id, res.catalog.id)
    need = np.minimum(np.bincount(owner, minlength=nf), k)
    have = np.bincount(owner[kept[star]], minlength=nf)
    assert np.all(have >= need)
    # the brightest detections of a field, found by brute force for one field
    ra, dec, roll = 123.4, -41.9, 0.0
    from starsieve.sky.fields import field_members
    seen = embedded_j2000.take(np.flatnonzero(embedded_j2000.vmag <= 6.0))
    _, members = field_members(seen, SENSOR, [ra], [dec], [roll])
    top = members[np.lexsort((members, seen.vmag[members]))][:d]
    assert len(top) == d and seen.vmag[top].max() <= np.sort(seen.vmag[members])[d - 1]


def test_detection_objective_needs_the_source(deep):
    base, _ = deep
    with pytest.raises(ParameterError, match="source"):
        greedy_cover_selection(base, SENSOR, objective="detections")


def test_certified_repair_reaches_its_certificate(deep):
    base, pool = deep
    res = greedy_cover_selection(base, SENSOR, tolerance_deg=3.0, roll_step_deg=30.0, pool=pool,
                                 certified_min=3, lower_bound=False)
    rec = res.record["certified_min"]
    assert rec["passes"] and rec["proved"] >= 3
    again = certify(res.catalog, SENSOR, min_stars=3)
    assert again["passes"] and again["certified_min"] >= rec["proved"]  # the repair's bound: a lower bound
    assert len(res.catalog) > res.record["grid_cover"]  # the 3-degree grid alone did not prove it


def test_pool_auto_stops_when_a_deeper_pool_adds_no_star(tmp_path):
    """A camera said to detect to magnitude 30 over the V <= 8 embedded catalog: every try past 8.0 would hold
    the same stars (about 220 tries); the search tries 8.00 once. The paper's mc does not prove 12 stars
    itself: auto repairs its catalog from the pool until the certificate does, and the build records it."""
    from conftest import cli
    from starsieve.camera import Camera, camera_json_bytes
    from starsieve.io.rundir import open_run

    cam = tmp_path / "cam.json"
    cam.write_bytes(camera_json_bytes(Camera(1024, 1024, 3889.0, detection_limit_mag=30.0)))
    code, out, err = cli("build", "--camera", cam, "--mag-limit", "7.9", "--pool-mag", "auto", "--min-stars", "12",
                         "--samples", "2000", "--stats-samples", "200", "--out", tmp_path / "o")
    tries = [line for line in err.splitlines() if line.startswith("pool to ")]
    assert code == 0 and len(tries) == 1 and tries[0].startswith("pool to band 8.00: "), err
    assert tries[0].endswith("certified 12 (need 12)")
    rep = open_run(tmp_path / "o", "build").report
    rec = rep["steps"][-1]["record"]["certified_min"]
    assert rec["outcome"] == "proved" and sum(rec["added_per_round"]) > 0  # mc's own stars did not prove it
    assert rep["certificate"]["passes"] and rep["parameters"]["pool_mag"] == 8.0


@pytest.mark.parametrize("threshold, faintest_taken", [(5.75, 5.8), (6.3, 6.3), (7.05, 7.1), (7.05, 6.5), (9.0, 8.0)])
def test_pool_auto_finds_the_shallowest_proof_in_few_tries(embedded_j2000, threshold, faintest_taken, capsys):
    """The search, with a screening that proves exactly from ``threshold`` on and whose deepest cover takes
    stars to ``faintest_taken``: it tries the deepest depth, then the faintest star's, then bisects; it returns
    the first depth at or past ``threshold`` (the deepest when none proves) and never tries a depth twice."""
    import math
    from types import SimpleNamespace

    from starsieve.screening.pool_search import POOL_STEP, shallowest_proved_pool

    calls = []

    class Taken(list):
        vmag = np.array([5.0, faintest_taken])

    memos = set()

    def run_screen(pool, depth_steps, extra, certified_min, memo):
        calls.append(pool)
        memos.add(id(memo))
        assert depth_steps.depth >= pool and extra == {} and certified_min == 4  # mc: no bound, repaired
        assert len(memos) == 1  # one memo: the work every try of the search shares
        ok = pool >= threshold - 1e-9
        rec = {"certified_min": {"asked": 4, "proved": 4 if ok else 2, "outcome": "proved" if ok else "refuted"}}
        return SimpleNamespace(steps=[SimpleNamespace(record=rec)], catalog=Taken([0] * int(100 * pool)))

    sensor = Sensor(fov_x_deg=20.0, fov_y_deg=20.0)
    search = shallowest_proved_pool(embedded_j2000, sensor, None, run_screen, "fainter-of-pair")
    pool = search.pool
    assert [t[0] for t in search.tries] == calls
    pools = [round(5.6 + POOL_STEP * k, 3) for k in range(1, 25)]  # the embedded catalog stops at V 8.0
    want = next((p for p in pools if p >= threshold - 1e-9), pools[-1])
    assert pool == want and len(calls) == len(set(calls)) and calls[0] == pools[-1]
    if threshold > 8.0:
        assert calls == [pools[-1]] and "the catalog has no star fainter" in search.stopped
    elif faintest_taken >= threshold:
        assert len(calls) == 2 or (len(calls) == 1 and want == pools[-1])  # the deepest, then its faintest star's
    else:  # the faintest star's depth failed: bisection up to the deepest
        assert len(calls) <= 2 + math.ceil(math.log2(len(pools))), calls
        assert round(want - POOL_STEP, 3) in calls  # the depth before it was tried: it failed


@pytest.mark.slow
@need(HIP)
def test_an_8_deg_field_is_proved_from_hipparcos(tmp_path):
    """Issue 33's first case: an 8x8 deg field, greedy cover repaired to a proof of 4, the pool found by the
    search. With the paper's 1 deg close pairs no depth to V 6.0 proved it (exit 1, 0 stars at the worst
    attitude); the detector's 0.2348 deg keeps the pairs an 8 deg camera separates, and V 7.2 proves 4."""
    from conftest import cli
    from starsieve.io.rundir import open_run

    code, out, err = cli("build", "--catalog", HIP, "--fov", "8x8", "--method", "greedy-cover", "--method-option",
                         "certified_min=4", "--pool-mag", "auto", "--out", tmp_path / "b8")
    assert code == 0, err
    tries = [line for line in err.splitlines() if line.startswith("pool to V ")]
    assert 2 <= len(tries) <= 6 and "proved: at least 4 stars in the true 8x8 field" in out
    rep = open_run(tmp_path / "b8", "build").report
    assert rep["certificate"]["passes"] and rep["certificate"]["certified_min"] >= 4
    assert rep["parameters"]["close_pair_rule"]["min_sep_deg"] == pytest.approx(0.234757)
    pool = rep["parameters"]["pool_mag"]
    assert tries[0].startswith("pool to V 8.60:")  # the deepest first: 3 mag past the limit, no camera
    assert open_run(tmp_path / "b8", "build").catalog.vmag.max() <= pool + 1e-9 and 6.5 < pool < 8.0


def test_a_repaired_step_finds_its_own_stars_when_ids_repeat(embedded_j2000):
    """certified_step finds the step's stars in the base by id and place (rows_of): where two entries share
    an id, as in bigsky, only the one the step chose is marked."""
    from dataclasses import replace

    from starsieve.screening.methods.greedy_cover import rows_of

    base = embedded_j2000.take(np.arange(50))
    ids = np.asarray(base.id).copy()
    ids[7] = ids[3]  # the eighth entry repeats the fourth's id
    base = replace(base, id=ids)
    mask = rows_of(base, base.take(np.array([3, 10, 20])))
    assert np.flatnonzero(mask).tolist() == [3, 10, 20]
    assert np.flatnonzero(rows_of(base, base.take(np.array([7])))).tolist() == [7]
