import numpy as np
import pytest

from starsieve import Sensor
from starsieve.catalog import Catalog
from starsieve.cli import main
from starsieve.evaluation.compare import base_catalog
from starsieve.sky.geometry import radec_to_unit, random_boresights
from starsieve.screening.methods import select
from starsieve.screening.methods.exact import exact_union
from starsieve.screening.methods.greedy_cover import covering_fields, greedy_cover_selection, lp_lower_bound
from starsieve.evaluation.visibility import field_counts, worst_true_field
from starsieve.sky.mesh import MeshIndex

SENSOR = Sensor()


@pytest.fixture(scope="module")
def base(embedded_j2000):
    return base_catalog(embedded_j2000, SENSOR)


def test_monte_carlo_unions_lie_inside_the_exact_set(base):
    exact = set(select("exact", base, SENSOR).catalog.id.tolist())
    sizes = []
    for m in (1000, 30_000, 300_000):
        ra, dec = random_boresights(np.random.default_rng(m), m)
        mc = set(select("mc", base, SENSOR, ra, dec).catalog.id.tolist())
        assert mc <= exact
        sizes.append(len(mc))
    assert sizes == sorted(sizes) and len(exact) - sizes[-1] < 0.02 * len(exact)


def _ranks(vmag):
    rank = np.empty(len(vmag), np.int64)
    rank[np.lexsort((np.arange(len(vmag)), vmag))] = np.arange(len(vmag))
    return rank


def test_exact_on_a_sky_with_known_answers():
    # star 3 sits exactly under stars 0-2 (brighter): with N = 3 no field can show it;
    # star 4 has only two brighter stars near it, so it is kept; with N = 4 star 3 is kept too
    ra = np.array([10.0, 10.0, 10.0, 10.0, 10.0])
    dec = np.array([0.0, 0.0, 0.0, 0.0, 8.0])
    vmag = np.array([1.0, 2.0, 3.0, 4.0, 5.0])
    xyz = radec_to_unit(ra, dec)
    assert exact_union(xyz, _ranks(vmag), 5.0, 3).tolist() == [True, True, True, False, True]
    assert exact_union(xyz, _ranks(vmag), 5.0, 4).all()
    # a star inside a ring of 8 brighter ones, 1 deg out: the emptiest field of radius 5 that
    # still holds it has it on its rim, centred 5 deg away towards a ring star, and holds
    # that ring star and its two neighbours (45 deg off: 4.3 deg away) but not the next
    # ones (90 deg off: 5.1 deg away): 3 brighter stars, so it is kept iff N >= 4
    ang = np.radians(np.arange(8) * 45.0)
    pts = np.concatenate([radec_to_unit(np.zeros(1), np.zeros(1)), radec_to_unit(np.cos(ang), np.sin(ang))])
    vm = np.array([9.0] + [1.0] * 8)
    for n, kept in ((3, False), (4, True)):
        assert exact_union(pts, _ranks(vm), 5.0, n)[0] == kept, n


def test_exact_equals_dense_sampling_on_a_small_sky():
    # 40 stars in a 24 deg patch, N = 3, r = 5: boresights every ~0.05 deg over the patch
    rng = np.random.default_rng(2)
    ra, dec = rng.random(40) * 24.0, rng.random(40) * 24.0 - 12.0
    vmag = rng.random(40) * 5
    xyz = radec_to_unit(ra, dec)
    exact = exact_union(xyz, _ranks(vmag), 5.0, 3)
    g = np.arange(-6.0, 30.0, 0.05)
    gra, gdec = np.meshgrid(g, np.arange(-18.0, 18.0, 0.05))
    ix = MeshIndex(ra, dec, vmag, level=5)
    off, idx = ix.brightest_batch(gra.ravel() % 360, gdec.ravel(), 5.0, 3)
    dense = np.zeros(40, bool)
    dense[idx] = True
    assert np.array_equal(dense, exact)


def _cat(ra, dec, vmag):
    n = len(ra)
    return Catalog.from_columns(id=np.arange(1, n + 1), ra_deg=np.asarray(ra, float), dec_deg=np.asarray(dec, float),
                                vmag=np.asarray(vmag, float))


def test_true_field_search_finds_a_planted_hole():
    # stars on a 2-deg lattice over the sky except an empty 12-deg square at (100, 20):
    # a 15x15 field centred there, roll 0, holds only the lattice stars outside the hole
    ra, dec = np.meshgrid(np.arange(0.0, 360.0, 2.0), np.arange(-88.0, 89.0, 2.0))
    ra, dec = ra.ravel(), dec.ravel()
    keep = ~((np.abs(ra - 100.0) < 6.1) & (np.abs(dec - 20.0) < 6.1))
    cat = _cat(ra[keep], dec[keep], np.full(keep.sum(), 5.0))
    s = Sensor(mag_limit=6.0)
    fewest, worst = worst_true_field(cat, s, grid_deg=2.0, roll_step_deg=15.0)
    at_hole = field_counts(cat, s, [100.0], [20.0], [0.0], shapes=("rectangle",))["rectangle"][0]
    assert fewest <= at_hole
    # the grid alone would see more: the refinement moved towards the hole
    assert abs(worst[0]["ra_deg"] - 100.0) < 4 and abs(worst[0]["dec_deg"] - 20.0) < 4
    elsewhere = field_counts(cat, s, [250.0], [-30.0], [0.0], shapes=("rectangle",))["rectangle"][0]
    assert fewest < elsewhere


def test_greedy_cover_covers_its_fields_and_the_lp_bounds_it(base):
    k = 4
    res = greedy_cover_selection(base, SENSOR, tolerance_deg=4.0, roll_step_deg=30.0)
    rec = res.record
    assert rec["lp_lower_bound"] <= len(res.catalog) and rec["gap_to_lp"] >= 0
    # every field of its grid holds min(k, what the base holds)
    owner_b, star_b, nf = covering_fields(base, SENSOR, 4.0, 30.0)
    owner_c, _, _ = covering_fields(res.catalog, SENSOR, 4.0, 30.0)
    have_b = np.bincount(owner_b, minlength=nf)
    have_c = np.bincount(owner_c, minlength=nf)
    assert np.all(have_c >= np.minimum(k, have_b))
    # the bound of a problem with every field needing min(k, stars) is at least the largest need
    lb, how = lp_lower_bound(owner_b, star_b, nf, len(base), k, upper=rec["grid_cover"])
    assert how == ("lp" if nf <= 4000 else "dual") and rec["lower_bound_method"] == how
    assert lb == pytest.approx(rec["lp_lower_bound"], abs=1e-3) and lb >= np.minimum(k, have_b).max()


def test_equal_area_keeps_the_brightest_per_cell(base):
    healpy = pytest.importorskip("healpy")
    res = select("equal-area", base, SENSOR, nside=4, per_cell=5)
    pix = healpy.ang2pix(4, res.catalog.ra_deg, res.catalog.dec_deg, lonlat=True, nest=True)
    assert np.bincount(pix).max() <= 5
    allpix = healpy.ang2pix(4, base.ra_deg, base.dec_deg, lonlat=True, nest=True)
    for p in range(0, 192, 17):
        want = np.sort(base.vmag[allpix == p])[:5]
        assert np.allclose(np.sort(res.catalog.vmag[pix == p]), want)


def test_lattice_is_deterministic_and_covers_each_centre(base):
    a = select("lattice", base, SENSOR).catalog
    b = select("lattice", base, SENSOR).catalog
    assert np.array_equal(a.id, b.id) and 0 < len(a) < len(base)


def test_build_with_a_method_and_compare_cli(tmp_path, capsys):
    assert main(["build", "--out", str(tmp_path / "b"), "--method", "exact", "--samples", "2000",
                 "--stats-samples", "500"]) == 0
    out = capsys.readouterr().out
    assert "round 1" in out
    assert main(["compare", "--out", str(tmp_path / "c"), "--methods", "mc,exact,lattice", "--samples", "3000",
                 "--stats-samples", "2000", "--convergence", "1e3,1e4", "--search-grid", "3"]) == 0
    import json
    rep = json.loads((tmp_path / "c" / "compare.json").read_text())
    names = [r["method"] for r in rep["rows"]]
    assert names[:3] == ["mc", "exact", "lattice"]
    assert all(c["subset_of_exact"] for c in rep["convergence"])
    assert main(["compare", "--out", str(tmp_path / "d"), "--methods", "nonsense"]) == 2


@pytest.mark.slow
@pytest.mark.parametrize("sky_name, radius, n_best", [("hipparcos 5.6", 10.5468, 15), ("random 3000", 7.5, 4),
                                                       ("ties", 10.5468, 15), ("ties", 7.5, 4)])
def test_exact_in_c_equals_the_numpy_reference(base, sky_name, radius, n_best):
    from starsieve.screening.ranking import selection_rank

    rng = np.random.default_rng(4)
    if sky_name == "hipparcos 5.6":
        cat = base
    elif sky_name == "random 3000":
        cat = _cat(rng.random(3000) * 360, np.degrees(np.arcsin(rng.random(3000) * 2 - 1)), rng.random(3000) * 6)
    else:  # a coarse grid of equal magnitudes: many ties and exactly meeting circles
        ra, dec = np.meshgrid(np.arange(0, 360, 6.0), np.arange(-84, 85, 6.0))
        cat = _cat(ra.ravel(), dec.ravel(), np.full(ra.size, 4.0))
    xyz, rank = cat.unit_vectors(), selection_rank(cat)
    c = exact_union(xyz, rank, radius, n_best)
    assert np.array_equal(c, exact_union(xyz, rank, radius, n_best, engine="python")) and 0 < c.sum() <= len(cat)
    if sky_name == "random 3000":
        only = rng.random(len(cat)) < 0.3
        assert np.array_equal(exact_union(xyz, rank, radius, n_best, only=only),
                              exact_union(xyz, rank, radius, n_best, only=only, engine="python"))


def test_greedy_cover_names_each_stage_while_it_runs(base):
    """A stage shows as its own bar, at 0 of 1 while it runs (the LP bound can take half a minute), then done."""
    calls = []
    bright = base.take(np.flatnonzero(base.vmag <= 4.5))  # a small sky: the stages, not the cover, are tested
    select("greedy-cover", bright, SENSOR, progress=lambda done, total, stage: calls.append((done, total, stage)))
    stages = [s for _, _, s in calls]
    for name in ("the grid's fields", "the cover", "the LP lower bound"):
        i = stages.index(f"greedy cover: {name}")
        assert calls[i][:2] == (0, 1) and (1, 1, f"greedy cover: {name}") in calls[i:]


def test_the_dual_bound_of_a_large_grid_is_a_bound_and_near_the_lp(base):
    """Past LP_EXACT_FIELDS the bound is the Lagrangian dual's: on a grid the LP still solves (2,000-odd
    fields of 6 deg, rolls every 30 deg), the dual is never above the LP's optimum and within 5% of it."""
    from starsieve.screening.methods.greedy_cover import _dual_bound, greedy_cover
    from starsieve.screening.ranking import selection_rank

    k = 4
    owner, star, nf = covering_fields(base, SENSOR, 6.0, 30.0)
    lp, how = lp_lower_bound(owner, star, nf, len(base), k)
    assert how == "lp" and 1000 < nf <= 4000
    need = np.minimum(np.bincount(owner, minlength=nf), k).astype(float)
    cover = int(greedy_cover(owner, star, nf, len(base), selection_rank(base, np.zeros(len(base), bool)), k).sum())
    dual = _dual_bound(owner, star, nf, len(base), need, cover)
    assert dual <= lp + 1e-6 and dual >= 0.95 * lp, (dual, lp, cover)
