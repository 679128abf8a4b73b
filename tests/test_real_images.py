"""The eight real night-sky images of ../shared/data/real_images (ESA/Gustav Pettersson CC BY-SA 3.0 IGO),
end to end: pixels in, stars found, the field given only as 11.4 deg with a 5% error, solved by the
built-in matcher (python and C) with a catalog of at most 5,000 stars built for this camera from Hipparcos,
against tetra3rs's solution of the same image with its own Gaia database. Skips without the data."""

import math

import numpy as np
import pytest

from conftest import DATA, HIP, cli, need

IMAGES = DATA / "real_images"
pytestmark = [need(IMAGES / "SHA256SUMS"), need(HIP)]

# the paper's 1 deg close pairs, as this catalog was first measured with (the detector's own, 0.34 deg on
# 1024 px, keeps 5,101 stars here): test_close_pair_rule.py tests that rule
CAMERA_BUILD = ("--catalog", HIP, "--fov", "11.42x8.58", "--min-sep", "1", "--mag-limit", "6.0", "--pool-mag", "7.0",
                "--method",
                "greedy-cover", "--method-option", "objective=detections", "--method-option", "min_stars=6",
                "--method-option", "detections=10", "--method-option", "detect_mag=7.5", "--samples", "20000",
                "--stats-samples", "2000")


@pytest.fixture(scope="module")
def camera_catalog(tmp_path_factory):
    out = tmp_path_factory.mktemp("cam") / "nav"
    code, stdout, err = cli("build", *CAMERA_BUILD, "--out", out)
    assert code == 0, err
    return out


@pytest.fixture(scope="module")
def tetra3rs_reference():
    """tetra3rs with its bundled Gaia database, from the images alone: (R, fov_deg) per image."""
    tetra3rs = pytest.importorskip("tetra3rs")
    from starsieve.images.read import image_files, read_image

    db = tetra3rs.SolverDatabase.generate_from_gaia(max_fov_deg=12.0, min_fov_deg=10.5)
    out = {}
    for p in image_files([IMAGES]):
        pixels = read_image(p).pixels.astype(np.uint16)
        r = db.solve_from_centroids(tetra3rs.extract_centroids(pixels, max_centroids=50).centroids,
                                    fov_estimate_deg=11.4, image_width=1024, image_height=768)
        assert r, p.name
        out[p.name] = (np.asarray(r.rotation_matrix_icrs_to_camera, float), float(r.fov_deg))
    return out


def test_the_images_are_the_ones_credited():
    import hashlib

    sums = dict(line.split()[::-1] for line in (IMAGES / "SHA256SUMS").read_text().splitlines() if line.strip())
    assert len(sums) == 8
    for name, digest in sums.items():
        assert hashlib.sha256((IMAGES / name.lstrip("*")).read_bytes()).hexdigest() == digest


@pytest.mark.parametrize("engine", ["c", "python"])
def test_all_eight_real_images_solve_from_pixels(camera_catalog, tetra3rs_reference, engine, tmp_path):
    import json

    from starsieve.identify.attitude import rotation_angle_deg
    from starsieve.identify.attitude import attitude_matrix
    from starsieve.io.rundir import open_run

    assert len(open_run(camera_catalog, "build").catalog) <= 5000
    js = tmp_path / "solve.json"
    code, out, err = cli("solve", camera_catalog, "--images", IMAGES, "--fov", "11.4", "--fov-error", "5%",
                         "--engine", engine, "--json", js)
    assert code == 0, err
    assert "8 of 8 frames solved" in out
    doc = json.loads(js.read_text())
    focal = []
    for f in doc["frames"]:
        assert f["solved"], f
        R = attitude_matrix(f["ra_deg"], f["dec_deg"], f["roll_deg"])
        R_ref, _ = tetra3rs_reference[f["image"]]
        assert rotation_angle_deg(R, R_ref) * 60.0 < 1.0, f["image"]  # within 1 arcmin of tetra3rs
        focal.append(f["fit"]["focal_px"])
    focal = np.array(focal)
    assert (focal.max() - focal.min()) / np.median(focal) < 0.002  # one lens: the eight agree to 0.2%
    fov = 2 * math.degrees(math.atan(512 / np.median(focal)))
    ref = np.median([fov for _, fov in tetra3rs_reference.values()])
    assert abs(fov - ref) / ref < 0.002  # and with tetra3rs's field


@pytest.fixture(scope="module")
def narrow_solve(camera_catalog, tmp_path_factory):
    """solve --images at 11.4 deg +- 5%: its frames (JSON)."""
    import json

    js = tmp_path_factory.mktemp("narrow") / "narrow.json"
    code, out, err = cli("solve", camera_catalog, "--images", IMAGES, "--fov", "11.4", "--fov-error", "5%", "--json", js)
    assert code == 0 and "8 of 8 frames solved" in out, err
    return json.loads(js.read_text())["frames"]


@pytest.mark.parametrize("fov,share,engine", [("15", "35%", "c"), ("14.5", "50%", "c"), ("14.5", "50%", "python")])
def test_a_field_barely_known_still_solves_all_eight(camera_catalog, tetra3rs_reference, narrow_solve, fov, share,
                                                     engine, tmp_path):
    """The field given as 15 deg +- 35% (9.75 .. 20.25 deg) or 14.5 +- 50% (7.25 .. 21.75): the 11.4 deg camera is
    inside, every image is solved within 1 arcmin of tetra3rs, at the focal length the 5% search finds, and the
    two engines match the same stars."""
    import json

    from starsieve.identify.attitude import attitude_matrix, rotation_angle_deg

    js = tmp_path / "wide.json"
    code, out, err = cli("solve", camera_catalog, "--images", IMAGES, "--fov", fov, "--fov-error", share, "--engine",
                         engine, "--json", js)
    assert code == 0 and "8 of 8 frames solved" in out, err
    for w, n in zip(json.loads(js.read_text())["frames"], narrow_solve):  # the narrow search's: the C engine's
        R = attitude_matrix(w["ra_deg"], w["dec_deg"], w["roll_deg"])
        assert rotation_angle_deg(R, tetra3rs_reference[w["image"]][0]) * 60.0 < 1.0, w["image"]
        assert w["ids"] == n["ids"]
        assert abs(w["fit"]["focal_px"] / n["fit"]["focal_px"] - 1.0) < 1e-4


@pytest.mark.parametrize("scale", [0.75, 1.0, 1.3])
def test_a_field_told_wrong_by_a_quarter_gives_the_same_ids_in_both_engines(camera_catalog, narrow_solve, scale,
                                                                           tmp_path):
    """The field told as 0.75, 1.0 or 1.3 times the true 11.43 deg with --fov-error 35%: both engines solve all
    eight with the stars the field told to 5% gives, to the detector's edges (the C refit once matched only
    inside the told field: every match within 458 px of the centre at 0.75x, against 602 at 1.0x)."""
    import json

    frames = {}
    for engine in ("c", "python"):
        js = tmp_path / f"{engine}.json"
        code, out, err = cli("solve", camera_catalog, "--images", IMAGES, "--fov", f"{11.434 * scale:.3f}",
                             "--fov-error", "35%", "--any-field", "--engine", engine, "--json", js)
        assert code == 0 and "8 of 8 frames solved" in out, err
        frames[engine] = json.loads(js.read_text())["frames"]
    for c, p, n in zip(frames["c"], frames["python"], narrow_solve):
        assert c["ids"] == p["ids"] == n["ids"], c["image"]
        assert abs(c["fit"]["focal_px"] - p["fit"]["focal_px"]) < 1e-3 * c["fit"]["focal_px"]


@pytest.mark.parametrize("stars", [10, 24, 25, 40])
def test_a_pattern_of_more_stars_gives_the_same_ids_in_both_engines(camera_catalog, narrow_solve, stars, tmp_path):
    """builtin.pattern_stars 10 to 40 (and the deep pass 8 more, at most 40): every image solved alike by both
    engines (the C engine ended every image in an internal error past 24)."""
    import json

    frames = {}
    for engine in ("c", "python"):
        js = tmp_path / f"{engine}.json"
        code, out, err = cli("solve", camera_catalog, "--images", IMAGES, "--fov", "11.4", "--fov-error", "5%",
                             "--engine", engine, "--solver-option", f"builtin.pattern_stars={stars}",
                             "--solver-option", f"builtin.deep_pattern_stars={min(stars + 8, 40)}", "--json", js)
        assert code == 0 and "8 of 8 frames solved" in out, err
        frames[engine] = json.loads(js.read_text())["frames"]
    assert [f["ids"] for f in frames["c"]] == [f["ids"] for f in frames["python"]]


def test_both_engines_give_the_same_ids_and_attitudes(camera_catalog):
    from starsieve.camera import Camera
    from starsieve.identify.solvers import Solver
    from starsieve.images.read import image_files, read_image
    from starsieve.images.stars import find_stars
    from starsieve.io.rundir import open_run

    cat = open_run(camera_catalog, "build").catalog
    cam = Camera.of_field(11.4, width_px=1024, height_px=768)
    solvers = [Solver(cat, cam, engine=e, focal_tolerance=(0.05,), distortion="k1") for e in ("python", "c")]
    for p in image_files([IMAGES]):
        st = find_stars(read_image(p))
        a, b = (s.solve(st.x, st.y, st.mag) for s in solvers)
        assert a["solved"] and b["solved"], p.name
        assert np.array_equal(a["ids"], b["ids"])
        assert np.allclose(a["R"], b["R"], atol=1e-9)
        assert abs(a["focal_px"] - b["focal_px"]) < 1e-6 * a["focal_px"]


def test_our_centroids_are_tetra3rs_centroids():
    """sep's windowed centroids of the real images and tetra3rs's own, in one convention (origin at the image
    centre, x right, y down): the stars both find agree to a few tenths of a pixel, with no offset."""
    tetra3rs = pytest.importorskip("tetra3rs")
    from starsieve.images.read import image_files, read_image
    from starsieve.images.stars import find_stars

    dx, dy = [], []
    for p in image_files([IMAGES]):
        im = read_image(p)
        st = find_stars(im)
        theirs = np.array([[c.x, c.y] for c in tetra3rs.extract_centroids(im.pixels.astype(np.uint16),
                                                                         max_centroids=50).centroids])
        d2 = (st.x[:, None] - theirs[None, :, 0]) ** 2 + (st.y[:, None] - theirs[None, :, 1]) ** 2
        k = np.argmin(d2, axis=1)
        hit = d2[np.arange(st.x.size), k] < 4.0
        assert hit.sum() >= 0.8 * min(len(st), 20)
        dx.append(st.x[hit] - theirs[k[hit], 0])
        dy.append(st.y[hit] - theirs[k[hit], 1])
    dx, dy = np.concatenate(dx), np.concatenate(dy)
    assert abs(dx.mean()) < 0.05 and abs(dy.mean()) < 0.05  # the same origin: not half a pixel apart
    assert math.sqrt(np.mean(dx ** 2 + dy ** 2)) < 0.4


def test_solve_wcs_headers_of_the_real_images(camera_catalog, tetra3rs_reference, tmp_path):
    """solve --wcs on the eight images with the camera calibrated from them: a TAN-SIP header each (its
    principal point and k1), whose image centre astropy puts within 1 arcmin of tetra3rs's solution (tetra3rs's attitude is the image centre's),
    and whose matched stars land on their catalog places (at the images' epoch) to the centroids' noise."""
    import json
    import warnings

    fits = pytest.importorskip("astropy.io.fits")
    from astropy.wcs import WCS, FITSFixedWarning

    from starsieve import propagate
    from starsieve.io.rundir import open_run

    js = tmp_path / "solve.json"
    code, _, err = cli("calibrate", IMAGES, "--catalog", HIP, "--epoch", "2019.58", "--fov", "11.4", "--out",
                       tmp_path / "camera.json")
    assert code == 0, err
    # the stars' width, fitted per image (0.62-0.67 px on these 8), is in the file: the close pairs follow from it
    assert 0.5 < json.loads((tmp_path / "camera.json").read_text())["psf_sigma_px"] < 0.8
    code, out, err = cli("solve", camera_catalog, "--images", IMAGES, "--camera", tmp_path / "camera.json",
                         "--any-field", "--json", js, "--wcs", tmp_path / "wcs")
    assert code == 0, err
    assert "8 FITS WCS headers (TAN-SIP)" in out
    build = open_run(camera_catalog, "build")
    where = {}
    for cat in (build.catalog, build.verify):  # the catalog and its tier, where the images saw them
        cat = propagate(cat, 2019.58)
        where.update({int(i): (a, d) for i, a, d in zip(cat.id, cat.ra_deg, cat.dec_deg)})
    errors = []
    for f in json.loads(js.read_text())["frames"]:
        header = fits.getheader(tmp_path / "wcs" / (f["image"].rsplit(".", 1)[0] + ".wcs"))
        assert header["CTYPE1"] == "RA---TAN-SIP" and header["A_ORDER"] >= 3
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", FITSFixedWarning)  # a header alone: no image axes
            w = WCS(header)
        centre = w.pixel_to_world_values(511.5, 383.5)  # 0-based: the centre of 1024 x 768
        # the image centre solve names in its JSON is the header's (the principal axis is CRVAL's)
        named = f["image_centre"]
        assert abs(named["ra_deg"] - float(centre[0])) * math.cos(math.radians(named["dec_deg"])) * 3600 < 0.05
        assert abs(named["dec_deg"] - float(centre[1])) * 3600 < 0.05
        assert (header["CRVAL1"], header["CRVAL2"]) == pytest.approx((f["ra_deg"], f["dec_deg"]), abs=1e-6)
        # the principal axis's random error: the frame's uncertainty, about an arcsecond on this camera
        u = f["uncertainty"]
        assert header["CRDER2"] * 3600 == pytest.approx(u["cross_arcsec"] / math.sqrt(2), rel=0.02)
        assert 0.2 < header["CRDER2"] * 3600 < 5.0 and header["CRDER1"] > header["CRDER2"]
        R_ref, _ = tetra3rs_reference[f["image"]]
        ra, dec = np.radians(centre)
        c = np.array([np.cos(dec) * np.cos(ra), np.cos(dec) * np.sin(ra), np.sin(dec)])
        b = R_ref[2] / np.linalg.norm(R_ref[2])
        assert math.degrees(math.atan2(np.linalg.norm(np.cross(c, b)), c @ b)) * 60.0 < 1.0, f["image"]
        ids = np.array(f["ids"])
        hit = np.flatnonzero(ids > 0)
        a, d = w.pixel_to_world_values(np.array(f["x"])[hit] + 511.5, np.array(f["y"])[hit] + 383.5)
        ref = np.radians(np.array([where[i] for i in ids[hit]]))
        a, d = np.radians(a), np.radians(d)
        cosd = np.sin(d) * np.sin(ref[:, 1]) + np.cos(d) * np.cos(ref[:, 1]) * np.cos(a - ref[:, 0])
        errors.append(np.degrees(np.arccos(np.clip(cosd, -1, 1))) * 3600.0)
    errors = np.concatenate(errors)
    # 4.9" RMS over 80 stars, 11.5" the worst: 0.12 px, the centroids' noise (tetra3rs's own RMS on these
    # images, against its Gaia: 7-10"); the header itself adds under 1e-4" (tests/test_wcs.py)
    assert errors.size >= 60
    assert np.sqrt(np.mean(errors ** 2)) < 7.0 and errors.max() < 20.0


def test_one_image_keeps_the_principal_point_at_the_centre_and_says_so(tmp_path):
    """One real image does not constrain the principal point (its fit's uncertainty is several pixels): calibrate
    keeps it at the centre, says so in one note line and in camera.json, and still fits the focal length."""
    import json
    import shutil

    one = tmp_path / "one"
    one.mkdir()
    shutil.copy(sorted(IMAGES.glob("*.tif*"))[0], one)
    code, out, err = cli("calibrate", one, "--catalog", HIP, "--epoch", "2019.58", "--fov", "11.4", "--out",
                         tmp_path / "camera.json")
    assert code == 0, err
    assert "principal point kept at the image centre" in out
    notes = [line for line in err.splitlines() if "principal point" in line]
    assert len(notes) == 1 and notes[0].startswith("starsieve: note: ") and "not constrained by 1 image" in notes[0]
    doc = json.loads((tmp_path / "camera.json").read_text())
    fit = doc["fit"]
    assert fit["principal_point_fitted"] is False and "principal_point_note" in fit
    assert doc["principal_point_px"] == [0.0, 0.0]
    assert abs(doc["focal_px"] / 5114.26 - 1.0) < 0.002  # the eight images' focal length


@pytest.fixture(scope="module")
def wide_catalog(tmp_path_factory):
    """One catalog for every camera of 10 to 21 deg across, built with no hand-tuning: the camera's field
    is not given, its catalog is certified for the narrowest, its tier to the pool's depth."""
    out = tmp_path_factory.mktemp("wide") / "nav"
    code, stdout, err = cli("build", "--catalog", HIP, "--fov", "10x7.5", "--fov-max", "21", "--pool-mag", "auto",
                            "--out", out)
    assert code == 0, err
    assert "verification tier:" in stdout
    return out


def test_no_field_given_solves_all_eight_from_a_build_for_a_range_of_cameras(wide_catalog, tetra3rs_reference,
                                                                           tmp_path):
    """`build --fov 10x7.5 --fov-max 21 --pool-mag auto`: solve --images with no field at all searches that
    range (the pattern search), confirming against the build's tier; every image within 1 arcmin of
    tetra3rs's Gaia solution, both engines the same ids, tier stars among them."""
    import json

    from starsieve.identify.attitude import attitude_matrix, rotation_angle_deg
    from starsieve.io.rundir import open_run

    runs = {}
    for engine in ("c", "python"):
        js = tmp_path / f"{engine}.json"
        code, out, err = cli("solve", wide_catalog, "--images", IMAGES, "--engine", engine, "--json", js)
        assert code == 0 and "8 of 8 frames solved" in out, err
        assert "no field given: searching the build's range, 10 to 21 deg across" in err
        runs[engine] = json.loads(js.read_text())["frames"]
    tier = set(open_run(wide_catalog).verify.id.tolist())
    assert sum(int(i) in tier for f in runs["c"] for i in f["ids"]) > 20  # confirmed against the tier too
    for a, b in zip(runs["c"], runs["python"]):
        assert a["ids"] == b["ids"]
        R = attitude_matrix(a["ra_deg"], a["dec_deg"], a["roll_deg"])
        assert rotation_angle_deg(R, tetra3rs_reference[a["image"]][0]) * 60.0 < 1.0, a["image"]


def test_solve_searches_the_flight_image_the_build_wrote(wide_catalog, tmp_path):
    """A build for a range writes flight.img (in its manifest, the bytes `export --format flight` gives), and
    `solve --images` with no field searches it as the core opens it: the same ids on the eight images as the
    database built again in Python from the build's catalog and tier, searched with the same camera and
    tolerance (what solve did before it had the flight image)."""
    import json

    from starsieve.identify.search import Search
    from starsieve.images.pixels import PixelSolver
    from starsieve.images.read import image_files, read_image
    from starsieve.images.stars import StarFinder
    from starsieve.io.rundir import open_run

    run = open_run(wide_catalog)
    assert "flight.img" in json.loads((wide_catalog / "manifest.json").read_text())["files"]
    code, _, err = cli("export", wide_catalog, "--format", "flight", "--out", tmp_path / "f.img")
    assert code == 0, err
    assert (tmp_path / "f.img").read_bytes() == run.files["flight.img"]
    code, _, err = cli("solve", wide_catalog, "--images", IMAGES)
    assert code == 0 and "(its flight image)" in err, err
    paths = image_files([IMAGES])
    first = read_image(paths[0])
    flight = PixelSolver.of_flight(run.files["flight.img"], first.width, first.height, StarFinder())
    plan = Search(flight.camera, flight.flight_search["focal_tolerance"])
    again = PixelSolver(run.catalog, plan.camera, StarFinder(), verify=run.verify, **plan.options)
    for p in paths:
        px = read_image(p).pixels
        a, b = flight.solve(px), again.solve(px)
        assert a["solved"] and a["ids"].tolist() == b["ids"].tolist(), p.name


def test_a_one_image_solve_imports_only_what_it_uses(wide_catalog):
    """`solve WIDE --images ONE.tiff` in a fresh process: no scipy, pyerfa, jsonschema, matplotlib or astropy,
    no catalog reader, no screening, no Python search (the core searches the flight image)."""
    import subprocess
    import sys

    one = sorted(IMAGES.glob("*.tiff"))[0]
    probe = ("import sys; from starsieve.cli import main; code = main(['solve', sys.argv[1], '--images', sys.argv[2]]); "
             "print(code, ' '.join(sorted(m for m in sys.modules)))")
    out = subprocess.run([sys.executable, "-c", probe, str(wide_catalog), str(one)], capture_output=True, text=True)
    code, modules = out.stdout.strip().splitlines()[-1].split(" ", 1)
    assert code == "0", out.stderr
    modules = set(modules.split())
    heavy = {m for m in modules if m.split(".")[0] in ("scipy", "erfa", "jsonschema", "matplotlib", "astropy")}
    ours = {m for m in modules if m.startswith(("starsieve.screening", "starsieve.io.readers.", "starsieve.report",
                                                "starsieve.identify.matcher", "starsieve.identify.solvers",
                                                "starsieve.identify.patterns", "starsieve.epoch"))}
    assert not heavy and ours <= {"starsieve.io.readers._text"}, (heavy, ours)


def test_calibrate_with_no_field_finds_the_field(tmp_path):
    """calibrate with no --fov searches every field of 8 to 30 deg (the pattern search) and ends where --fov 11.4
    does: the field within 0.03 deg (measured: the same 5114.24 px), and says what it searched."""
    import json

    fov = {}
    for name, extra in (("blind", ()), ("told", ("--fov", "11.4"))):
        code, out, err = cli("calibrate", IMAGES, "--catalog", HIP, "--epoch", "2019.58", *extra, "--out",
                             tmp_path / f"{name}.json")
        assert code == 0, err
        assert ("no field given: searching every field of 8 to 30 deg across" in err) == (name == "blind")
        fov[name] = json.loads((tmp_path / f"{name}.json").read_text())["fov_x_deg"]
    assert abs(fov["blind"] - fov["told"]) < 0.03
    code, _, err = cli("calibrate", IMAGES, "--catalog", HIP, "--fov-error", "10%", "--out", tmp_path / "x.json")
    assert code == 2 and "--fov-error needs --fov" in err and not (tmp_path / "x.json").exists()
