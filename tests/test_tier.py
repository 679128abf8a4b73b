"""The verification tier (build's verify.csv: the stars the camera detects that the navigation catalog lacks)
and the flight image that carries it: the tier is exactly those stars, both engines confirm against it with the
same ids, it adds right matches and no wrong one, and a flight image is checked whole by the C reader."""

import json

import numpy as np
import pytest

import starsieve
from conftest import cli

ARGS = ("--samples", "5000", "--stats-samples", "500")


@pytest.fixture(scope="module")
def tiered(tmp_path_factory):
    """A build of the embedded catalog for a 10 x 10 deg sensor to V 5.6, its tier to V 6.5."""
    out = tmp_path_factory.mktemp("tier") / "nav"
    code, stdout, err = cli("build", *ARGS, "--fov", "10x10", "--verify-mag", "6.5", "--out", out)
    assert code == 0, err
    assert "verification tier:" in stdout and "verify.csv" in stdout
    return out


def test_the_tier_is_every_star_to_its_depth_that_the_catalog_lacks(tiered):
    from starsieve.io.rundir import open_run

    b = open_run(tiered)
    nav, tier = b.catalog, b.verify
    source = starsieve.propagate(starsieve.read_embedded(), 2000.0)
    deep = source.take(np.flatnonzero(source.vmag <= 6.5))
    deep = deep.take(np.lexsort((deep.id, deep.vmag)))  # brightest first
    # brute force: the fainter of every pair closer than the build's close-pair distance goes
    sep = b.report["sensor"]["min_sep_deg"]
    xyz = deep.unit_vectors()
    close = (xyz @ xyz.T) >= np.cos(np.radians(sep))
    fainter = np.triu(close, 1).any(axis=0)
    want = set(deep.id[~fainter].tolist()) - set(nav.id.tolist())
    assert set(tier.id.tolist()) == want and len(tier) == len(want) > 1000
    assert not set(tier.id.tolist()) & set(nav.id.tolist())
    assert float(tier.vmag.max()) <= 6.5
    rec = b.report["verification"]
    assert rec == {"stars": len(tier), "mag": "V", "mag_limit": 6.5, "source": "--verify-mag"}
    assert b.report["outputs"]["verify.csv"]["stars"] == len(tier)


def test_the_tier_defaults_to_the_sensors_depth_and_none_writes_none(tmp_path):
    code, out, err = cli("build", *ARGS, "--out", tmp_path / "a")
    assert code == 0, err
    rec = json.loads((tmp_path / "a" / "report.json").read_text())["verification"]
    # what the camera simulate assumes detects: --mag-limit 5.6 + DETECTION_MARGIN_MAG
    assert rec["mag_limit"] == 6.0 and rec["source"] == "the sensor's detection limit" and rec["stars"] > 0
    code, out, err = cli("build", *ARGS, "--verify-mag", "none", "--out", tmp_path / "b")
    assert code == 0, err
    assert not (tmp_path / "b" / "verify.csv").exists() and "verify.csv" not in out
    assert json.loads((tmp_path / "b" / "report.json").read_text())["verification"]["stars"] == 0


@pytest.mark.parametrize("value", ["nan", "inf", "31", "-3", "deep", ""])
def test_a_bad_verify_mag_is_one_line_and_writes_nothing(tmp_path, value):
    code, out, err = cli("build", *ARGS, "--verify-mag", value, "--out", tmp_path / "x")
    assert code == 2 and "--verify-mag" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "x").exists()


@pytest.fixture(scope="module")
def frames_of(tiered):
    """200 frames of a 10 deg camera seeing to V 6.5, simulated from the whole source."""
    from starsieve.camera import Camera
    from starsieve.identify.frames import Detection
    from starsieve.identify.simulate import simulate_frames

    cam = Camera.of_field(10.0, width_px=1024, height_px=1024, detection_limit_mag=6.5)
    source = starsieve.propagate(starsieve.read_embedded(), 2000.0)
    return cam, simulate_frames(source, cam, Detection(), 200, seed=4)


def test_both_engines_confirm_against_the_tier_with_the_same_ids_and_no_wrong_one(tiered, frames_of):
    from starsieve.identify.score import frame_outcomes
    from starsieve.identify.solvers import Solver
    from starsieve.io.rundir import open_run

    b = open_run(tiered)
    cam, fr = frames_of
    runs = {}
    for tier in (None, b.verify):
        for engine in ("c", "python"):
            s = Solver(b.catalog, cam, engine=engine, verify=tier)
            runs[engine, tier is not None] = s.solve_frames(fr)
    for with_tier in (False, True):
        c, p = runs["c", with_tier], runs["python", with_tier]
        assert all(np.array_equal(a["ids"], q["ids"]) for a, q in zip(c, p))
    outcome = {k: frame_outcomes(fr, v)[0] for k, v in runs.items()}
    for k, v in outcome.items():
        assert np.count_nonzero(v == "false") == 0, k
    plain, tiered_ = runs["c", False], runs["c", True]
    tier_ids = set(b.verify.id.tolist())
    both = [k for k in range(len(fr.offsets) - 1) if plain[k]["solved"] and tiered_[k]["solved"]]
    assert len(both) > 150
    # the tier adds right matches (tier stars), never loses a frame the catalog alone solves
    assert sum(tiered_[k]["matches"] for k in both) > 1.3 * sum(plain[k]["matches"] for k in both)
    assert any(int(i) in tier_ids for k in both for i in tiered_[k]["ids"])
    assert sum(r["solved"] for r in tiered_) >= sum(r["solved"] for r in plain)


def test_a_tier_at_another_epoch_is_refused_by_the_core_and_one_of_3_stars_is_none(tiered):
    from starsieve import _core
    from starsieve.camera import Camera
    from starsieve.identify.solvers import Solver, matcher_image, tier_image
    from starsieve.io.rundir import open_run

    b = open_run(tiered)
    cam = Camera.of_field(10.0, width_px=1024, height_px=1024)
    image = matcher_image(b.catalog, cam, {})
    moved = tier_image(starsieve.propagate(b.verify, 2016.0), cam)
    with pytest.raises(ValueError, match="status -2"):  # SS_EDOMAIN
        _core.image_handle(image, None, moved)
    small = Solver(b.catalog, cam, engine="c", verify=b.verify.take(np.arange(3)))
    none = Solver(b.catalog, cam, engine="c")
    assert small.database_bytes == none.database_bytes  # fewer than an image holds: no tier, in both engines
    with pytest.raises(starsieve.StarsieveError, match="own database"):
        Solver(b.catalog, cam, solver="tetra3rs", verify=b.verify)


def test_a_flight_image_holds_the_range_the_tier_and_the_patterns(tmp_path):
    from starsieve.identify.flight import check_flight

    code, out, err = cli("build", *ARGS, "--fov", "10x7.5", "--fov-max", "21", "--out", tmp_path / "wide")
    assert code == 0, err
    code, out, err = cli("export", tmp_path / "wide", "--format", "flight", "--out", tmp_path / "w.flight")
    assert code == 0, err
    code, out, err = cli("check-image", tmp_path / "w.flight")
    assert code == 0 and "good flight image" in out, out
    assert "fields served: 10.0000 to 21.0000 deg across" in out
    data = (tmp_path / "w.flight").read_bytes()
    st, msg, f = check_flight(data)
    tier = json.loads((tmp_path / "wide" / "report.json").read_text())["verification"]
    assert st == 0 and f["tier_stars"] == tier["stars"] > 0 and f["patterns"] > 1000
    assert f"verification tier: {tier['stars']} stars to 6.00" in out and f"pattern table: {f['patterns']}" in out
    # the pattern table is the one solve builds for the C engine over that range
    from starsieve.identify.flight import flight_search_camera
    from starsieve.identify.solvers import matcher_image, pattern_table
    from starsieve.io.rundir import open_run

    b = open_run(tmp_path / "wide")
    camera, tol = flight_search_camera(10.0, 7.5, 21.0, 1024)
    table = pattern_table(matcher_image(b.catalog, camera, {"focal_tolerance": (tol,)}, True), camera,
                          {"focal_tolerance": (tol,)})
    assert table.patterns == f["patterns"] and table.bits == f["pattern_bits"]
    # every corruption is refused by the reader, with one line from check-image
    rng = np.random.default_rng(5)
    bad = 0
    for k in range(30):
        b2 = bytearray(data)
        at = int(rng.integers(0, len(b2)))
        b2[at] ^= 1 << int(rng.integers(0, 8))
        bad += check_flight(bytes(b2))[0] != 0
    assert bad == 30  # the CRC covers every byte
    (tmp_path / "cut.flight").write_bytes(data[: len(data) // 2])
    code, out, err = cli("check-image", tmp_path / "cut.flight")
    assert code == 1 and out.count("\n") == 1 and "bad flight image" in out


def test_a_build_without_a_range_makes_a_flight_image_without_patterns(tiered, tmp_path):
    code, out, err = cli("export", tiered, "--format", "flight", "--out", tmp_path / "n.flight")
    assert code == 0, err
    assert "pattern table: none" in out and "fields served: 10.0000 to 10.0000" in out
    code, out, err = cli("export", tiered, "--format", "flight", "--pairs", "--out", tmp_path / "m.flight")
    assert code == 2 and not (tmp_path / "m.flight").exists()
    tier = (tiered / "verify.csv").read_bytes()  # an output over the build's own tier: refused, the tier kept
    code, out, err = cli("export", tiered, "--format", "flight", "--out", tiered / "verify.csv")
    assert code == 2 and len(err.strip().splitlines()) == 1 and "inside the starsieve run" in err
    assert (tiered / "verify.csv").read_bytes() == tier


def test_a_frame_of_few_stars_gets_a_second_look_in_both_engines(tiered):
    """An image that gives fewer than 12 stars and solves nothing is looked at again at 0.8 times the
    threshold (ss_solve_pixels's second look; solve's Python path does the same): frames of a 10 deg camera
    that only the second look solves, the same ids from the C call and the Python path."""
    from starsieve.camera import Camera
    from starsieve.identify.attitude import attitude_matrix, boresight_angle_deg
    from starsieve.images.pixels import SECOND_LOOK_STARS, PixelSolver, solve_image
    from starsieve.identify.solvers import Solver
    from starsieve.images.render import ImageModel, render_frames
    from starsieve.images.stars import StarFinder
    from starsieve.io.rundir import open_run

    b = open_run(tiered)
    cam = Camera.of_field(10.0, width_px=1024, height_px=768)
    source = starsieve.propagate(starsieve.read_embedded(), 2000.0)
    finder = StarFinder()
    c = PixelSolver(b.catalog, cam, finder, verify=b.verify)
    py = Solver(b.catalog, cam, engine="python", verify=b.verify)
    second = 0
    for fr in render_frames(source, cam, ImageModel(zero_point_e=3e4), 40, seed=2):
        rc = c.solve(fr.pixels)
        rp = solve_image(py, finder, fr.pixels)
        assert rc["solved"] == rp["solved"] and np.array_equal(rc["ids"], rp["ids"])
        if rc["solved"]:
            assert boresight_angle_deg(rc["R"], attitude_matrix(fr.ra_deg, fr.dec_deg, fr.roll_deg)) < 0.05
            if len(finder.find(fr.pixels).x) < SECOND_LOOK_STARS and not py.solve(
                    *(lambda f: (f.x, f.y, f.mag))(finder.find(fr.pixels)))["solved"]:
                second += 1  # solved by the second look alone
    assert second >= 3  # (6 of the 40 here)


def test_the_python_fit_takes_the_matched_star_not_the_first_of_its_id(tiered, frames_of):
    """A source may repeat an id (bigsky does): a tier whose every star shares its id with a catalog star. The
    Python path's per-frame fit takes each match's own star (its row), as the C core takes its record, so
    both engines give the same ids and attitudes."""
    from starsieve.identify.attitude import rotation_angle_deg
    from starsieve.identify.solvers import Solver
    from starsieve.io.rundir import open_run

    b = open_run(tiered)
    cam, fr = frames_of
    tier = b.verify.replace(id=np.asarray(b.catalog.id[: len(b.verify)], np.int64).copy())
    assert len(b.catalog) >= len(b.verify)
    runs = {e: Solver(b.catalog, cam, engine=e, distortion="k1", verify=tier).solve_frames(fr)
            for e in ("c", "python")}
    both = 0
    for a, q in zip(runs["c"], runs["python"]):
        assert a["solved"] == q["solved"] and np.array_equal(a["ids"], q["ids"])
        if a["solved"]:
            both += 1
            assert rotation_angle_deg(a["R"], q["R"]) * 3600.0 < 0.01
    assert both > 150
