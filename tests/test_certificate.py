"""The certificate of the true field against brute force (docs/certificate.md)."""

import math

import numpy as np
import pytest

import starsieve
from starsieve.screening.steps import magnitude_limit
from starsieve.sky.certificate import (cell_radius_deg, certificate_grid, certify, fewest_over_roll,
                                       in_shrunk_field)
from starsieve.sky.fields import field_counts, field_members
from starsieve.sky.geometry import fibonacci_lattice, in_rectangle, radec_to_unit, sensor_axes

from conftest import cli, sky

SENSOR = starsieve.Sensor()


@pytest.fixture(scope="module")
def bright(embedded_j2000):
    return magnitude_limit(embedded_j2000, 5.6).catalog


def _uniform(rng, n):
    return rng.uniform(0.0, 360.0, n), np.degrees(np.arcsin(rng.uniform(-1.0, 1.0, n)))


def test_every_direction_lies_within_its_cells_radius():
    rng = np.random.default_rng(3)
    for cell in (3.0, 1.0):
        ra_lo, ra_hi, dec_lo, dec_hi = certificate_grid(cell)
        ra_c, dec_c, rho = cell_radius_deg(ra_lo, ra_hi, dec_lo, dec_hi)
        assert rho.max() <= cell + 1e-9
        ra, dec = _uniform(rng, 20_000)
        # the cell of each direction: its row, then its place in the row
        rows = np.unique(dec_lo)
        row = np.searchsorted(rows, dec, side="right") - 1
        first = np.searchsorted(dec_lo, rows[row])
        n_in_row = np.bincount(np.searchsorted(rows, dec_lo), minlength=rows.size)[row]
        k = first + np.minimum((ra / (360.0 / n_in_row)).astype(int), n_in_row - 1)
        assert np.all((ra_lo[k] <= ra) & (ra <= ra_hi[k]) & (dec_lo[k] <= dec) & (dec <= dec_hi[k]))
        cosd = np.clip(np.einsum("ij,ij->i", radec_to_unit(ra, dec), radec_to_unit(ra_c[k], dec_c[k])), -1, 1)
        assert np.all(np.degrees(np.arccos(cosd)) <= rho[k] + 1e-9)


def test_minimum_over_roll_matches_a_dense_roll_sweep(bright):
    rng = np.random.default_rng(1)
    ra, dec = _uniform(rng, 400)
    ra, dec = np.r_[ra, 52.52], np.r_[dec, -50.75]  # the hole of the paper's sky
    fewest, roll = fewest_over_roll(bright, SENSOR, ra, dec)
    rolls = np.arange(0.0, 90.0, 0.05)
    swept = field_counts(bright, SENSOR, np.repeat(ra, rolls.size), np.repeat(dec, rolls.size),
                         np.tile(rolls, ra.size)).reshape(ra.size, -1).min(axis=1)
    assert np.all(fewest <= swept)
    assert np.mean(fewest == swept) > 0.99  # the sweep misses only the narrowest dips
    assert np.array_equal(field_counts(bright, SENSOR, ra, dec, roll), fewest)  # reached at the roll returned
    assert fewest[-1] == 1


@pytest.mark.parametrize("fov", ["15x15", "20x12"])
def test_the_bound_holds_at_random_attitudes_in_each_cell(bright, fov):
    fx, fy, _ = starsieve.sensor.parse_fov(fov)
    sensor = starsieve.Sensor(fov_x_deg=fx, fov_y_deg=fy)
    rng = np.random.default_rng(7)
    ra_lo, ra_hi, dec_lo, dec_hi = certificate_grid(2.0)
    pick = rng.choice(ra_lo.size, 300, replace=False)
    ra_c, dec_c, rho = cell_radius_deg(ra_lo[pick], ra_hi[pick], dec_lo[pick], dec_hi[pick])
    bound, _ = fewest_over_roll(bright, sensor, ra_c, dec_c, 2.0 * np.sin(np.radians(rho) / 2.0))
    per = 40
    cell = np.repeat(np.arange(pick.size), per)
    ra = rng.uniform(ra_lo[pick][cell], ra_hi[pick][cell])
    dec = np.degrees(np.arcsin(rng.uniform(np.sin(np.radians(dec_lo[pick][cell])),
                                           np.sin(np.radians(dec_hi[pick][cell])))))
    roll = rng.uniform(0.0, 360.0, cell.size)
    counts = field_counts(bright, sensor, ra, dec, roll)
    assert np.all(counts >= bound[cell])
    # not vacuous: cells 2 deg across shrink the field by about 2 deg a side, and the bound keeps
    # about half of what the attitudes hold
    assert np.median(bound / counts.reshape(-1, per).min(axis=1)) >= 0.4


def test_shrunk_field_without_margin_is_the_true_field(bright):
    xyz = bright.unit_vectors()
    for ra, dec, roll in ((10.0, 20.0, 33.0), (250.0, -70.0, 101.0), (123.4, 89.5, 0.0)):
        owner, star = field_members(bright, SENSOR, [ra], [dec], [roll])
        assert np.array_equal(np.flatnonzero(in_shrunk_field(xyz, SENSOR, ra, dec, roll, 0.0)), star)
        smaller = in_shrunk_field(xyz, SENSOR, ra, dec, roll, 0.5)
        assert smaller.sum() < star.size and np.all(np.isin(np.flatnonzero(smaller), star))


def _lattice_sky(n, hole=None, extra=()):
    ra, dec = fibonacci_lattice(n)
    if hole is not None:
        v = radec_to_unit(ra, dec) @ radec_to_unit(*hole)
        keep = v < math.cos(math.radians(14.0))
        ra, dec = ra[keep], dec[keep]
    ra = np.r_[ra, [e[0] for e in extra]]
    dec = np.r_[dec, [e[1] for e in extra]]
    return sky(ra, dec, np.full(ra.size, 4.0), ids=np.arange(1, ra.size + 1))


def test_a_sky_with_an_attitude_holding_k_minus_one_stars_fails_for_k():
    centre = (100.0, 20.0)
    # three stars near the centre of an otherwise empty 14-degree cap: the field there holds exactly 3
    three = [(100.0, 20.5), (101.0, 19.6), (99.2, 19.8)]
    cat = _lattice_sky(20_000, hole=centre, extra=three)
    assert field_counts(cat, SENSOR, [centre[0]], [centre[1]], [10.0])[0] == 3
    cert = certify(cat, SENSOR, min_stars=4, cell_deg=2.0)
    assert cert["outcome"] == "refuted" and not cert["passes"] and cert["certified_min"] <= 3 and cert["holes"] > 0
    # a witness: a real attitude, counted directly in the true field, holding fewer than 4, within one cell
    w = cert["witnesses"][0]
    assert w["stars"] <= 3 and len(w["ids"]) == w["stars"]
    b, u, v = sensor_axes(np.array([w["ra_deg"]]), np.array([w["dec_deg"]]), np.array([w["roll_deg"]]))
    inside = in_rectangle(cat.unit_vectors(), b[0], u[0], v[0], 7.5, 7.5)
    assert sorted(cat.id[inside].tolist()) == w["ids"]
    away = math.degrees(math.acos(radec_to_unit(w["ra_deg"], w["dec_deg"]) @ radec_to_unit(*centre)))
    assert away <= cert["levels"][0]["rho_max_deg"] + 7.0  # the hole's attitudes lie within the empty cap


def test_a_catalog_that_holds_k_everywhere_is_proved_past_the_finest_cells():
    """Where a short cell's centre holds K, the cell is cut past --finest until it proves K: a dense sky with a
    thin spot is proved, not failed."""
    cat = _lattice_sky(6_000)
    sampled = field_counts(cat, SENSOR, *_uniform(np.random.default_rng(2), 5_000),
                           np.random.default_rng(3).uniform(0, 360, 5_000)).min()
    k = int(sampled) - 1  # the sky holds well above K - 1 everywhere; coarse cells do not prove it
    coarse = certify(cat, SENSOR, min_stars=k, cell_deg=8.0, finest_deg=8.0)
    assert coarse["outcome"] == "proved" and len(coarse["levels"]) > 1  # cut past the finest size to prove it
    assert coarse["levels"][0]["below_min_stars"] > 0


def test_the_paper_catalog_is_refuted_by_a_one_star_attitude(bright):
    from starsieve.screening.pipeline import screen

    paper = screen(bright, SENSOR, samples=20_000, seed=0).catalog
    cert = certify(paper, SENSOR, min_stars=4)
    assert cert["outcome"] == "refuted" and cert["witnesses"][0]["stars"] == 1
    w = cert["witnesses"][0]
    assert abs(w["ra_deg"] - 52.5) < 1.5 and abs(w["dec_deg"] + 50.8) < 1.5  # the hole of the bright sky


def test_a_cell_left_without_a_decision_is_undecided_never_proved():
    """A sky that holds K everywhere, but a refinement not allowed to go far enough (a budget of 10 cells a
    cut): the short cells are undecided, never counted as proved, and certify exits 3."""
    cat = _lattice_sky(6_000)
    sampled = field_counts(cat, SENSOR, *_uniform(np.random.default_rng(2), 5_000),
                           np.random.default_rng(3).uniform(0, 360, 5_000)).min()
    cert = certify(cat, SENSOR, min_stars=int(sampled) - 1, cell_deg=8.0, finest_deg=8.0, max_cells=10)
    assert cert["outcome"] == "undecided" and not cert["passes"] and cert["n_undecided"] > 0
    assert all(u["bound"] < int(sampled) - 1 for u in cert["undecided"])
    from starsieve.commands.certify import EXIT_OUTCOME

    assert EXIT_OUTCOME == {"proved": 0, "refuted": 1, "undecided": 3}


def test_a_dense_sky_passes_and_the_bound_stays_below_the_sampled_minimum():
    cat = _lattice_sky(8_000)
    cert = certify(cat, SENSOR, min_stars=20, cell_deg=1.0)
    assert cert["passes"] and cert["levels"][0]["below_min_stars"] == 0
    rng = np.random.default_rng(5)
    ra, dec = _uniform(rng, 20_000)
    sampled = field_counts(cat, SENSOR, ra, dec, rng.uniform(0, 360, ra.size)).min()
    assert 20 <= cert["certified_min"] <= sampled


def test_refinement_tightens_the_bound_of_the_paper_catalog(bright):
    coarse = certify(bright, SENSOR, min_stars=4, cell_deg=1.0, finest_deg=1.0)
    fine = certify(bright, SENSOR, min_stars=4, cell_deg=1.0, finest_deg=0.125)
    assert fine["holes"] and fine["certified_min"] >= coarse["certified_min"]
    assert [lv["cell_deg"] for lv in fine["levels"]] == [1.0, 0.5, 0.25, 0.125]
    # the paper's hole: the true field near (52.5, -50.8) holds one star at V <= 5.6
    assert fine["certified_min"] <= 1



def _printed_witnesses(text):
    import re

    return [(float(a), float(b), float(c), int(n)) for a, b, c, n in
            re.findall(r"RA (\S+) Dec (\S+) roll (\S+): (\d+) stars?", text)]


def test_a_printed_witness_holds_what_it_prints(built):
    """Every witness certify prints, counted again at the attitude as printed, holds the stars printed (a
    witness rounded to 1e-3 deg of roll once held 4 where it said 3: its 3-star stretch was 7e-6 deg wide)."""
    from starsieve.io.rundir import open_run
    from starsieve.sky.certificate import in_shrunk_field

    build = open_run(built[0])
    code, out, _ = cli("certify", built[0], "--min-stars", "5")
    assert code == 1
    shown = _printed_witnesses(out)
    assert shown
    xyz = build.catalog.unit_vectors()
    for ra, dec, roll, n in shown:
        assert int(np.count_nonzero(in_shrunk_field(xyz, build.sensor, ra, dec, roll, 0.0))) == n < 5


def test_certify_for_a_camera_proves_its_detector_and_counts_witnesses_on_it(built, tmp_path):
    """A camera whose principal point is off the centre and whose lens has k1 0.1: the proof runs over the
    largest rectangle its detector sees whole, smaller than its pinhole's, and every witness is counted on the
    detector through the lens."""
    from starsieve.camera import Camera, camera_json_bytes
    from starsieve.io.rundir import open_run
    from starsieve.sky.certificate import on_detector

    cam = Camera.of_field(15.0, width_px=1024, height_px=1024).replace(cx_px=12.0, cy_px=-8.0, k1=0.1)
    fx, fy = cam.inscribed_field_deg()
    assert fx < cam.fov_x_deg and fy < cam.fov_y_deg  # pincushion: the corners see further, the edges less
    # its rectangle lies inside what the detector sees: every point of the rectangle's edge lands on it
    t = np.linspace(-1, 1, 201)
    ux, uy = np.tan(np.radians(fx / 2)), np.tan(np.radians(fy / 2))
    edge = np.concatenate([np.stack([t * ux, np.full_like(t, s * uy)], 1) for s in (-1, 1)] +
                          [np.stack([np.full_like(t, s * ux), t * uy], 1) for s in (-1, 1)])
    d = np.column_stack([edge, np.ones(len(edge))])
    assert cam.project(d / np.linalg.norm(d, axis=1, keepdims=True))[2].all()
    (tmp_path / "cam.json").write_bytes(camera_json_bytes(cam))
    code, out, _ = cli("certify", built[0], "--camera", tmp_path / "cam.json", "--min-stars", "5", "--json",
                       tmp_path / "c.json")
    assert code == 1 and "1024 x 1024 px detector, 15.0000 x 15.0000 deg (as calibrated, through its lens: the 32-edge polygon" in out
    build = open_run(built[0])
    xyz = build.catalog.unit_vectors()
    for ra, dec, roll, n in _printed_witnesses(out):
        assert int(np.count_nonzero(on_detector(xyz, cam, ra, dec, roll))) == n < 5
    doc = __import__("json").loads((tmp_path / "c.json").read_text())
    assert doc["field"]["camera"]["principal_point_px"] == [12.0, -8.0]
