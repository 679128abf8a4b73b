import numpy as np
from hypothesis import example, given, settings, strategies as st

from starsieve.sky.fields import FieldIndex
from starsieve.sky.geometry import angular_separation_deg

RNG = np.random.default_rng(11)
N = 3000
RA = RNG.random(N) * 360
DEC = np.degrees(np.arcsin(RNG.random(N) * 2 - 1))
MAG = np.round(RNG.random(N) * 8, 2)
INDEX = FieldIndex(RA, DEC, MAG)


@settings(max_examples=150, derandomize=True, deadline=None)
@given(st.floats(0, 359.999), st.floats(-90, 90), st.floats(0.1, 45))
@example(0.0, 90.0, 10.5468)
@example(0.0, -90.0, 10.5468)
@example(359.99, 0.0, 5.0)
@example(0.0, 0.0, 45.0)
def test_cone_and_brightest_equal_brute_force(ra, dec, radius):
    sep = angular_separation_deg(RA, DEC, ra, dec)
    truth = np.flatnonzero(sep <= radius)
    off, idx = INDEX.cone_batch([ra], [dec], radius)
    margin = np.abs(sep - radius) < 1e-9  # rim stars: either answer is exact to rounding
    assert set(idx) ^ set(truth) <= set(np.flatnonzero(margin))
    assert np.all(np.diff(idx) > 0)
    assert INDEX.count_batch([ra], [dec], radius)[0] == idx.size
    boff, bidx = INDEX.brightest_batch([ra], [dec], radius, 15)
    expect = idx[np.lexsort((idx, MAG[idx]))][:15]
    assert bidx.tolist() == expect.tolist()


def test_batch_equals_single_queries():
    ra, dec = RNG.random(50) * 360, RNG.random(50) * 180 - 90
    off, idx = INDEX.cone_batch(ra, dec, 8.0)
    for k in range(50):
        assert idx[off[k]:off[k + 1]].tolist() == INDEX.cone_batch([ra[k]], [dec[k]], 8.0)[1].tolist()


def test_empty_index():
    idx = FieldIndex(np.zeros(0), np.zeros(0))
    off, ii = idx.cone_batch([1.0, 2.0], [0.0, 0.0], 5)
    assert off.tolist() == [0, 0, 0] and ii.size == 0


def test_rectangle_counts_in_the_core_equal_the_members_test():
    import starsieve
    from starsieve.sky.fields import field_counts, field_members

    rng = np.random.default_rng(8)
    n = 20000
    cat = starsieve.Catalog.from_columns(ra_deg=rng.uniform(0, 360, n), dec_deg=np.degrees(np.arcsin(rng.uniform(-1, 1, n))),
                                         vmag=rng.uniform(0, 6, n), epoch_yr=2000.0)
    m = 3000
    ra, dec, roll = rng.uniform(0, 360, m), np.degrees(np.arcsin(rng.uniform(-1, 1, m))), rng.uniform(0, 360, m)
    ra[:3], dec[:3] = [0.0, 359.999, 10.0], [90.0, -89.99, 0.0]
    for fov in ((15.0, 15.0), (20.0, 8.0)):
        sensor = starsieve.Sensor(fov_x_deg=fov[0], fov_y_deg=fov[1])
        owner, _ = field_members(cat, sensor, ra, dec, roll)
        assert np.array_equal(field_counts(cat, sensor, ra, dec, roll), np.bincount(owner, minlength=m))
