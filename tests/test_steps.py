import numpy as np
import pytest

import starsieve
from starsieve import ParameterError, Sensor
from starsieve.screening.steps import brightest_per_fov, close_pairs, magnitude_limit

from conftest import sky


def test_magnitude_limit_inclusive_and_sorted():
    c = sky([1, 2, 3, 4], [0, 0, 0, 0], [5.7, 5.6, 2.0, 5.60001], ids=[1, 2, 3, 4])
    r = magnitude_limit(c, 5.6)
    assert r.catalog.id.tolist() == [3, 2]
    assert r.record == {"mag_limit": 5.6, "input": 4, "kept": 2}


def test_pairs_at_099_and_101_degrees():
    # (0,0)-(0.99,0) is close; (50,0)-(51.01,0) is not
    c = sky([0, 0.99, 50, 51.01], [0, 0, 0, 0], [3, 4, 3, 4], ids=[1, 2, 3, 4])
    for policy in ("fainter-of-pair", "greedy"):
        r = close_pairs(c, 1.0, policy)
        assert r.catalog.id.tolist() == [1, 3, 4], policy
        assert r.record["pairs_closer"] == 1


def test_pair_at_the_pole_across_ra():
    # both 0.5 deg from the pole at opposite RA: 1.0 - eps apart across the pole
    c = sky([0, 180], [89.505, 89.505], [4, 3], ids=[1, 2])
    assert close_pairs(c, 1.0).catalog.id.tolist() == [2]


def test_policies_differ_on_a_chain():
    # A(0) - B(0.8) - C(1.6): A-B and B-C closer than 1 deg, A-C not
    c = sky([0, 0.8, 1.6], [0, 0, 0], [1, 2, 3], ids=[1, 2, 3])
    assert close_pairs(c, 1.0, "fainter-of-pair").catalog.id.tolist() == [1]
    assert close_pairs(c, 1.0, "greedy").catalog.id.tolist() == [1, 3]


def test_equal_magnitudes_break_by_id():
    c = sky([10, 10.5], [0, 0], [3, 3], ids=[9, 4])
    assert close_pairs(c, 1.0).catalog.id.tolist() == [4]


def test_unknown_policy():
    with pytest.raises(ParameterError, match="pair_policy = 'random'"):
        close_pairs(sky([0], [0], [1]), 1.0, "random")


def test_close_pairs_matches_brute_force_on_random_sky():
    rng = np.random.default_rng(3)
    n = 400
    ra, dec = rng.random(n) * 360, np.degrees(np.arcsin(rng.random(n) * 2 - 1))
    c = sky(ra, dec, np.round(rng.random(n) * 6, 1))
    from starsieve.sky.geometry import angular_separation_deg
    sep = angular_separation_deg(ra[:, None], dec[:, None], ra[None], dec[None])
    order = np.lexsort((c.id, c.vmag))
    rank = np.empty(n, int)
    rank[order] = np.arange(n)
    close = (sep < 5.0) & ~np.eye(n, dtype=bool)
    brighter_close = close & (rank[None, :] < rank[:, None])  # [i, j]: j brighter and close to i
    expect_fop = set(c.id[~brighter_close.any(axis=1)])
    kept = np.zeros(n, bool)
    for i in order:
        kept[i] = not (brighter_close[i] & kept).any()
    assert set(close_pairs(c, 5.0, "fainter-of-pair").catalog.id) == expect_fop
    assert set(close_pairs(c, 5.0, "greedy").catalog.id) == set(c.id[kept])


def test_brightest_in_a_known_field():
    # 20 stars within 3 deg of (100, 30) with magnitudes 1..20, plus bright stars far outside
    rng = np.random.default_rng(0)
    ang = rng.random(20) * 2 * np.pi
    r = 3 * rng.random(20)
    ra = 100 + r * np.cos(ang) / np.cos(np.radians(30))
    dec = 30 + r * np.sin(ang)
    mags = np.arange(1, 21, dtype=float)
    c = sky(np.r_[ra, 300, 250], np.r_[dec, -30, 60], np.r_[mags, 0.5, 0.6], ids=np.arange(1, 23))
    s = Sensor(stars_per_fov=15)
    res = brightest_per_fov(c, s, np.array([100.0]), np.array([30.0]))
    assert sorted(res.catalog.id.tolist()) == list(range(1, 16))
    assert res.record["fields_with_fewer_than_n"] == 0


def test_pole_straddling_field():
    # boresight 3 deg from the north pole; stars on the far side of the pole are in the field
    c = sky([0, 180, 180, 90], [89.0, 85.0, 80.0, 70.0], [3, 2, 1, 0], ids=[1, 2, 3, 4])
    s = Sensor(stars_per_fov=2, min_stars=1)
    res = brightest_per_fov(c, s, np.array([0.0]), np.array([87.0]))
    # in the 10.55 deg circle: ids 1 (2 deg), 2 (8 deg); 3 is 13 deg away, 4 is 25 deg away
    assert sorted(res.catalog.id.tolist()) == [1, 2]
    assert res.record["fields_with_fewer_than_n"] == 0


def test_union_over_fields_and_short_fields():
    c = sky([0, 1, 2, 180], [0, 0, 0, 0], [1, 2, 3, 4], ids=[1, 2, 3, 4])
    res = brightest_per_fov(c, Sensor(stars_per_fov=2, min_stars=1), np.array([0.0, 180.0]), np.array([0.0, 0.0]))
    assert sorted(res.catalog.id.tolist()) == [1, 2, 4]
    assert res.record["fields_with_fewer_than_n"] == 1


def test_isolation_drops_stars_with_a_detectable_neighbour():
    from starsieve.screening.steps import isolation

    from conftest import sky

    # 1: a neighbour 2' away at V 6.5 (detectable); 2: a neighbour 2' away at V 8 (too faint); 3: alone;
    # 4: a neighbour 4' away (outside 3')
    src = sky([10, 10, 50, 50, 90, 130, 130], [0, 2 / 60, 0, 2 / 60, 0, 0, 4 / 60],
              [4.0, 6.5, 4.0, 8.0, 4.0, 4.0, 6.0], ids=[1, 11, 2, 12, 3, 4, 14])
    nav = src.take([0, 2, 4, 5])
    got = isolation(nav, src, 3.0, 7.0)
    assert got.catalog.id.tolist() == [2, 3, 4] and got.record["kept"] == 3 and got.record["input"] == 4
    assert isolation(nav, src, 5.0, 7.0).catalog.id.tolist() == [2, 3]


def test_isolation_in_the_pipeline_comes_after_the_close_pairs(embedded_j2000):
    r = starsieve.screen(embedded_j2000, Sensor(mag_limit=6.0), samples=5000, isolation_arcmin=3.0)
    assert [s.name for s in r.steps] == ["magnitude_limit", "close_pairs", "isolation", "brightest_per_fov"]
    assert r.steps[2].record["neighbour_mag"] == 7.0
    assert len(r.steps[2].catalog) < len(r.steps[1].catalog)
    with pytest.raises(starsieve.StarsieveError, match="isolation_arcmin = -1 is out of range"):
        starsieve.screen(embedded_j2000, Sensor(), samples=100, isolation_arcmin=-1)
