"""Images in: the readers, the star finder against hand-made and simulated skies, the renderer's truth,
the distortion model and its fit, and the commands centroids, solve --images and simulate --images."""

import io
import json
import math

import numpy as np
import pytest

from conftest import cli, sky

pytest.importorskip("sep")
tifffile = pytest.importorskip("tifffile")

from starsieve.errors import StarsieveError  # noqa: E402
from starsieve.camera import Camera  # noqa: E402
from starsieve.camera import distort, undistort
from starsieve.identify.distortion import refine  # noqa: E402
from starsieve.images.read import read_image  # noqa: E402
from starsieve.images.render import ImageModel, image_file_bytes, render_frames  # noqa: E402
from starsieve.images.stars import find_stars  # noqa: E402
from starsieve.images.truth import centroid_errors, frames_with_truth  # noqa: E402


def gaussian_sky(shape=(200, 300), stars=((150.3, 80.7, 20000.0),), sigma=1.2, sky_level=100.0, seed=0):
    """A noisy image of Gaussian stars at (col, row, electrons)."""
    rng = np.random.default_rng(seed)
    rows, cols = np.mgrid[0:shape[0], 0:shape[1]]
    img = np.full(shape, sky_level)
    for c, r, f in stars:
        img += f / (2 * math.pi * sigma ** 2) * np.exp(-((cols - c) ** 2 + (rows - r) ** 2) / (2 * sigma ** 2))
    return np.clip(rng.poisson(img), 0, 65535).astype(np.uint16)


def test_a_star_lands_at_its_place_in_the_frame_convention(tmp_path):
    """Column c, row r of a W x H image is x = c - (W - 1) / 2, y = r - (H - 1) / 2: origin at the centre,
    x right, y down; brightest first."""
    img = gaussian_sky(stars=((150.3, 80.7, 20000.0), (40.0, 150.0, 60000.0)))
    p = tmp_path / "two.tif"
    tifffile.imwrite(p, img)
    st = find_stars(read_image(p))
    assert len(st) == 2
    assert st.flux[0] > st.flux[1]  # brightest first
    assert st.x[0] == pytest.approx(40.0 - 149.5, abs=0.05) and st.y[0] == pytest.approx(150.0 - 99.5, abs=0.05)
    assert st.x[1] == pytest.approx(150.3 - 149.5, abs=0.05) and st.y[1] == pytest.approx(80.7 - 99.5, abs=0.05)


def test_hot_pixels_and_streaks_are_left_out_saturated_stars_flagged():
    img = gaussian_sky(stars=((150.3, 80.7, 20000.0), (60.0, 60.0, 3.0e6)))
    img[30, 250] = 30000  # a hot pixel
    img[170, 20:26] = 20000  # a cosmic-ray streak
    st = find_stars(img, saturation=65535)
    assert len(st) == 2 and st.rejected >= 2
    bright = int(np.argmax(st.flux))
    assert st.saturated[bright] and not st.saturated[1 - bright]
    assert not np.any((np.abs(st.x - (250 - 149.5)) < 2) & (np.abs(st.y - (30 - 99.5)) < 2))


def test_the_formats_read_the_same_pixels(tmp_path):
    from astropy.io import fits
    from PIL import Image as PILImage

    img = gaussian_sky()
    tifffile.imwrite(tmp_path / "a.tif", img)
    tifffile.imwrite(tmp_path / "b.tiff", (img // 256).astype(np.uint8))
    fits.PrimaryHDU(img.astype(np.float32)).writeto(tmp_path / "c.fits")
    PILImage.fromarray(img).save(tmp_path / "d.png")  # 16-bit grey PNG
    rgb = np.stack([img // 256] * 3, axis=-1).astype(np.uint8)
    PILImage.fromarray(rgb).save(tmp_path / "e.png")
    PILImage.fromarray(rgb).save(tmp_path / "f.jpg", quality=95)
    for name in ("a.tif", "c.fits", "d.png"):
        assert np.array_equal(read_image(tmp_path / name).pixels, img.astype(float)), name
    assert np.array_equal(read_image(tmp_path / "b.tiff").pixels, (img // 256).astype(float))
    assert np.array_equal(read_image(tmp_path / "e.png").pixels, (img // 256).astype(float))  # RGB: their mean
    assert read_image(tmp_path / "a.tif").saturation == 65535 and read_image(tmp_path / "b.tiff").saturation == 255
    assert read_image(tmp_path / "c.fits").saturation is None
    star = find_stars(read_image(tmp_path / "f.jpg"))
    assert len(star) >= 1 and abs(star.x[0] - 0.8) < 0.3  # a JPEG's star, where it is


@pytest.mark.parametrize("kind, match", [
    ("truncated", "not a readable TIFF image"), ("empty", "not a readable TIFF image|empty"),
    ("nan", "not finite"), ("constant", "constant"), ("huge", "megapixels"), ("tiny", "smaller than"),
    ("suffix", "not an image this reads"), ("dir", "is a directory"), ("fits-truncated", "truncated")])
def test_bad_images_are_one_clear_error(tmp_path, kind, match):
    from astropy.io import fits

    p = tmp_path / "x.tif"
    good = io.BytesIO()
    tifffile.imwrite(good, gaussian_sky())
    if kind == "truncated":
        p.write_bytes(good.getvalue()[:5000])
    elif kind == "empty":
        p.write_bytes(b"")
    elif kind == "nan":
        p = tmp_path / "x.fits"
        a = gaussian_sky().astype(np.float32)
        a[3, 4] = np.nan
        fits.PrimaryHDU(a).writeto(p)
    elif kind == "constant":
        tifffile.imwrite(p, np.full((50, 50), 7, np.uint16))
    elif kind == "huge":  # a header of 100 megapixels and no pixels: refused before reading them
        p = tmp_path / "x.fits"
        h = fits.Header({"SIMPLE": True, "BITPIX": 16, "NAXIS": 2, "NAXIS1": 10000, "NAXIS2": 10000})
        p.write_bytes(h.tostring().encode() + b"\0" * 2880)
    elif kind == "tiny":
        tifffile.imwrite(p, np.arange(64, dtype=np.uint16).reshape(8, 8))
    elif kind == "suffix":
        p = tmp_path / "x.bmp"
        p.write_bytes(b"BM")
    elif kind == "dir":
        p = tmp_path
    elif kind == "fits-truncated":
        p = tmp_path / "x.fits"
        fits.PrimaryHDU(gaussian_sky()).writeto(p)
        p.write_bytes(p.read_bytes()[:20000])
    with pytest.raises(StarsieveError, match=match):
        read_image(p)


def test_distortion_inverts_and_its_fit_recovers_k1():
    rng = np.random.default_rng(2)
    u, v = rng.uniform(-0.2, 0.2, 1000), rng.uniform(-0.2, 0.2, 1000)
    for k1, k2 in ((-0.1, 0.0), (0.05, 0.3)):
        ud, vd = distort(u, v, k1, k2)
        uu, vv = undistort(ud, vd, k1, k2)
        assert np.max(np.abs(uu - u)) < 1e-12 and np.max(np.abs(vv - v)) < 1e-12
    # a dense hand-made sky seen through a lens with k1 = -0.08 and a focal length 2% long: refine, from the
    # pinhole solution at the nominal focal length and its matches, finds both
    n = 40000
    ra, dec = rng.uniform(0, 360, n), np.degrees(np.arcsin(rng.uniform(-1, 1, n)))
    cat = sky(ra, dec, rng.uniform(1, 6, n), ids=np.arange(1, n + 1))
    cam = Camera.of_field(15.0, width_px=1024, height_px=1024)
    xyz = cat.unit_vectors()
    from starsieve.identify.attitude import attitude_matrix

    R = attitude_matrix(40.0, 20.0, 33.0)
    c = xyz @ R.T
    f_true, k1 = cam.focal_px * 1.02, -0.08
    front = c[:, 2] > 0
    ud, vd = distort(c[:, 0] / c[:, 2], c[:, 1] / c[:, 2], k1)
    x, y = f_true * ud, f_true * vd
    with np.errstate(divide="ignore", invalid="ignore"):
        inside = (np.abs(c[:, 0] / c[:, 2]) < 0.13) & (np.abs(c[:, 1] / c[:, 2]) < 0.13)  # the field, undistorted
    on = front & inside & (np.abs(x) < 512) & (np.abs(y) < 512)
    star = np.flatnonzero(on)[:60]
    x, y = x[star] + rng.normal(0, 0.1, star.size), y[star] + rng.normal(0, 0.1, star.size)
    fit = refine(x, y, xyz, R, f_true, np.arange(star.size), star, cam, "k1", match_radius_px=3.0)
    assert fit.order == 1
    assert fit.focal_px == pytest.approx(f_true, rel=2e-4)
    assert fit.k1 == pytest.approx(k1, abs=4 * fit.sigma_k1) and fit.sigma_k1 < 0.01
    assert fit.rms_px < 0.2 < fit.rms_start_px


@pytest.fixture(scope="module")
def rendered(embedded_j2000):
    cam = Camera()
    frames = list(render_frames(embedded_j2000, cam, ImageModel(), 12, seed=4))
    return cam, frames


def test_rendering_is_seeded_and_byte_identical(embedded_j2000, rendered):
    cam, frames = rendered
    again = list(render_frames(embedded_j2000, cam, ImageModel(), 2, seed=4))
    other = next(render_frames(embedded_j2000, cam, ImageModel(), 1, seed=5))
    assert image_file_bytes(again[0].pixels) == image_file_bytes(
        next(render_frames(embedded_j2000, cam, ImageModel(), 2, seed=4)).pixels)
    assert not np.array_equal(other.pixels, again[0].pixels)


def test_found_stars_of_rendered_images_are_their_truth(rendered):
    """The finder on simulated images: the stars of V < 6 found within 0.2 px RMS per axis of where they
    are, nearly all of them found, and every hot pixel left out."""
    cam, frames = rendered
    found = [find_stars(f.pixels, saturation=65535) for f in frames]
    dx, dy = centroid_errors(found, frames, brighter_than=6.0)
    assert math.sqrt(np.mean(np.concatenate([dx, dy]) ** 2)) < 0.2
    bright = sum(int(np.sum((f.vmag < 5.5) & (np.abs(f.x) < 510) & (np.abs(f.y) < 510))) for f in frames)
    assert dx.size >= 0.95 * bright
    assert all(st.rejected >= 15 for st in found)  # 20 hot pixels (a few fall on stars or the edge)


def test_simulated_images_solve_end_to_end(embedded_j2000, rendered):
    from starsieve.identify.score import score
    from starsieve.identify.solvers import Solver
    from starsieve.screening.pipeline import screen

    cam, frames = rendered
    nav = screen(embedded_j2000, __import__("starsieve").Sensor(), samples=20000, seed=0).catalog
    fr = frames_with_truth([find_stars(f.pixels) for f in frames], frames, cam)
    for engine in ("c", "python"):
        sc = score(fr, Solver(nav, cam, engine=engine).solve_frames(fr), nav.id)
        assert sc["false"] == 0 and sc["availability"] >= 11 / 12, engine


def test_centroids_command_writes_what_solve_reads(tmp_path, rendered):
    cam, frames = rendered
    d = tmp_path / "imgs"
    d.mkdir()
    for k, f in enumerate(frames[:3]):
        (d / f"f{k}.tif").write_bytes(image_file_bytes(f.pixels))
    code, out, err = cli("centroids", d, "--out", tmp_path / "c.csv")
    assert code == 0, err
    assert "f0.tif: 1024 x 1024 px" in out
    from starsieve.identify.frames import read_centroids

    cent = read_centroids(tmp_path / "c.csv")
    assert len(cent) == 3
    direct = find_stars(read_image(d / "f1.tif"))
    sl = slice(cent.offsets[1], cent.offsets[2])
    assert np.allclose(cent.x[sl], direct.x, atol=5e-4) and np.allclose(cent.y[sl], direct.y, atol=5e-4)
    # the output is an input: refused, nothing written
    code, out, err = cli("centroids", d / "f0.tif", "--out", d / "f0.tif")
    assert code == 2 and "f0.tif" in err and len(err.strip().splitlines()) == 1


def test_simulate_images_then_solve_them(tmp_path, embedded_j2000):
    code, out, err = cli("build", "--out", tmp_path / "nav", "--samples", "20000", "--stats-samples", "1000")
    assert code == 0, err
    for run in ("a", "b"):
        code, out, err = cli("simulate", tmp_path / "nav", "--frames", "4", "--seed", "9", "--images",
                             tmp_path / run, "--focal-error", "0.03")
        assert code == 0, err
    for name in ("frame_000000.tif", "truth.json", "manifest.json"):
        assert (tmp_path / "a" / name).read_bytes() == (tmp_path / "b" / name).read_bytes()
    truth = json.loads((tmp_path / "a" / "truth.json").read_text())
    assert len(truth["frames"]) == 4 and truth["version"] == 2
    assert truth["camera"]["focal_px"] == pytest.approx(Camera().focal_px * 1.03, abs=1e-4)  # the frames' camera
    code, out, err = cli("solve", tmp_path / "nav", "--images", tmp_path / "a", "--fov", "15", "--fov-error", "5%",
                         "--json", tmp_path / "s.json")
    assert code == 0, err
    doc = json.loads((tmp_path / "s.json").read_text())
    from starsieve.identify.attitude import rotation_angle_deg
    from starsieve.identify.attitude import attitude_matrix

    solved = [f for f in doc["frames"] if f["solved"]]
    assert len(solved) >= 3
    for f in solved:
        t = truth["frames"][f["frame"]]
        R, Rt = (attitude_matrix(g["ra_deg"], g["dec_deg"], g["roll_deg"]) for g in (f, t))
        assert rotation_angle_deg(R, Rt) * 3600 < 60
        assert f["fit"]["focal_px"] == pytest.approx(Camera().focal_px * 1.03, rel=5e-4)  # the 3% found


@pytest.mark.parametrize("args, match", [
    (("--fov-error", "0"), "out of range"), (("--fov-error", "60%"), "out of range"),
    (("--fov-error", "abc"), "not a share"), ((), "needs --fov"),
    (("--centroids", "x.csv"), "one of --centroids")])
def test_solve_images_bad_options(tmp_path, args, match):
    code, out, err = cli("build", "--out", tmp_path / "nav", "--samples", "2000", "--stats-samples", "500")
    img = tmp_path / "i.tif"
    tifffile.imwrite(img, gaussian_sky())
    fov = () if match == "needs --fov" else ("--fov", "15")
    code, out, err = cli("solve", tmp_path / "nav", "--images", img, *fov, *args)
    assert code == 2 and match in err and len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_calibrate_recovers_a_simulated_camera(tmp_path, embedded_j2000):
    """Images of a lens with k1 = 0.1, a focal length 1% long and a band of colour term +0.3 per unit B-V:
    calibrate finds each within its uncertainty (a few sigma), the centroid noise near the finder's, and a
    detection limit where a 5-sigma star is."""
    from starsieve.images.calibrate import calibrate
    from starsieve.camera import camera_json_bytes, read_camera

    cam = Camera.of_field(12.0, width_px=1024, height_px=768)
    taken = cam.replace(k1=0.1, focal_px=cam.focal_px * 1.01, color_term=0.3, mean_color=0.6)
    model = ImageModel(hot_pixels=5, cosmic_rays=0.0)
    paths = []
    for k, fr in enumerate(render_frames(embedded_j2000, taken, model, 6, seed=11)):
        paths.append(tmp_path / f"f{k}.tif")
        paths[-1].write_bytes(image_file_bytes(fr.pixels))
    cal = calibrate(paths, embedded_j2000, 12.0, 0.05)
    m = cal.model
    f_true = cam.focal_px * 1.01
    assert abs(m.focal_px - f_true) < max(4 * m.calibration["sigma"]["focal_px"], 1e-4 * f_true)
    assert abs(m.k1 - 0.1) < 4 * m.calibration["sigma"]["k1"] and m.calibration["sigma"]["k1"] < 0.03
    assert abs(m.cx_px) < 4 * m.calibration["sigma"]["cx_px"] + 0.5 and abs(m.cy_px) < 4 * m.calibration["sigma"]["cy_px"] + 0.5
    assert abs(m.color_term - 0.3) < 4 * m.calibration["band"]["sigma_color_term"] + 0.02
    assert 0.02 < m.centroid_noise_px < 0.3
    assert m.calibration["fit"]["rms_px"] < m.calibration["fit"]["rms_pinhole_px"]  # the distortion is there, and fitted
    assert 5.0 < m.detection_limit_mag < 7.5 and 0.05 < m.detection_width_mag < 1.0
    # camera.json: written, read back the same
    p = tmp_path / "camera.json"
    p.write_bytes(camera_json_bytes(m))
    back = read_camera(p)
    assert back.focal_px == pytest.approx(m.focal_px, abs=1e-3) and back.k1 == pytest.approx(m.k1, abs=1e-6)
    assert back.color_term == pytest.approx(m.color_term, abs=1e-4)
    # a build for it carries the calibration, and its report draws it (from the stored points only)
    pytest.importorskip("matplotlib")
    code, out, err = cli("build", "--camera", p, "--out", tmp_path / "nav", "--samples", "20000", "--stats-samples",
                         "500", "--report")
    assert code == 0, err
    rep = json.loads((tmp_path / "nav" / "report.json").read_text())
    assert rep["camera"]["focal_px"] == pytest.approx(m.focal_px, abs=1e-3)
    assert len(rep["camera"]["calibration"]["residuals"]["dx"]) == m.calibration["fit"]["matches"]
    det = rep["camera"]["calibration"]["detection"]  # the share found per 0.25 mag, stored for the figure
    found = np.array(det["found"])
    assert det["bin_share"][0] == pytest.approx(found[np.array(det["band_mag"]) < det["bin_mag"][1]].mean(), abs=1e-4)
    assert det["bin_share"][-1] == pytest.approx(0.0, abs=0.2)  # the faint end: few found
    html = (tmp_path / "nav" / "report.html").read_text()
    assert "<h2>The camera</h2>" in html and "calibration_detection.png" in html
    for name in ("calibration_residuals.png", "calibration_band.png", "calibration_detection.png"):
        assert (tmp_path / "nav" / "figures" / name).stat().st_size > 5000


@pytest.mark.parametrize("edit, match", [
    (lambda d: d.update(format="x"), "not a starsieve camera"), (lambda d: d.update(version=2), "version"),
    (lambda d: d.update(focal_px=float("nan")), "not a number|NaN"), (lambda d: d.update(k1=5.0), "k1"),
    (lambda d: d["band"].pop("color_term"), "color_term"), (lambda d: d.update(width_px="wide"), "width_px")])
def test_bad_camera_files_are_one_clear_error(tmp_path, edit, match):
    from starsieve.camera import Camera, camera_json_bytes, read_camera

    doc = json.loads(camera_json_bytes(Camera(1024, 768, 5000.0)))
    edit(doc)
    p = tmp_path / "camera.json"
    p.write_text(json.dumps(doc))
    with pytest.raises(StarsieveError, match=match):
        read_camera(p)


def test_a_camera_smaller_than_the_build_is_refused_unless_told(tmp_path):
    code, out, err = cli("build", "--out", tmp_path / "nav", "--samples", "20000", "--stats-samples", "500")
    assert code == 0, err
    code, out, err = cli("simulate", tmp_path / "nav", "--frames", "5", "--fov", "12x12", "--out", tmp_path / "f.csv")
    assert code == 0, err
    code, out, err = cli("solve", tmp_path / "nav", "--centroids", tmp_path / "f.csv", "--fov", "12x12")
    assert code == 2 and "built for a 15 x 15 deg field" in err and "--any-field" in err
    assert len(err.strip().splitlines()) == 1
    code, out, err = cli("solve", tmp_path / "nav", "--centroids", tmp_path / "f.csv", "--fov", "12x12",
                         "--any-field")
    assert code == 0 and "note: the camera's field is 12 x 12 deg, the build's 15 x 15 deg (smaller" in err
    code, out, err = cli("solve", tmp_path / "nav", "--centroids", tmp_path / "f.csv", "--fov", "16x16")
    assert "note: the camera's field is 16 x 16 deg" in err and "smaller" not in err
    # 12 deg frames taken for 16 deg ones solve none: exit 1, and the line says what to look at
    assert code == 1 and "none of the 5 frames solved: the field may be wrong: check --fov" in err


def test_solve_with_a_calibrated_camera_undistorts_first(tmp_path, embedded_j2000):
    """Images through a lens of k1 = 0.15: solved with the camera file that says so, every match's residual
    is the noise's, not the distortion's."""
    from starsieve.camera import Camera, camera_json_bytes

    cam = Camera.of_field(15.0, width_px=1024, height_px=1024)
    code, out, err = cli("build", "--out", tmp_path / "nav", "--samples", "20000", "--stats-samples", "500")
    d = tmp_path / "imgs"
    d.mkdir()
    frames = list(render_frames(embedded_j2000, cam.replace(k1=0.15), ImageModel(), 4, seed=2))
    for k, fr in enumerate(frames):
        (d / f"f{k}.tif").write_bytes(image_file_bytes(fr.pixels))
    (tmp_path / "camera.json").write_bytes(camera_json_bytes(Camera(1024, 1024, cam.focal_px, k1=0.15,
                                                                         centroid_noise_px=0.1)))
    code, out, err = cli("solve", tmp_path / "nav", "--images", d, "--camera", tmp_path / "camera.json", "--json",
                         tmp_path / "s.json")
    assert code == 0, err
    doc = json.loads((tmp_path / "s.json").read_text())
    from starsieve.identify.attitude import rotation_angle_deg
    from starsieve.identify.attitude import attitude_matrix

    from starsieve.identify.attitude import boresight_angle_deg

    for f, fr in zip(doc["frames"], frames):
        assert f["solved"]
        R = attitude_matrix(f["ra_deg"], f["dec_deg"], f["roll_deg"])
        Rt = attitude_matrix(fr.ra_deg, fr.dec_deg, fr.roll_deg)
        assert boresight_angle_deg(R, Rt) * 3600 < 8  # the noise's (0.1 px of 53"), not k1's tens of arcsec
        assert rotation_angle_deg(R, Rt) * 3600 < 40  # the roll, from about ten stars
    code, out, err = cli("solve", tmp_path / "nav", "--images", d, "--camera", tmp_path / "camera.json", "--fov", "15")
    assert code == 2 and "--fov does not apply with --camera" in err


def test_build_for_a_camera_screens_in_its_band(tmp_path, embedded_j2000):
    """A camera whose band sees red stars 0.5 mag per unit B-V brighter: its build keeps the stars brightest in
    that band (not in V), carries their band magnitudes in catalog.csv, and exports them (gdr3's magnitude)."""
    from starsieve.camera import Camera, camera_json_bytes
    from starsieve.io.export.formats import read_gdr3
    from starsieve.io.rundir import open_run

    model = Camera(1024, 1024, Camera().focal_px, zero_point=-16.0, color_term=-0.5,
                        mean_color=0.6, detection_limit_mag=6.0)
    (tmp_path / "camera.json").write_bytes(camera_json_bytes(model))
    code, out, err = cli("build", "--camera", tmp_path / "camera.json", "--method", "magnitude", "--min-sep", "1",
                         "--out", tmp_path / "band", "--stats-samples", "500")  # the V build's close pairs
    assert code == 0, err
    assert "round 1: band <= 5.60" in out
    code, out, err = cli("build", "--method", "magnitude", "--out", tmp_path / "v", "--stats-samples", "500")
    band, v = (open_run(tmp_path / d, "build").catalog for d in ("band", "v"))
    assert band.band_mag.max() <= 5.6 + 1e-9 and v.vmag.max() <= 5.6 + 1e-9  # each cut in its own magnitude
    assert np.sum(band.vmag > 5.6) > 100  # red stars V cannot keep
    assert len(set(v.id.tolist()) - set(band.id.tolist())) > 100  # blue stars the band cannot
    assert np.allclose(band.band_mag, band.vmag - 0.5 * np.where(np.isfinite(band.bv), band.bv, 0.6), atol=2e-3)
    assert np.all(np.isnan(v.band_mag))  # a V build has no band column
    assert "band_mag" in (tmp_path / "band" / "catalog.csv").read_text().splitlines()[0]
    assert "band_mag" not in (tmp_path / "v" / "catalog.csv").read_text().splitlines()[0]
    code, out, err = cli("export", tmp_path / "band", "--format", "gdr3", "--out", tmp_path / "b.bin")
    assert code == 0, err
    g = read_gdr3((tmp_path / "b.bin").read_bytes())
    assert np.allclose(np.sort(g.vmag), np.sort(band.band_mag), atol=1e-5)
    code, out, err = cli("build", "--camera", tmp_path / "camera.json", "--fov", "10x10", "--out", tmp_path / "x")
    assert code == 2 and "--fov does not apply with --camera" in err


def test_the_camera_drives_simulate_solve_and_certify(tmp_path):
    """--camera gives simulate its field, band, limit, noise and lens; solve takes the lens out again; the
    two agree to the truth. A build for one band solved without a camera (or with another) says so."""
    from starsieve.camera import Camera, camera_json_bytes

    model = Camera(1024, 768, 5000.0, k1=0.1, cx_px=3.0, cy_px=-2.0, color_term=-0.25,
                        mean_color=0.7, system="V, B-V", detection_limit_mag=6.2,
                        detection_width_mag=0.3, centroid_noise_px=0.15)
    cam = tmp_path / "camera.json"
    cam.write_bytes(camera_json_bytes(model))
    code, out, err = cli("build", "--camera", cam, "--out", tmp_path / "nav", "--samples", "20000",
                         "--stats-samples", "500")
    assert code == 0, err
    code, out, err = cli("simulate", tmp_path / "nav", "--camera", cam, "--frames", "60", "--out", tmp_path / "f.csv")
    assert code == 0, err
    assert "detection limit band 6.2" in out and "1024 x 768 px" in out
    code, out, err = cli("solve", tmp_path / "nav", "--centroids", tmp_path / "f.csv", "--camera", cam)
    assert code == 0, err
    assert "false identifications 0" in out
    avail = float(out.split("available ")[1].split("%")[0])
    assert avail >= 95.0
    code, out, err = cli("solve", tmp_path / "nav", "--centroids", tmp_path / "f.csv", "--fov", "11.4x8.6")
    assert "this solve names no camera" in err
    code, out, err = cli("certify", tmp_path / "nav", "--camera", cam)
    assert code in (0, 1, 3) and "11.6" in out  # the camera's field: 2 atan(512 / 5000) = 11.69 deg


def test_simulate_images_refuses_a_detector_past_the_bound(tmp_path):
    code, out, err = cli("build", "--out", tmp_path / "nav", "--samples", "2000", "--stats-samples", "200")
    code, out, err = cli("simulate", tmp_path / "nav", "--frames", "1", "--images", tmp_path / "big", "--width",
                         "20000", "--height", "20000")
    assert code == 2 and "64 megapixels" in err and not (tmp_path / "big").exists()


@pytest.fixture(scope="module")
def small_build(tmp_path_factory):
    d = tmp_path_factory.mktemp("small")
    code, out, err = cli("build", "--out", d / "nav", "--samples", "2000", "--stats-samples", "200")
    assert code == 0, err
    tifffile.imwrite(d / "sky.tif", gaussian_sky())
    (d / "bad.json").write_text('{"format": "starsieve camera", "version": 1, "width_px": "wide"}')
    return d


@pytest.mark.parametrize("args", [
    ("centroids", "{d}/sky.tif", "--threshold", "0", "--out", "{o}"),
    ("centroids", "{d}/sky.tif", "--max-stars", "2", "--out", "{o}"),
    ("simulate", "{d}/nav", "--frames", "1", "--images", "{o}", "--psf-sigma", "0"),
    ("simulate", "{d}/nav", "--frames", "1", "--images", "{o}", "--color-term", "nan"),
    ("simulate", "{d}/nav", "--frames", "1", "--images", "{o}", "--hot-pixels", "-1"),
    ("simulate", "{d}/nav", "--frames", "1", "--images", "{o}", "--camera", "{d}/bad.json"),
    ("simulate", "{d}/nav", "--frames", "1", "--out", "{o}", "--images", "{d}/x"),
    ("calibrate", "{d}/sky.tif", "--fov", "11.4", "--fov-error", "0", "--out", "{o}"),
    ("calibrate", "{d}/sky.tif", "--fov", "abc", "--out", "{o}"),
    ("calibrate", "{d}/sky.tif", "--fov", "11.4", "--distortion", "k3", "--out", "{o}"),
    ("calibrate", "{d}/sky.tif", "--fov", "11.4", "--out", "{d}/sky.tif"),
    ("build", "--camera", "{d}/bad.json", "--out", "{o}"),
    ("build", "--camera", "{d}/missing.json", "--out", "{o}"),
    ("build", "--pool-mag", "auto", "--method", "magnitude", "--out", "{o}"),
    ("build", "--pool-mag", "automatic", "--out", "{o}"),
    ("solve", "{d}/nav", "--images", "{d}/sky.tif", "--camera", "{d}/bad.json", "--json", "{o}"),
    ("certify", "{d}/nav", "--camera", "{d}/bad.json", "--json", "{o}"),
    ("identify", "--images", "--psf-sigma", "0", "--frames", "2", "--out", "{o}"),
    ("identify", "--camera", "{d}/bad.json", "--frames", "2", "--out", "{o}"),
])
def test_bad_values_of_the_image_and_camera_options(small_build, tmp_path, args):
    """Each new option's bad value: exit 2, one line, no traceback, nothing written."""
    out = tmp_path / "out"
    code, stdout, err = cli(*(a.format(d=small_build, o=out) for a in args))
    errors = [line for line in err.splitlines() if not line.startswith("starsieve: note: ")]
    assert code == 2 and len(errors) == 1 and errors[0].startswith("starsieve") and "Traceback" not in err, err
    assert not out.exists()
    assert (small_build / "sky.tif").stat().st_size > 0  # an input named as the output is left as it was


def test_calibrate_a_camera_deeper_than_its_catalog_says_so(tmp_path, embedded_j2000):
    """Images that show every star of the V <= 8 catalog: the detection limit cannot be measured, only bounded;
    calibrate says so and writes a camera file its own reader takes (it once wrote a limit of 3e14)."""
    from starsieve.images.calibrate import calibrate
    from starsieve.camera import camera_json_bytes, read_camera

    cam = Camera.of_field(11.4, width_px=1024, height_px=768)
    paths = []
    for k, fr in enumerate(render_frames(embedded_j2000, cam.replace(k1=0.1), ImageModel(zero_point_e=1e6), 4, seed=1)):
        paths.append(tmp_path / f"f{k}.tif")
        paths[-1].write_bytes(image_file_bytes(fr.pixels))
    m = calibrate(paths, embedded_j2000, 11.4, 0.05).model
    assert 7.5 < m.detection_limit_mag <= float(embedded_j2000.vmag.max()) + 0.05
    assert m.detection_width_mag <= 2.0 and "at least that" in m.calibration["band"]["detection_limit_note"]
    (tmp_path / "camera.json").write_bytes(camera_json_bytes(m))
    assert read_camera(tmp_path / "camera.json").detection_limit_mag == pytest.approx(m.detection_limit_mag, abs=1e-3)


def test_calibrate_recovers_a_principal_point_and_k1(tmp_path, embedded_j2000):
    """16 images of a camera whose principal point is (+12, -8) px from the centre and whose lens has k1 0.1:
    calibrate finds the point within 1.5 px on each axis and k1 within 0.01 (a renderer that could not place
    a principal point once left calibrate's checked by nothing; it found (+2.6, -0.2) px)."""
    from starsieve.images.calibrate import calibrate

    taken = Camera.of_field(11.4, width_px=1024, height_px=768).replace(cx_px=12.0, cy_px=-8.0, k1=0.1)
    paths = []
    for k, fr in enumerate(render_frames(embedded_j2000, taken, ImageModel(zero_point_e=1e6), 16, seed=3)):
        paths.append(tmp_path / f"f{k:02d}.tif")
        paths[-1].write_bytes(image_file_bytes(fr.pixels))
    cal = calibrate(paths, embedded_j2000, 11.4, 0.05)
    m, sigma = cal.model, cal.model.calibration["sigma"]
    assert not cal.unsolved
    assert abs(m.cx_px - 12.0) < 1.5 and abs(m.cy_px + 8.0) < 1.5 and abs(m.k1 - 0.1) < 0.01
    assert sigma["cx_px"] < 1.0 and sigma["cy_px"] < 1.0  # what made the test's bound possible
    assert m.focal_px == pytest.approx(taken.focal_px, rel=1e-4)
