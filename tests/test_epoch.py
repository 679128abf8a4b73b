import numpy as np
import pytest

from starsieve import propagate
from starsieve.sky.geometry import angular_separation_deg

from conftest import sky


def one_star(ra, dec, pm_ra, pm_dec, plx=np.nan, epoch=1991.25):
    import starsieve
    return starsieve.Catalog.from_columns(ra_deg=[ra], dec_deg=[dec], vmag=[5.0], pm_ra_mas_per_yr=[pm_ra],
                                          pm_dec_mas_per_yr=[pm_dec], parallax_mas=[plx], epoch_yr=epoch)


def test_small_proper_motion_is_linear():
    # 100 mas/yr in Dec for 8.75 yr = 875 mas north, at RA 10 Dec 20
    c = propagate(one_star(10.0, 20.0, 0.0, 100.0), 2000.0)
    assert (c.dec_deg[0] - 20.0) * 3.6e6 == pytest.approx(875.0, abs=0.01)
    assert c.ra_deg[0] == pytest.approx(10.0, abs=1e-10)
    assert c.epoch_yr == 2000.0


def test_ra_star_motion_includes_cos_dec():
    # pmRA* = 100 mas/yr on the sky at Dec 60: RA changes by 200 mas/yr
    c = propagate(one_star(10.0, 60.0, 100.0, 0.0), 2000.0)
    assert (c.ra_deg[0] - 10.0) * 3.6e6 == pytest.approx(200 * 8.75, rel=1e-5)
    moved = angular_separation_deg(10.0, 60.0, c.ra_deg[0], c.dec_deg[0]) * 3.6e6
    assert moved == pytest.approx(875.0, rel=1e-5)


def test_barnards_star():
    # HIP 87937 (Hipparcos): pmRA* -797.84, pmDE 10326.93 mas/yr, plx 549.01 mas
    c = propagate(one_star(269.45402305, 4.66828815, -797.84, 10326.93, 549.01), 2000.0)
    moved = angular_separation_deg(269.45402305, 4.66828815, c.ra_deg[0], c.dec_deg[0]) * 3600
    assert moved == pytest.approx(np.hypot(797.84, 10326.93) / 1000 * 8.75, rel=2e-3)  # ~90.6 arcsec


def test_backwards_and_roundtrip():
    c = one_star(359.9999, -45.0, 500.0, -300.0, 20.0)
    there = propagate(c, 2050.0)
    back = propagate(there, 1991.25)
    assert angular_separation_deg(c.ra_deg, c.dec_deg, back.ra_deg, back.dec_deg)[0] * 3.6e6 < 0.01
    assert 0 <= there.ra_deg[0] < 360


def test_no_proper_motion_keeps_positions_and_notes_it():
    c = sky([10, 20], [0, 5], [1, 2])
    out = propagate(c, 2025.0)
    assert np.array_equal(out.ra_deg, c.ra_deg) and out.epoch_yr == 2025.0
    assert out.notes[-1]["kind"] == "no_proper_motion"


def test_same_epoch_is_identity():
    c = one_star(10.0, 20.0, 0.0, 100.0, epoch=2000.0)
    assert propagate(c, 2000.0) is c
