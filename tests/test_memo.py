"""What a pool search's tries share (screening/memo.py), against the work done again from nothing: the grid's
fields restricted to a shallower catalog, a certificate started from a smaller star set's cells, a repair
through the memo."""

import numpy as np
import pytest

from starsieve import Sensor
from starsieve.evaluation.compare import base_catalog
from starsieve.screening.memo import ScreenMemo, fingerprint
from starsieve.screening.methods.greedy_cover import (covering_fields, greedy_cover_selection, grid_incidence,
                                                      repair_to_certificate)
from starsieve.screening.ranking import selection_rank
from starsieve.sky.certificate import certify, in_shrunk_field

SENSOR = Sensor()


@pytest.fixture(scope="module")
def deep(embedded_j2000):
    base = base_catalog(embedded_j2000, SENSOR.with_mag_limit(6.0))
    return base, np.asarray(base.vmag) > SENSOR.mag_limit


def _pairs(owner, star):
    order = np.lexsort((star, owner))
    return owner[order], star[order]


def test_fields_of_a_shallower_catalog_are_the_deep_ones_restricted(deep):
    base, _ = deep
    memo = ScreenMemo()
    key = ("field", 1)
    o, s, n = memo.fields(base, key, lambda: covering_fields(base, SENSOR, 3.0, 30.0))
    fresh = covering_fields(base, SENSOR, 3.0, 30.0)
    assert n == fresh[2] and np.array_equal(o, fresh[0]) and np.array_equal(s, fresh[1])
    shallow = base.take(np.flatnonzero(np.asarray(base.vmag) <= 5.3))
    called = []
    o2, s2, n2 = memo.fields(shallow, key, lambda: called.append(1) or covering_fields(shallow, SENSOR, 3.0, 30.0))
    want = covering_fields(shallow, SENSOR, 3.0, 30.0)
    assert not called and n2 == want[2]
    assert np.array_equal(o2, want[0]) and np.array_equal(s2, want[1])  # the same pairs in the same order
    # the same stars in another order: the pairs are the same ones, star indices ascending in each field again
    shuffled = shallow.take(np.random.default_rng(3).permutation(len(shallow)))
    o3, s3, _ = memo.fields(shuffled, key, lambda: called.append(1) or covering_fields(shuffled, SENSOR, 3.0, 30.0))
    want3 = covering_fields(shuffled, SENSOR, 3.0, 30.0)
    assert not called and np.array_equal(o3, want3[0]) and np.array_equal(s3, want3[1])


def test_a_catalog_the_first_does_not_hold_is_computed_afresh(deep, embedded_j2000):
    base, _ = deep
    memo = ScreenMemo()
    shallow = base.take(np.flatnonzero(np.asarray(base.vmag) <= 5.0))
    memo.fields(shallow, "k", lambda: covering_fields(shallow, SENSOR, 3.0, 30.0))
    called = []
    got = memo.fields(base, "k", lambda: called.append(1) or covering_fields(base, SENSOR, 3.0, 30.0))
    assert called == [1]
    want = covering_fields(base, SENSOR, 3.0, 30.0)
    assert all(np.array_equal(a, b) for a, b in zip(_pairs(*got[:2]), _pairs(*want[:2])))
    assert grid_incidence(base, SENSOR, 3.0, 30.0, "rectangle", "field", None, None, None, memo)[2] == want[2]


def test_a_grown_certificate_decides_as_a_fresh_one(deep):
    """Cells that proved k for fewer stars prove it for more: the certificate grown from them reaches the
    fresh one's outcome, its bound a lower bound of the fresh one's, its witnesses real attitudes."""
    base, pool = deep
    small = greedy_cover_selection(base, SENSOR, tolerance_deg=3.0, roll_step_deg=30.0, pool=pool,
                                   lower_bound=False).catalog
    k = 3
    cells = []
    first = certify(small, SENSOR, min_stars=k, cells_out=cells)
    assert first["outcome"] == "refuted"  # the grid's cover alone does not prove 3
    rank = np.argsort(np.argsort(np.asarray(base.vmag), kind="stable"), kind="stable")
    for extra in (200, 2000):  # more stars: still refuted, then proved
        ids = set(small.id.tolist())
        more = [i for i in np.argsort(rank) if base.id[i] not in ids][:extra]
        grown_cat = base.take(np.sort(np.r_[np.flatnonzero(np.isin(base.id, small.id)), more]))
        grown = certify(grown_cat, SENSOR, min_stars=k, grown_from=cells[0])
        fresh = certify(grown_cat, SENSOR, min_stars=k)
        assert grown["outcome"] == fresh["outcome"]
        assert grown["certified_min"] <= fresh["certified_min"]
        xyz = grown_cat.unit_vectors()
        for w in grown["witnesses"]:
            inside = in_shrunk_field(xyz, SENSOR, w["ra_deg"], w["dec_deg"], w["roll_deg"], 0.0)
            assert int(inside.sum()) == w["stars"] < k
    assert fresh["outcome"] == "proved"
    with pytest.raises(ValueError):
        certify(small.take(np.arange(10)), SENSOR, min_stars=k, grown_from=cells[0])  # fewer stars: refused
    with pytest.raises(ValueError):
        certify(base, SENSOR, min_stars=k + 1, grown_from=cells[0])  # another minimum: refused


def test_the_memo_certifies_a_star_set_once(deep, monkeypatch):
    base, _ = deep
    import starsieve.screening.memo as memo_module

    calls = []
    real = memo_module.certify
    monkeypatch.setattr(memo_module, "certify", lambda *a, **kw: calls.append(1) or real(*a, **kw))
    memo = ScreenMemo()
    sub = base.take(np.arange(0, len(base), 2))
    a, key = memo.certify(sub, SENSOR, 3)
    b, key2 = memo.certify(base.take(np.arange(0, len(base), 2)), SENSOR, 3)  # the same stars, a new object
    assert a is b and key == key2 and calls == [1]
    memo.certify(sub, SENSOR, 4)
    assert calls == [1, 1]  # another minimum: another certificate
    assert fingerprint(sub) != fingerprint(base)


def test_a_repair_through_a_shared_memo_is_the_repair_alone(deep):
    """Two repairs of one cover through one memo (the second certifying nothing again) keep the stars a repair
    alone keeps, and prove what a fresh certificate proves."""
    base, pool = deep
    cover = greedy_cover_selection(base, SENSOR, tolerance_deg=3.0, roll_step_deg=30.0, pool=pool, lower_bound=False)
    kept = np.isin(base.id, cover.catalog.id)
    rank = selection_rank(base, pool)
    alone, cert_alone, added_alone = repair_to_certificate(base, kept, rank, SENSOR, 3)
    memo = ScreenMemo()
    first, _, _ = repair_to_certificate(base, kept, rank, SENSOR, 3, memo=memo)
    n_certs = len(memo._certs)
    second, cert, added = repair_to_certificate(base, kept, rank, SENSOR, 3, memo=memo)
    assert len(memo._certs) == n_certs  # every certificate of the second was the first's
    assert np.array_equal(alone, first) and np.array_equal(first, second) and added == added_alone
    fresh = certify(base.take(np.flatnonzero(second)), SENSOR, min_stars=3)
    assert cert["outcome"] == fresh["outcome"] == "proved" and 3 <= cert["certified_min"] <= fresh["certified_min"]
