import numpy as np
import pytest

from starsieve import Sensor
from starsieve.sky.geometry import angular_separation_deg, chord_for_angle, in_rectangle, radec_to_unit, sensor_axes
from starsieve.evaluation.visibility import field_counts, pair_database, stars_around, summarize_counts
from starsieve.onboard import pair_section_size

from conftest import sky


def test_summarize_counts_hand_values():
    s = summarize_counts([3, 5, 5, 7, 40, 31, 30], k_max=5, min_stars=4)
    assert (s["min"], s["max"], s["mode"], s["fields"]) == (3, 40, 5, 7)
    assert s["mean"] == pytest.approx(121 / 7, abs=1e-4)
    assert s["share_below_31"] == pytest.approx(5 / 7, abs=1e-6)
    assert s["p_at_least"]["4"] == pytest.approx(6 / 7, abs=1e-6) == s["p_at_least_min_stars"]
    assert s["p_at_least"]["1"] == 1.0 and s["percentiles"]["50"] == 7.0


def test_field_counts_equal_brute_force():
    rng = np.random.default_rng(2)
    n = 2000
    ra, dec = rng.random(n) * 360, np.degrees(np.arcsin(rng.random(n) * 2 - 1))
    c = sky(ra, dec, rng.random(n) * 6)
    s = Sensor(fov_x_deg=12, fov_y_deg=20)
    bra, bdec, roll = rng.random(40) * 360, rng.random(40) * 180 - 90, rng.random(40) * 360
    bra[:2], bdec[:2] = 0.0, [90.0, -89.99]
    got = field_counts(c, s, bra, bdec, roll)
    xyz = radec_to_unit(ra, dec)
    for k in range(40):
        sep = angular_separation_deg(ra, dec, bra[k], bdec[k])
        assert got["circumscribed"][k] == np.count_nonzero(sep <= s.circumscribed_radius_deg)
        assert got["inscribed"][k] == np.count_nonzero(sep <= s.inscribed_radius_deg)
        b, u, v = (np.repeat(a, n, 0) for a in sensor_axes(bra[k:k + 1], bdec[k:k + 1], roll[k:k + 1]))
        assert got["rectangle"][k] == np.count_nonzero(in_rectangle(xyz, b, u, v, 6, 10))
    assert np.all(got["inscribed"] <= got["rectangle"]) and np.all(got["rectangle"] <= got["circumscribed"])


def tangent_sky(points):
    """Stars at tangent-plane coordinates (x east, y north) around boresight (0, 0)."""
    from starsieve.sky.geometry import unit_to_radec
    xyz = np.array([[1.0, x, y] for x, y in points])
    ra, dec = unit_to_radec(xyz)
    return sky(ra, dec, np.arange(len(points)), ids=np.arange(1, len(points) + 1))


def test_stars_around_hand_sky_and_roll():
    t7, t8 = np.tan(np.radians(7)), np.tan(np.radians(8))
    # A on the diagonal (9.86 deg out), B 7 deg east, C 8 deg east: all inside the 10.55 deg circle
    c = tangent_sky([(t7, t7), (t7, 0.0), (t8, 0.0)])
    a = stars_around(c, Sensor(), 0.0, 0.0)
    assert a["circumscribed"].tolist() == [0, 1, 2]
    assert a["rectangle"].tolist() == [0, 1]  # C is past the edge at tan 7.5
    a45 = stars_around(c, Sensor(), 0.0, 0.0, roll_deg=45.0)
    assert a45["rectangle"].tolist() == [1, 2]  # turned 45 deg, A leaves through a side, C enters


def test_pair_database_equals_brute_force():
    rng = np.random.default_rng(4)
    n = 300
    ra, dec = rng.random(n) * 360, np.degrees(np.arcsin(rng.random(n) * 2 - 1))
    c = sky(ra, dec, np.zeros(n))
    s = Sensor()
    sep = angular_separation_deg(ra[:, None], dec[:, None], ra[None], dec[None])
    expect = (np.count_nonzero(sep <= s.diagonal_deg) - n) // 2
    got = pair_database(c, s)
    assert got["entries"] == expect and got["bytes_per_entry"] == 4
    assert got["bytes"] == pair_section_size(n, expect, 0.0, s.diagonal_deg) > 4 * expect


def test_pair_database_counts_the_same_as_scipys_dual_tree():
    from scipy.spatial import cKDTree

    rng = np.random.default_rng(5)
    n = 3000
    c = sky(rng.random(n) * 360, np.degrees(np.arcsin(rng.random(n) * 2 - 1)), np.zeros(n))
    tree = cKDTree(c.unit_vectors())
    pairs = (tree.count_neighbors(tree, chord_for_angle(Sensor().diagonal_deg)) - n) // 2
    assert pair_database(c, Sensor())["entries"] == pairs > 0
