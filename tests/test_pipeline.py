import numpy as np
import pytest

import starsieve
from starsieve import Sensor, StarsieveError
from starsieve.screening.pipeline import screen
from starsieve.evaluation.record import build_record
from starsieve.report.tables import PAPER

from conftest import BSC5, HIP, need, sky


def test_check_loop_raises_the_limit_until_every_field_has_enough():
    # a sky of bright stars too sparse for 4 per field, filled in by fainter ones
    rng = np.random.default_rng(5)
    n = 6000
    ra, dec = rng.random(n) * 360, np.degrees(np.arcsin(rng.random(n) * 2 - 1))
    mag = np.where(np.arange(n) < 300, 3.0, 6.0)
    c = sky(ra, dec, mag)
    r = screen(c, Sensor(mag_limit=5.5, min_stars=4), samples=2000, seed=1, mag_step=0.25)
    assert [x["mag_limit"] for x in r.rounds] == [5.5, 5.75, 6.0]
    assert r.rounds[0]["fields_below_min_stars"] > 0 and r.rounds[-1]["fields_below_min_stars"] == 0
    assert r.sensor.mag_limit == 6.0


def test_check_loop_gives_up_with_a_clear_error():
    c = sky([0, 90, 180], [0, 0, 0], [1, 2, 3])
    with pytest.raises(StarsieveError, match=r"even with every star of the catalog \(V <= 3.00, 3 stars\) a sampled "
                                             r"15x15 deg field holds only 0 stars"):
        screen(c, Sensor(), samples=100, seed=0)
    many = sky(np.arange(0, 360, 0.5), np.zeros(720), np.linspace(1, 9, 720))
    with pytest.raises(StarsieveError, match=r"no limiting magnitude from 5.6 to 5.61 \(2 rounds of 0.01\) gives "
                                             r"every sampled field 4 stars"):
        screen(many, Sensor(), samples=100, seed=0, mag_step=0.01, max_rounds=2)
    with pytest.raises(StarsieveError, match="no stars to screen"):
        screen(c.take(np.zeros(0, int)), Sensor())
    with pytest.raises(StarsieveError, match="mag_limit = 0.5 keeps no star: the brightest star of the catalog has "
                                             "V = 1.00"):
        screen(c, Sensor(mag_limit=0.5))


def test_same_seed_same_catalog_other_seed_differs(embedded_j2000):
    a = screen(embedded_j2000, Sensor(), samples=3000, seed=42).catalog
    b = screen(embedded_j2000, Sensor(), samples=3000, seed=42).catalog
    c = screen(embedded_j2000, Sensor(), samples=3000, seed=43).catalog
    assert np.array_equal(a.id, b.id)
    assert not np.array_equal(a.id, c.id)


def test_union_grows_with_samples(embedded_j2000):
    small = set(screen(embedded_j2000, Sensor(), samples=2000, seed=0).catalog.id)
    # the larger run's boresights start with the smaller run's, so its union is a superset
    large = set(screen(embedded_j2000, Sensor(), samples=20000, seed=0).catalog.id)
    assert small < large


def paper_run(catalog):
    cat = starsieve.propagate(catalog, 2000.0)
    r = screen(cat, Sensor(), samples=100_000, seed=0)
    params = {"seed": 0}
    return build_record(r, cat, params, 100_000, PAPER["boresight"])


@pytest.mark.parametrize("path", [pytest.param(BSC5, marks=need(BSC5)), pytest.param(HIP, marks=need(HIP))],
                         ids=["bsc5", "hipparcos"])
def test_paper_figures_on_real_catalogs(path):
    rep = paper_run(starsieve.load_catalog(str(path)))
    for k, st in enumerate(rep["steps"]):
        assert st["stars"] == pytest.approx(PAPER["stars"][k], rel=0.02), st["name"]
        f = st["fov"]["circumscribed"]
        lo, hi = PAPER["range"][k]
        assert abs(f["min"] - lo) <= 2 and abs(f["max"] - hi) <= 4, st["name"]
        assert abs(f["mode"] - PAPER["mode"][k]) <= 2
        assert f["share_below_31"] == pytest.approx(PAPER["share_below_31"][k], abs=0.015)
        assert abs(st["around"]["circumscribed"] - PAPER["around"][k]) <= 4
    assert rep["rounds"] == rep["rounds"][:1]  # the paper's case passes the check at once


@pytest.mark.parametrize("min_stars, mag_limit", [(3, 5.6), (7, 5.6), (12, 5.0), (15, 6.5), (15, 8.0)])
def test_check_from_step3_equals_counting_each_field(embedded_j2000, min_stars, mag_limit):
    # the check reads step 3's counts when it can; counting the result's
    # stars in every sampled field gives the same minimum and shortfall (at
    # V <= 8 every field holds N or more, so the check counts)
    from starsieve.sky.fields import FieldIndex
    from starsieve.sky.geometry import random_boresights
    from starsieve.screening.pipeline import _check
    from starsieve.screening.steps import brightest_per_fov, close_pairs, magnitude_limit
    s = Sensor(min_stars=min_stars, mag_limit=mag_limit)
    ra, dec = random_boresights(np.random.default_rng(3), 20000)
    cat = close_pairs(magnitude_limit(embedded_j2000, mag_limit).catalog, s.min_sep_deg, "fainter-of-pair").catalog
    step3 = brightest_per_fov(cat, s, ra, dec)
    r = s.circumscribed_radius_deg
    counts = FieldIndex(step3.catalog.ra_deg, step3.catalog.dec_deg, radius_deg=r).count_batch(ra, dec, r)
    assert _check(step3, s, ra, dec) == (counts.min(), np.count_nonzero(counts < min_stars))


@need(BSC5)
@need(HIP)
def test_the_tie_order_moves_step_2_by_what_the_readme_says():
    from starsieve.screening.steps import close_pairs, magnitude_limit

    got = {}
    for name in ("bsc5", "hipparcos"):
        cat = starsieve.propagate(starsieve.load_catalog(name), 2000.0)
        for label, ids in (("given", cat.id), ("reversed", cat.id.max() + 1 - cat.id)):
            base = magnitude_limit(cat.replace(id=ids), 5.6).catalog
            got[name, label] = len(close_pairs(base, 1.0, "fainter-of-pair").catalog)
    assert got == {("bsc5", "given"): 2737, ("bsc5", "reversed"): 2735, ("hipparcos", "given"): 2742,
                   ("hipparcos", "reversed"): 2741}
